#!/usr/bin/env bash
# Cross-target conformance: decodes every vector of tests/vectors (the
# encoder-made conformance vectors) and of decoder/tests/vectors (the
# decoder's hand-made vectors, which reach the paths no encoder takes) on
# each target and compares the SHA-256 of its triangles and frames with the
# sets' manifest.txt. The two sets are decoded as one (N counts both).
# Every other vector is opened through progressive decoding (on the bytes it
# needs to open, then fed the whole file) on every target: the Rust and wasm
# harnesses through the Rust API, c and cpp through the C ABI.
# Prints exactly one line per target,
#   x86_64 | x86_64-portable | c | cpp | armv7 | wasm32 | wasm32-simd: N vectors bit-exact
# and exits non-zero, after printing the first difference, on any mismatch.
#
#   x86_64  the Rust decoder, natively (tests/cross/harness), with its SSE2
#           kernel (feature `simd`, the `safe_arch` crate), built by Debian's
#           rustc 1.63
#   x86_64-portable  the same without the feature (the portable kernel),
#           built by the host rustc
#   c       C11 through include/dymesh.h + libdymesh_ffi.a, ASan + UBSan
#   cpp     C++17, the same
#   armv7   the decoder built by Debian 12's rustc 1.63 for
#           armv7-unknown-linux-gnueabihf, run under qemu-arm
#   wasm32  the decoder built by Debian's rustc 1.63 for
#           wasm32-unknown-unknown as a no_std module without allocator,
#           run under Node.js
#   wasm32-simd  the same with -C target-feature=+simd128: the decoder's
#           SIMD128 kernel (i32x4.dot_i16x8_s)
#
# Before the targets it checks that include/dymesh.h is what the pinned
# cbindgen makes (ffi/generate-header.sh --check). Installs the Debian
# packages it needs when they are missing (root, apt). The Debian-rustc builds
# call /usr/bin/rustc directly (no cargo), which also checks the decoder's
# declared rust-version. The decoder's one optional dependency, `safe_arch`
# (x86 only), is built the same way from cargo's registry copy; armv7 and
# wasm32 use the portable kernel.
set -euo pipefail
cd "$(dirname "$0")/../.."

# DYMESH_VECTORS may name other directories (space-separated), each with a
# manifest.txt (to test the test); their vectors are copied into one
# directory with the manifests one after the other.
VECTOR_SETS=${DYMESH_VECTORS:-tests/vectors decoder/tests/vectors}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
VECTORS=$OUT/vectors
mkdir -p "$VECTORS"
for set in $VECTOR_SETS; do
  for name in $(sed -n 's/^vector \([^ ]*\) .*/\1/p' "$set/manifest.txt"); do
    if [ -e "$VECTORS/$name" ]; then
      echo "vector $name is in two sets" >&2
      exit 1
    fi
    cp "$set/$name" "$VECTORS/$name"
  done
  cat "$set/manifest.txt" >>"$VECTORS/manifest.txt"
done
N=$(grep -c '^vector ' "$VECTORS/manifest.txt")
START=$(date +%s)
echo "== cross-target conformance: $N vectors on x86_64 (SSE2 and portable kernels), c, cpp, armv7, wasm32 (portable and SIMD128 kernels)"
LAST=$START

lap() { # lap WHAT: prints the seconds since the previous lap
  local now
  now=$(date +%s)
  echo "time: $1 $((now - LAST)) s"
  LAST=$now
}

# Runs a harness and checks that its one line of output is exactly the
# expected one; the harness prints the first difference itself.
expect() { # expect TARGET COMMAND...
  local target=$1 line
  shift
  if ! line=$("$@"); then
    echo "$target: FAILED" >&2
    exit 1
  fi
  if [ "$line" != "$target: $N vectors bit-exact" ]; then
    echo "$target: unexpected output: $line" >&2
    exit 1
  fi
  echo "$line"
}

# ---- packages --------------------------------------------------------------
ARM=armv7-unknown-linux-gnueabihf
WASM=wasm32-unknown-unknown
RUSTLIB=/usr/lib/rustlib
missing=()
if [ ! -x /usr/bin/rustc ] || ! /usr/bin/rustc --version | grep -q '^rustc 1\.63'; then missing+=(rustc); fi
[ -d "$RUSTLIB/$WASM/lib" ] || missing+=(libstd-rust-dev-wasm32)
[ -d "$RUSTLIB/$ARM/lib" ] || missing+=(libstd-rust-dev:armhf)
command -v arm-linux-gnueabihf-gcc >/dev/null || missing+=(gcc-arm-linux-gnueabihf)
[ -e /usr/arm-linux-gnueabihf/lib/libc.so.6 ] || missing+=(libc6-dev-armhf-cross)
command -v qemu-arm >/dev/null || missing+=(qemu-user)
command -v node >/dev/null || missing+=(nodejs)
command -v gcc >/dev/null || missing+=(gcc)
command -v g++ >/dev/null || missing+=(g++)
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing ${missing[*]}"
  dpkg --print-foreign-architectures | grep -qx armhf || dpkg --add-architecture armhf
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi
DEBIAN_RUSTC=/usr/bin/rustc
lap "packages"

# The decoder's declared rust-version must be the Debian toolchain floor that
# the armv7 and wasm32 builds use (ARCHITECTURE.md, "Decoder toolchain floor").
RUST_VERSION=$(sed -n 's/^rust-version *= *"\(.*\)"/\1/p' decoder/Cargo.toml)
FLOOR=$($DEBIAN_RUSTC --version | sed -n 's/^rustc \([0-9]*\.[0-9]*\).*/\1/p')
if [ "$RUST_VERSION" != "$FLOOR" ]; then
  echo "decoder rust-version is '$RUST_VERSION' but the armv7/wasm32 builds use Debian's rustc $FLOOR" >&2
  exit 1
fi

# ---- header ----------------------------------------------------------------
bash ffi/generate-header.sh --check
lap "header check"

# ---- x86_64: the Rust decoder natively, SSE2 and portable kernels ------------
RUSTC_FLAGS=(--edition 2021 -C opt-level=2)
cargo fetch --quiet
SAFE_ARCH_VERSION=$(sed -n '/^name = "safe_arch"/{n;s/^version = "\(.*\)"/\1/p}' Cargo.lock)
SAFE_ARCH=$(ls -d "${CARGO_HOME:-$HOME/.cargo}"/registry/src/*/safe_arch-"$SAFE_ARCH_VERSION" | head -1)
mkdir -p "$OUT/x86_64" "$OUT/x86_64-portable"
$DEBIAN_RUSTC --edition 2018 -C opt-level=2 --crate-type rlib --crate-name safe_arch \
  "$SAFE_ARCH/src/lib.rs" --cap-lints allow --out-dir "$OUT/x86_64"
$DEBIAN_RUSTC "${RUSTC_FLAGS[@]}" --crate-type rlib --crate-name dymesh_decoder \
  --cfg 'feature="simd"' --extern safe_arch="$OUT/x86_64/libsafe_arch.rlib" \
  decoder/src/lib.rs --out-dir "$OUT/x86_64"
$DEBIAN_RUSTC "${RUSTC_FLAGS[@]}" tests/cross/harness/main.rs -L "$OUT/x86_64" \
  --extern dymesh_decoder="$OUT/x86_64/libdymesh_decoder.rlib" -o "$OUT/x86_64/harness"
expect x86_64 "$OUT/x86_64/harness" x86_64 "$VECTORS"
rustc "${RUSTC_FLAGS[@]}" --crate-type rlib --crate-name dymesh_decoder \
  decoder/src/lib.rs --out-dir "$OUT/x86_64-portable"
rustc "${RUSTC_FLAGS[@]}" tests/cross/harness/main.rs \
  --extern dymesh_decoder="$OUT/x86_64-portable/libdymesh_decoder.rlib" \
  -o "$OUT/x86_64-portable/harness"
expect x86_64-portable "$OUT/x86_64-portable/harness" x86_64-portable "$VECTORS"
lap "x86_64"

# ---- c and cpp: through the C ABI --------------------------------------------
cargo build --release --quiet -p dymesh-ffi
LIB=target/release/libdymesh_ffi.a
NATIVE_LIBS=(-lgcc_s -lutil -lrt -lpthread -lm -ldl -lc)
WARN=(-Wall -Wextra -Wpedantic -Werror -fsanitize=address,undefined -fno-sanitize-recover=all -g -O1)
gcc -std=c11 "${WARN[@]}" -Iinclude tests/cross/c/check.c "$LIB" "${NATIVE_LIBS[@]}" -o "$OUT/check_c"
expect c "$OUT/check_c" c "$VECTORS"
# The examples must keep building and running too.
gcc -std=c11 "${WARN[@]}" -Iinclude examples/c/decode.c "$LIB" "${NATIVE_LIBS[@]}" -o "$OUT/example_c"
"$OUT/example_c" tests/vectors/tube-cube-clusters4.dym 3 >/dev/null
lap "c"
g++ -std=c++17 "${WARN[@]}" -Iinclude tests/cross/cpp/check.cpp "$LIB" "${NATIVE_LIBS[@]}" -o "$OUT/check_cpp"
expect cpp "$OUT/check_cpp" cpp "$VECTORS"
g++ -std=c++17 "${WARN[@]}" -Iinclude examples/cpp/decode.cpp "$LIB" "${NATIVE_LIBS[@]}" -o "$OUT/example_cpp"
"$OUT/example_cpp" tests/vectors/tube-cube-clusters4.dym 3 >/dev/null
lap "cpp"

# ---- armv7: Debian's rustc 1.63, under qemu-arm ------------------------------
mkdir -p "$OUT/armv7"
$DEBIAN_RUSTC "${RUSTC_FLAGS[@]}" --target $ARM --crate-type rlib --crate-name dymesh_decoder \
  decoder/src/lib.rs --out-dir "$OUT/armv7"
$DEBIAN_RUSTC "${RUSTC_FLAGS[@]}" --target $ARM -C linker=arm-linux-gnueabihf-gcc \
  tests/cross/harness/main.rs --extern dymesh_decoder="$OUT/armv7/libdymesh_decoder.rlib" \
  -o "$OUT/armv7/harness"
expect armv7 qemu-arm -L /usr/arm-linux-gnueabihf "$OUT/armv7/harness" armv7 "$VECTORS"
lap "armv7"

# ---- wasm32: Debian's rustc 1.63, no_std without allocator, under Node.js ----
mkdir -p "$OUT/wasm32"
$DEBIAN_RUSTC "${RUSTC_FLAGS[@]}" --target $WASM --crate-type rlib --crate-name dymesh_decoder \
  decoder/src/lib.rs --out-dir "$OUT/wasm32"
$DEBIAN_RUSTC "${RUSTC_FLAGS[@]}" --target $WASM --crate-type cdylib -C strip=symbols \
  tests/cross/wasm/harness.rs --extern dymesh_decoder="$OUT/wasm32/libdymesh_decoder.rlib" \
  -o "$OUT/wasm32/harness.wasm"
expect wasm32 node tests/cross/wasm/run.js "$OUT/wasm32/harness.wasm" "$VECTORS"
lap "wasm32"
mkdir -p "$OUT/wasm32-simd"
SIMD128=(-C target-feature=+simd128)
$DEBIAN_RUSTC "${RUSTC_FLAGS[@]}" "${SIMD128[@]}" --target $WASM --crate-type rlib \
  --crate-name dymesh_decoder decoder/src/lib.rs --out-dir "$OUT/wasm32-simd"
$DEBIAN_RUSTC "${RUSTC_FLAGS[@]}" "${SIMD128[@]}" --target $WASM --crate-type cdylib -C strip=symbols \
  tests/cross/wasm/harness.rs --extern dymesh_decoder="$OUT/wasm32-simd/libdymesh_decoder.rlib" \
  -o "$OUT/wasm32-simd/harness.wasm"
expect wasm32-simd node tests/cross/wasm/run.js "$OUT/wasm32-simd/harness.wasm" "$VECTORS" wasm32-simd
lap "wasm32-simd"

echo "time: cross-target total $(($(date +%s) - START)) s ($N vectors; decoder rust-version $RUST_VERSION built with $($DEBIAN_RUSTC --version))"
