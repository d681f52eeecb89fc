#!/usr/bin/env bash
# Regenerates include/dymesh.h from ffi/src/lib.rs with the pinned cbindgen.
#   bash ffi/generate-header.sh            # write include/dymesh.h
#   bash ffi/generate-header.sh --check    # fail if the committed header differs
# cbindgen releases reformat headers, so the version is pinned; it is
# installed (cargo install --locked, ~2 minutes) when missing.
set -euo pipefail
CBINDGEN_VERSION=0.29.4
cd "$(dirname "$0")/.."

if ! command -v cbindgen >/dev/null || [ "$(cbindgen --version)" != "cbindgen $CBINDGEN_VERSION" ]; then
  echo "installing cbindgen $CBINDGEN_VERSION" >&2
  cargo install cbindgen --version "$CBINDGEN_VERSION" --locked --quiet
fi

out=include/dymesh.h
if [ "${1:-}" = "--check" ]; then
  out=$(mktemp)
  trap 'rm -f "$out"' EXIT
fi
cbindgen --quiet --config ffi/cbindgen.toml --crate dymesh-ffi --output "$out" ffi
if [ "${1:-}" = "--check" ]; then
  if ! diff -u include/dymesh.h "$out"; then
    echo "include/dymesh.h differs from the header cbindgen $CBINDGEN_VERSION makes: run bash ffi/generate-header.sh" >&2
    exit 1
  fi
  echo "include/dymesh.h matches cbindgen $CBINDGEN_VERSION"
fi
