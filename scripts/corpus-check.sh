#!/usr/bin/env bash
# The corpus acceptance checks, measured independently of dymesh's own code
# by ../shared/tools/kg.py (numpy):
# - chicken at --kg 0.1 with one cluster decodes to KG <= 0.1 % and is at most
#   192.6 kB (the thesis' unclustered Coddyac result); the decoded triangles
#   are the input's in the input's vertex order; the bytes do not depend on
#   the thread count;
# - chicken at --kg 0.1 with the default --clusters auto decodes to KG <= 0.1 %,
#   is at most 121.5 kB (the thesis' clustered result) and at least 33 %
#   smaller than the one-cluster file.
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
"$bin" encode "$data/chicken.obj" "$data/chicken.pc2" -o "$tmp/a.dym" --kg 0.1
"$bin" decode "$tmp/a.dym" -o "$tmp/a.pc2"
python3 "$tools/kg.py" "$data/chicken.pc2" "$tmp/a.pc2" --compressed "$tmp/a.dym" | tee "$tmp/kga.json"
python3 - "$tmp/kg.json" "$tmp/kga.json" <<'PY'
import json, sys
one, auto = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert auto["kg_percent"] <= 0.1, f"clustered KG {auto['kg_percent']} % > 0.1 %"
assert auto["bytes"] <= 121500, f"clustered {auto['bytes']} bytes > 121.5 kB"
gain = 1 - auto["bytes"] / one["bytes"]
assert gain >= 0.33, f"clustered file only {100 * gain:.1f} % smaller than one cluster"
print(f"corpus-check: chicken --kg 0.1 --clusters auto: {auto['bytes']} bytes, {auto['bpfv']:.4f} bpfv, "
      f"KG {auto['kg_percent']:.4f} % (independent), {100 * gain:.1f} % smaller than one cluster")
PY
