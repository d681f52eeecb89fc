#!/usr/bin/env bash
# Viewer and glTF checks (issue 7): installs what it needs (npm ci from the
# committed package-lock.json, Debian's chromium when missing), exports
# chicken (../shared/data, encoded with --kg 0.1) in both morph-target forms,
# runs the Khronos glTF validator on them, checks them against the decoder in
# Rust (DYMESH_CHICKEN_DYM), and plays the PCA form in headless Chromium.
# Without ../shared/data it uses `dymesh demo` output instead of chicken.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
cd "$here"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"

if [ ! -x /usr/bin/chromium ]; then
  echo "viewer/test.sh: installing chromium"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
npm ci --no-audit --no-fund --loglevel=error

cargo build --release -q -p dymesh-cli --bin dymesh
dymesh="$CARGO_TARGET_DIR/release/dymesh"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
data="$root/../shared/data"
if [ -f "$data/chicken.obj" ] && [ -f "$data/chicken.pc2" ]; then
  name=chicken
  "$dymesh" encode "$data/chicken.obj" "$data/chicken.pc2" --kg 0.1 -o "$work/$name.dym"
else
  name=demo
  "$dymesh" demo --frames 60 --vertices 2048 -o "$work/$name.dym"
fi
"$dymesh" export "$work/$name.dym" -o "$work/$name.glb"
"$dymesh" export "$work/$name.dym" -o "$work/$name.gltf"
"$dymesh" export "$work/$name.dym" --frames -o "$work/$name-frames.glb"
node validate.mjs "$work/$name.glb" "$work/$name.gltf" "$work/$name-frames.glb"

# The exported frames against the decoder (and the validator again, from Rust).
DYMESH_CHICKEN_DYM="$work/$name.dym" cargo test --release -q -p dymesh --test gltf -- chicken_export_matches_decode

DYMESH_VIEWER_SHOTS="${DYMESH_VIEWER_SHOTS:-$work/shots}" node --test-reporter=spec test.mjs "$work/$name.glb"
