#!/usr/bin/env bash
# glTF import checked against an independent reader: three.js (../shared/tools/threeref, copied and
# installed into target/threeref) samples each clip of each animated glTF fixture and of
# ../shared/data/Fox.glb as a PC2 point cache; dymesh encodes the same clip at the same rate
# (`encode FILE --animation N --fps R`, defaults otherwise: --kg 0.1), decodes it to PC2, and
# ../shared/tools/kg.py measures the KG error of the decoded file against three.js's sampling.
# A clip passes when the vertex and frame counts agree and the KG error is within the target.
#
#   tests/gltf-threeref.sh [path/to/dymesh]     # from anywhere; builds target/release/dymesh if not given
#
# Any failure (a refused encode too: the encoder takes any triangle mesh) fails the script. Fox.glb (CC BY 4.0: low poly fox by PixelMannen, rigging and
# animation by @tomkranis, glTF conversion by @AsoboStudio and @scurest; ../shared/data/README.md) is
# skipped with a message when ../shared/data is missing, and that fails under CI=true.
# Installs what it needs: node and npm (Debian) if missing, three.js (npm, pinned by threeref's
# package.json) into target/threeref, numpy (pip) for kg.py. Takes about 20 s.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
shared="$root/../shared"
target=0.1   # the encoder's default --kg, percent

if [ $# -ge 1 ]; then
  dymesh="$(realpath "$1")"
else
  cargo build --release -q -p dymesh-cli --bin dymesh
  dymesh="$root/target/release/dymesh"
fi
[ -f "$shared/tools/threeref/sample.mjs" ] || {
  if [ "${CI:-}" = true ]; then echo "gltf-threeref: CI=true but $shared/tools/threeref is missing" >&2; exit 1; fi
  echo "gltf-threeref: skipped: $shared/tools/threeref not found"; exit 0
}

if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "gltf-threeref: installing node and npm"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nodejs npm >/dev/null
fi
T="$root/target/threeref"
if [ ! -d "$T/node_modules/three" ] || ! cmp -s "$T/sample.mjs" "$shared/tools/threeref/sample.mjs"; then
  echo "gltf-threeref: installing three.js into target/threeref"
  mkdir -p "$root/target" && rm -rf "$T" && cp -r "$shared/tools/threeref" "$T" && chmod -R u+w "$T"
  (cd "$T" && npm install --silent --no-audit --no-fund)
fi
if ! python3 -c "import numpy" 2>/dev/null; then
  echo "gltf-threeref: installing numpy"
  python3 -m pip install --quiet --disable-pip-version-check numpy
fi

F=tests/fixtures
cases=(
  "$F/strips-fans.glb 0 30"
  "$F/three-primitives.glb 0 30"
  "$F/three-primitives.glb 1 30"
  "$F/clip-24fps.glb 0 24"
  "$F/sparse-cubic.glb 0 30"
  "$F/morph-stress.glb 0 24"
  "$F/morph-animal.glb 0 24"
)
fox="$shared/data/Fox.glb"
if [ -f "$fox" ]; then
  cases+=("$fox 0 24" "$fox 1 24" "$fox 2 24")
elif [ "${CI:-}" = true ]; then
  echo "gltf-threeref: CI=true but $fox is missing" >&2; exit 1
else
  echo "gltf-threeref: Fox.glb skipped: $fox not found"
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
passed=0; failed=0
for spec in "${cases[@]}"; do
  read -r file clip fps <<<"$spec"
  name="$(basename "$file" .glb)-$clip"
  label="$(basename "$file") animation $clip at $fps fps"
  ref="$work/$name-three.pc2"
  if ! three=$(node "$T/sample.mjs" "$file" "$clip" "$fps" "$ref" 2>&1); then
    echo "FAIL $label: threeref: $three"; failed=$((failed + 1)); continue
  fi
  if ! enc=$("$dymesh" -q encode "$file" --animation "$clip" --fps "$fps" -o "$work/$name.dym" 2>&1); then
    echo "FAIL $label: encode: $enc"; failed=$((failed + 1)); continue
  fi
  if ! dec=$("$dymesh" -q decode "$work/$name.dym" -o "$work/$name.pc2" 2>&1); then
    echo "FAIL $label: decode: $dec"; failed=$((failed + 1)); continue
  fi
  if ! kg=$(python3 "$shared/tools/kg.py" "$ref" "$work/$name.pc2" 2>&1); then
    echo "FAIL $label: kg.py: $kg (three.js: $three)"; failed=$((failed + 1)); continue
  fi
  verdict=$(python3 - "$three" "$kg" "$target" <<'EOF'
import json, sys
three, kg, target = json.loads(sys.argv[1]), json.loads(sys.argv[2]), float(sys.argv[3])
problems = []
if kg["V"] != three["vertices"]:
    problems.append(f"vertices {kg['V']} vs three.js {three['vertices']}")
if kg["F"] != three["frames"]:
    problems.append(f"frames {kg['F']} vs three.js {three['frames']}")
if not kg["kg_percent"] <= target:
    problems.append(f"KG {kg['kg_percent']:.4f} % > {target} %")
head = (f"{three['clip']!r}: {kg['V']} vertices, {kg['F']} frames, KG {kg['kg_percent']:.4f} % "
        f"against three.js (max abs {kg['max_abs']:.3g})")
print(("ok " if not problems else "bad ") + head + ("; " + "; ".join(problems) if problems else ""))
EOF
)
  case "$verdict" in
    ok*) echo "PASS $label: ${verdict#ok }"; passed=$((passed + 1)) ;;
    *) echo "FAIL $label: ${verdict#bad }"; failed=$((failed + 1)) ;;
  esac
done
echo "gltf-threeref: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
