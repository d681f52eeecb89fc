#!/usr/bin/env bash
# Builds every fuzz target and runs each for N seconds (default 30), one
# after the other; fails on the first crash, leak, timeout or out-of-memory.
#
#   bash fuzz/run.sh [seconds]
#
# Installs what it needs when missing: the nightly toolchain (rustup) and
# cargo-fuzz. Corpora live in fuzz/corpus/TARGET (not committed); each run
# seeds them from tests/vectors (and fixed byte patterns for `roundtrip`),
# so a fresh clone works. Crashes are written to fuzz/artifacts/TARGET/;
# reproduce one with
#   cargo +nightly fuzz run -a TARGET fuzz/artifacts/TARGET/crash-...
# The long runs recorded in docs/robustness.md used the same build and flags
# with -max_total_time=1200.
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_TARGET=${1:-30}
TARGETS=(decode_bytes decode_chunks roundtrip ffi stale_output progressive)
# One encoder thread: the runs are single-core, and the output does not
# depend on the thread count anyway.
export RAYON_NUM_THREADS=1

if ! rustup run nightly rustc --version >/dev/null 2>&1; then
  echo "== installing the nightly toolchain"
  rustup toolchain install nightly --profile minimal
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz"
  cargo install cargo-fuzz --locked
fi
echo "== fuzz: $(cargo fuzz --version), $(rustup run nightly rustc --version)"

# Seeds.
for t in "${TARGETS[@]}"; do
  mkdir -p "fuzz/corpus/$t"
done
# An input of N bytes from a fixed linear congruential sequence (seed $2).
pattern() {
  LC_ALL=C awk -v n="$1" -v x="$2" 'BEGIN {
    for (i = 0; i < n; i++) { x = (x * 1103515245 + 12345) % 2147483648; printf "%c", int(x / 65536) % 256 }
  }'
}
for f in tests/vectors/*.dym; do
  name=$(basename "$f" .dym)
  cp "$f" "fuzz/corpus/decode_bytes/$name"
  cp "$f" "fuzz/corpus/decode_chunks/$name"
  # stale_output: [components = all, frame selector], then the file.
  { printf '\377\001'; cat "$f"; } >"fuzz/corpus/stale_output/$name"
  # ffi: 32 control bytes of 1 (exact lengths, no NULL, aligned), the file.
  { printf '\001%.0s' $(seq 32); cat "$f"; } >"fuzz/corpus/ffi/$name"
  # progressive: [no reseal, 3 cuts (u16): 100, 600, 2000 bytes], the file.
  { printf '\000\003\144\000\130\002\320\007'; cat "$f"; } >"fuzz/corpus/progressive/$name"
done
for s in 1 2 3 4 5 6 7 8; do
  pattern 400 "$s" >"fuzz/corpus/roundtrip/pattern-$s"
done

echo "== fuzz: building (nightly, AddressSanitizer, debug assertions and overflow checks)"
cargo +nightly fuzz build -a

status=0
for t in "${TARGETS[@]}"; do
  log=$(mktemp)
  echo "== fuzz: $t for ${SECONDS_PER_TARGET} s"
  if cargo +nightly fuzz run -a "$t" -- \
      -max_total_time="$SECONDS_PER_TARGET" -rss_limit_mb=2048 -timeout=10 \
      -print_final_stats=1 >"$log" 2>&1; then
    grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -n 1 || tail -n 3 "$log"
  else
    echo "fuzz: $t FAILED; the end of its log:" >&2
    tail -n 60 "$log" >&2
    ls "fuzz/artifacts/$t" 2>/dev/null | sed "s|^|  artifact: fuzz/artifacts/$t/|" >&2 || true
    status=1
  fi
  rm -f "$log"
  [ "$status" -eq 0 ] || break
done
exit "$status"
