#!/usr/bin/env bash
# The main job: set-up + build, then the paper's headline scene (N = 2100, R = 14.5, A = 0.348,
# nu = 1.13, c = 0.91, c_w = 0.68, c_b = 0.88) with the hard-sphere engine; prints the energy
# ledger and beta and writes the outputs to runs/headline-hard (or $1).
#   tools/main.sh [OUTDIR] [--soft]     --soft also runs the LAMMPS (soft-sphere) engine
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GRANVIB_BUILD:-$here/build}
out=$here/runs/headline
soft=0
for a in "$@"; do
  case "$a" in --soft) soft=1 ;; *) out=$a ;; esac
done
"$here/tools/build.sh"
export PYTHONPATH="$here/python${PYTHONPATH:+:$PYTHONPATH}" GRANVIB_BUILD="$build"
scene=$here/examples/scenes/headline.toml
/usr/bin/python3 -m granvib run "$scene" --engine hard --out "$out-hard"
/usr/bin/python3 -m granvib show "$out-hard"
if [ $soft -eq 1 ]; then
  /usr/bin/python3 -m granvib run "$scene" --engine soft --np 2 --out "$out-soft"
  /usr/bin/python3 -m granvib compare "$out-hard" "$out-soft"
fi
echo "outputs: $out-hard${soft:+ }$( [ $soft -eq 1 ] && echo "$out-soft")"
