#!/usr/bin/env bash
# Regenerates the conformance vectors (tests/vectors/*.dym) and their
# manifest (tests/vectors/manifest.txt): procedural animations encoded by the
# `dymesh encode` CLI, decoded by the Rust decoder and hashed (SHA-256).
# The list of vectors is CASES in ffi/examples/make_vectors.rs.
#
#   bash tests/vectors/make-vectors.sh            # build the CLI, remake all
#   DYMESH_BIN=path/to/dymesh bash tests/vectors/make-vectors.sh
#
# Vectors change only with the format version: regenerate and commit them
# together with FORMAT.md when the bitstream changes. The decoder's
# hand-made vectors (decoder/tests/vectors/, made from explicit syntax
# elements by decoder/tests/vectors/make.rs) are remade too, last; alone:
#
#   cargo run -p dymesh --example make-decoder-vectors
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ -z "${DYMESH_BIN:-}" ]; then
  cargo build --release -p dymesh-cli --bin dymesh
  DYMESH_BIN=target/release/dymesh
fi
rm -f tests/vectors/*.dym
cargo run --release -p dymesh-ffi --example make_vectors -- "$DYMESH_BIN" tests/vectors
ls -l tests/vectors
cargo run --release -p dymesh --example make-decoder-vectors
