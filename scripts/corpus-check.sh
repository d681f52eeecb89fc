#!/usr/bin/env bash
# Issue 2's acceptance check, measured independently of dymesh's own code:
# chicken at --kg 0.1 with one cluster must decode to KG <= 0.1 % according
# to ../shared/tools/kg.py (numpy) and be at most 192.6 kB (the thesis'
# unclustered Coddyac result), the decoded triangles must be the input's in
# the input's vertex order, and the bytes must not depend on the thread count.
#   scripts/corpus-check.sh [path/to/dymesh]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$here/target/release/dymesh}
data=$here/../shared/data
tools=$here/../shared/tools
if [ ! -f "$data/chicken.pc2" ]; then
  if [ "${CI:-}" = true ]; then echo "corpus-check: CI=true but $data is missing" >&2; exit 1; fi
  echo "corpus-check: skipped: $data not found"; exit 0
fi
python3 -c 'import numpy' 2>/dev/null || python3 -m pip install --quiet numpy
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
RAYON_NUM_THREADS=2 "$bin" encode "$data/chicken.obj" "$data/chicken.pc2" -o "$tmp/c.dym" --kg 0.1 --clusters 1
RAYON_NUM_THREADS=1 "$bin" encode "$data/chicken.obj" "$data/chicken.pc2" -o "$tmp/c1.dym" --kg 0.1 --clusters 1
cmp "$tmp/c.dym" "$tmp/c1.dym" && echo "corpus-check: identical bytes with RAYON_NUM_THREADS=1 and 2"
"$bin" decode "$tmp/c.dym" -o "$tmp/c.pc2" --mesh "$tmp/c.obj"
python3 "$tools/kg.py" "$data/chicken.pc2" "$tmp/c.pc2" --compressed "$tmp/c.dym" | tee "$tmp/kg.json"
python3 - "$tmp/kg.json" "$data/chicken.obj" "$tmp/c.obj" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["kg_percent"] <= 0.1, f"KG {r['kg_percent']} % > 0.1 %"
assert r["bytes"] <= 192600, f"{r['bytes']} bytes > 192.6 kB"
def faces(path):
    out = []
    for line in open(path):
        if line.startswith("f "):
            t = [int(x.split("/")[0]) for x in line.split()[1:]]
            r = t.index(min(t)); out.append(tuple(t[r:] + t[:r]))
    return sorted(out)
assert faces(sys.argv[2]) == faces(sys.argv[3]), "decoded triangles differ from the input's"
print(f"corpus-check: chicken --kg 0.1 --clusters 1: {r['bytes']} bytes, {r['bpfv']:.4f} bpfv, "
      f"KG {r['kg_percent']:.4f} % (independent), triangles identical in input vertex order")
PY
