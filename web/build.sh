#!/usr/bin/env bash
# Builds the wasm32 decoder modules of the web package:
#   web/dymesh.wasm       the portable kernel
#   web/dymesh-simd.wasm  the SIMD128 kernel (-C target-feature=+simd128)
# from decoder/ and web/wasm/lib.rs, with Debian's rustc 1.63 (the decoder's
# toolchain floor, as tests/cross/run.sh builds its wasm32 harness; rustup's
# toolchain has no wasm32 standard library here) called directly, without
# cargo: the decoder as an rlib, then the glue as a cdylib. The modules are
# committed, so that the package works without a Rust toolchain; the build is
# reproducible (relative paths, no timestamps), and
#
#   bash web/build.sh --check
#
# rebuilds into a temporary directory and fails if the committed modules
# differ (run `bash web/build.sh` after changing the decoder), and checks
# web/wasm/lib.rs with rustfmt. Installs Debian's rustc and its wasm32
# standard library when missing (root, apt). Intermediate files go to
# $DYMESH_WEB_TARGET (default target-web/wasm).
set -euo pipefail
cd "$(dirname "$0")/.."

check=0
case "${1:-}" in
  --check) check=1 ;;
  "") ;;
  *) echo "usage: bash web/build.sh [--check]" >&2; exit 2 ;;
esac

RUSTC=/usr/bin/rustc
WASM=wasm32-unknown-unknown
if [ ! -x $RUSTC ] || ! $RUSTC --version | grep -q '^rustc 1\.63' || [ ! -d /usr/lib/rustlib/$WASM/lib ]; then
  echo "web/build.sh: installing Debian's rustc and libstd-rust-dev-wasm32"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq rustc libstd-rust-dev-wasm32 >/dev/null
fi

TARGET=${DYMESH_WEB_TARGET:-target-web/wasm}
if [ $check = 1 ]; then
  OUT=$(mktemp -d)
  trap 'rm -rf "$OUT"' EXIT
else
  OUT=web
fi
FLAGS=(--edition 2021 -C opt-level=3 -C codegen-units=1 --target $WASM -D warnings)
for kind in portable simd; do
  extra=()
  name=dymesh
  if [ $kind = simd ]; then
    extra=(-C target-feature=+simd128)
    name=dymesh-simd
  fi
  mkdir -p "$TARGET/$kind"
  $RUSTC "${FLAGS[@]}" "${extra[@]}" --crate-type rlib --crate-name dymesh_decoder \
    decoder/src/lib.rs --out-dir "$TARGET/$kind"
  $RUSTC "${FLAGS[@]}" "${extra[@]}" --crate-type cdylib --crate-name dymesh -C strip=symbols \
    --extern dymesh_decoder="$TARGET/$kind/libdymesh_decoder.rlib" web/wasm/lib.rs \
    -o "$OUT/$name.wasm"
done

if [ $check = 1 ]; then
  rustfmt --edition 2021 --check web/wasm/lib.rs
  for name in dymesh dymesh-simd; do
    if ! cmp -s "$OUT/$name.wasm" "web/$name.wasm"; then
      echo "web/$name.wasm is not what web/build.sh makes from this tree: run bash web/build.sh and commit it" >&2
      exit 1
    fi
  done
  echo "web/dymesh.wasm and web/dymesh-simd.wasm are up to date ($($RUSTC --version))"
else
  ls -l web/dymesh.wasm web/dymesh-simd.wasm
fi
