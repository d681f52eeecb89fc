#!/usr/bin/env bash
# Viewer and glTF checks (issue 7): installs what it needs (npm ci from the
# committed package-lock.json, Debian's chromium when missing), exports
# chicken (../shared/data, encoded with --kg 0.1) in both morph-target forms,
# runs the Khronos glTF validator on them, checks them against the decoder in
# Rust (DYMESH_CHICKEN_DYM), and plays the PCA form in headless Chromium; then
# dymesh.html plays the fox's DYMESH_mesh_animation clips through the plugin (test-dymesh.mjs).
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

# Fox.glb's three clips (CC BY 4.0, ../shared/data/README.md): each encodes with --animation N, the
# report names the clip, its frames and rate, and its export validates with 0 errors and plays as
# long as the source clip (the span of its keys, within one frame).
fox="$data/Fox.glb"
if [ -f "$fox" ]; then
  for clip in 0 1 2; do
    report=$("$dymesh" encode "$fox" --animation "$clip" --json -o "$work/fox-$clip.dym")
    "$dymesh" export "$work/fox-$clip.dym" -o "$work/fox-$clip.glb" >/dev/null
    node validate.mjs "$work/fox-$clip.glb" >/dev/null || { node validate.mjs "$work/fox-$clip.glb"; exit 1; }
    python3 - "$fox" "$clip" "$work/fox-$clip.glb" "$report" <<'EOF_PY'
import json, struct, sys
def glb(path):
    d = open(path, "rb").read()
    n = struct.unpack_from("<I", d, 12)[0]
    j = json.loads(d[20:20 + n])
    return j
def span(j, anim):
    ins = [j["accessors"][s["input"]] for s in anim["samplers"]]
    return max(a["max"][0] for a in ins) - min(a["min"][0] for a in ins)
fox, clip, out, report = sys.argv[1], int(sys.argv[2]), sys.argv[3], json.loads(sys.argv[4])
src = glb(fox)["animations"][clip]
a = report["gltf"]["animation"]
name, frames = a["name"], report["frames"]
assert a["index"] == clip and a["rate"] == "24/1" and a["frames"] == frames, f"clip {clip}: report {a}"
exp = glb(out)["animations"]
assert len(exp) == 1, f"{out}: {len(exp)} animations"
want, got = span(glb(fox), src), span(glb(out), exp[0])
assert name == src.get("name"), f"clip {clip}: reported name {name!r}, the file's {src.get('name')!r}"
assert abs(got - want) < 1 / 24, f"clip {clip} {name!r}: exported {got:.4f} s, source {want:.4f} s"
print(f"Fox clip {clip} {name!r}: {frames} frames at {a['rate']} fps, {got:.4f} s exported, {want:.4f} s in the source: ok")
EOF_PY
  done
elif [ "${CI:-}" = true ]; then
  echo "viewer/test.sh: CI=true but $fox is missing" >&2; exit 1
else
  echo "viewer/test.sh: Fox.glb checks skipped: $fox not found"
fi

# glTF in, glTF out (DYMESH_mesh_animation, docs/gltf-extension.md): Fox.glb and a fixture encoded
# with every clip in the extension validate with 0 errors; the fox is smaller than its input.
"$dymesh" encode "$root/tests/fixtures/three-primitives.glb" -o "$work/three-primitives-ext.glb" >/dev/null
ext_files=("$work/three-primitives-ext.glb")
if [ -f "$fox" ]; then
  "$dymesh" encode "$fox" -o "$work/fox-ext.glb"
  in_size=$(stat -c %s "$fox"); out_size=$(stat -c %s "$work/fox-ext.glb")
  [ "$out_size" -lt "$in_size" ] || { echo "viewer/test.sh: fox-ext.glb ($out_size bytes) not smaller than Fox.glb ($in_size)" >&2; exit 1; }
  ext_files+=("$work/fox-ext.glb")
fi
# A morph-animated asset like three.js's horse and flamingo (tests/fixtures/morph-animal.glb: 14 dense
# targets with normals, COLOR_0, TEXCOORD_0, a texture): the baked targets are dropped, so the output
# is at most 1/5 of the input.
"$dymesh" encode "$root/tests/fixtures/morph-animal.glb" -o "$work/morph-animal-ext.glb"
in_size=$(stat -c %s "$root/tests/fixtures/morph-animal.glb"); out_size=$(stat -c %s "$work/morph-animal-ext.glb")
[ $((out_size * 5)) -le "$in_size" ] || { echo "viewer/test.sh: morph-animal-ext.glb ($out_size bytes) is more than 1/5 of morph-animal.glb ($in_size)" >&2; exit 1; }
echo "morph-animal.glb: $in_size -> $out_size bytes"
ext_files+=("$work/morph-animal-ext.glb")
# The morph-target fallback (docs/gltf-extension.md, Fallback): beside the extension, and as the plain
# glTF `dymesh export` makes of an extension file.
"$dymesh" encode "$root/tests/fixtures/morph-animal.glb" -o "$work/morph-animal-fallback.glb" --fallback morph >/dev/null
"$dymesh" export "$work/morph-animal-ext.glb" -o "$work/morph-animal-plain.glb" >/dev/null
ext_files+=("$work/morph-animal-fallback.glb" "$work/morph-animal-plain.glb")
if [ -f "$fox" ]; then
  "$dymesh" export "$work/fox-ext.glb" -o "$work/fox-plain.glb" >/dev/null
  ext_files+=("$work/fox-plain.glb")
fi
node validate.mjs "${ext_files[@]}"

# The exported frames against the decoder (and the validator again, from Rust).
DYMESH_CHICKEN_DYM="$work/$name.dym" cargo test --release -q -p dymesh --test gltf -- chicken_export_matches_decode

DYMESH_VIEWER_SHOTS="${DYMESH_VIEWER_SHOTS:-$work/shots}" node --test-reporter=spec test.mjs "$work/$name.glb"

# The DYMESH_mesh_animation plugin in Chromium (dymesh.html): the fox's clips, encoded by the CLI and
# put in the extension by web/test/make-extension-glb.mjs, against the decoder. The plugin lives in
# web/, whose npm packages (three for its Node tests) are not needed here: the page takes three from
# viewer/node_modules.
if [ -f "$fox" ]; then
  DYMESH="$dymesh" DYMESH_VIEWER_SHOTS="${DYMESH_VIEWER_SHOTS:-$work/shots}" node --test-reporter=spec test-dymesh.mjs
fi
