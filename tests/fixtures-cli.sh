#!/usr/bin/env bash
# Every fixture of tests/fixtures through the `dymesh` binary, with defaults (--kg 0.1), as a user
# runs it: `encode` must exit 0; the decoded file must have the input's vertex count, its vertex
# order and its triangles (each group's triangles as a set, each triangle in its canonical
# rotation: FORMAT.md 5.2); `eval` must measure KG within the target; and for the OBJ+PC2
# fixtures ../shared/tools/kg.py (an independent numpy check) must too. The glTF fixtures' clips
# are checked against three.js's own sampling by tests/gltf-threeref.sh.
#
#   tests/fixtures-cli.sh [path/to/dymesh]    # builds target/release/dymesh if not given
#
# Without ../shared/tools/kg.py the kg.py column is skipped with a message (a failure under
# CI=true). Installs numpy (pip) for kg.py if it is missing.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
shared="$root/../shared"
target=0.1

if [ $# -ge 1 ]; then
  dymesh="$(realpath "$1")"
else
  cargo build --release -q -p dymesh-cli --bin dymesh
  dymesh="$root/target/release/dymesh"
fi
kgpy="$shared/tools/kg.py"
if [ ! -f "$kgpy" ]; then
  if [ "${CI:-}" = true ]; then echo "fixtures-cli: CI=true but $kgpy is missing" >&2; exit 1; fi
  echo "fixtures-cli: kg.py checks skipped: $kgpy not found"
  kgpy=""
elif ! python3 -c "import numpy" 2>/dev/null; then
  echo "fixtures-cli: installing numpy"
  python3 -m pip install --quiet --disable-pip-version-check numpy
fi

F=tests/fixtures
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
passed=0; failed=0
fail() { echo "FAIL $1: $2"; failed=$((failed + 1)); }

# name, then the encoder's inputs
cases=()
for obj in "$F"/*.obj; do cases+=("$(basename "$obj" .obj)|$obj ${obj%.obj}.pc2"); done
for glb in "$F"/*.glb; do
  [ "$(basename "$glb")" = static.glb ] && continue   # no animation: refused by design (cli tests)
  cases+=("$(basename "$glb" .glb)-glb|$glb")
done

for spec in "${cases[@]}"; do
  name="${spec%%|*}"; read -r -a inputs <<<"${spec#*|}"
  dym="$work/$name.dym"
  if ! out=$("$dymesh" -q encode "${inputs[@]}" -o "$dym" 2>&1); then
    fail "$name" "encode exited non-zero: $out"; continue
  fi
  if ! "$dymesh" -q decode "$dym" -o "$work/$name.pc2" --mesh "$work/$name-mesh.obj" >/dev/null 2>&1; then
    fail "$name" "decode failed"; continue
  fi
  if ! ev=$("$dymesh" -q eval "${inputs[@]}" "$dym" --json 2>&1); then
    fail "$name" "eval failed: $ev"; continue
  fi
  # A glTF's triangles have no independent reader here: its KG is checked, and three.js checks
  # its positions in gltf-threeref.sh.
  verdict=$(python3 - "$ev" "$target" "$work/$name-mesh.obj" "${inputs[0]}" "$work/$name.pc2" "$kgpy" <<'EOF'
import json, subprocess, sys
ev, target, decoded_obj, source, decoded_pc2, kgpy = sys.argv[1:7]
ev, target = json.loads(ev), float(sys.argv[2])

def read_obj(path):
    """Vertex count and, per group (o/g name, else ''), the triangles as canonical cycles."""
    verts, groups, group = 0, {}, ""
    for line in open(path, encoding="utf-8"):
        p = line.split()
        if not p:
            continue
        if p[0] == "v":
            verts += 1
        elif p[0] in ("o", "g"):
            group = " ".join(p[1:])
        elif p[0] == "f":
            idx = [int(x.split("/")[0]) for x in p[1:]]
            idx = [i - 1 if i > 0 else verts + i for i in idx]
            for k in range(1, len(idx) - 1):          # a polygon as its fan
                t = (idx[0], idx[k], idx[k + 1])
                rots = [t, t[1:] + t[:1], t[2:] + t[:2]]
                groups.setdefault(group, []).append(min(rots))
    return verts, {g: sorted(ts) for g, ts in groups.items()}

problems = []
if not ev["kg_percent"] <= target:
    problems.append(f"eval KG {ev['kg_percent']:.4f} % > {target} %")
dv, dgroups = read_obj(decoded_obj)
if source.endswith(".obj"):
    sv, sgroups = read_obj(source)
    if dv != sv:
        problems.append(f"{dv} vertices decoded, the input has {sv}")
    # Groups: by name when the input names them; one set when it does not.
    if set(sgroups) == {""}:
        flat = sorted(t for ts in dgroups.values() for t in ts)
        if flat != sgroups[""]:
            problems.append("the decoded triangles differ from the input's")
    elif dgroups != sgroups:
        problems.append(f"the decoded groups' triangles differ from the input's "
                        f"(groups {sorted(dgroups)} vs {sorted(sgroups)})")
    if kgpy:
        r = subprocess.run([sys.executable, kgpy, source.replace(".obj", ".pc2"), decoded_pc2],
                           capture_output=True, text=True)
        if r.returncode != 0:
            problems.append(f"kg.py failed: {r.stderr.strip()}")
        else:
            k = json.loads(r.stdout)
            if not k["kg_percent"] <= target:
                problems.append(f"kg.py KG {k['kg_percent']:.4f} % > {target} %")
            ev["kg_py"] = k["kg_percent"]
head = (f"{dv} vertices, {sum(len(t) for t in dgroups.values())} triangles, "
        f"{ev['bytes']} bytes, eval KG {ev['kg_percent']:.4f} %"
        + (f", kg.py KG {ev['kg_py']:.4f} %" if "kg_py" in ev else ""))
print(("ok " if not problems else "bad ") + head + ("; " + "; ".join(problems) if problems else ""))
EOF
)
  case "$verdict" in
    ok*) echo "PASS $name: ${verdict#ok }"; passed=$((passed + 1)) ;;
    *) fail "$name" "${verdict#bad }" ;;
  esac
done
echo "fixtures-cli: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
