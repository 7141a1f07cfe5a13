#!/usr/bin/env bash
# Set-up (packages, LAMMPS source) + configure + build. Incremental: a second run rebuilds only
# what changed. Usage: tools/build.sh [extra cmake -D options]; build folder $GRANVIB_BUILD or build/
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GRANVIB_BUILD:-$here/build}
"$here/tools/setup.sh" "$build"
if [ ! -f "$build/CMakeCache.txt" ] || [ $# -gt 0 ]; then
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
fi
cmake --build "$build" -j "$(nproc)" 2>&1 | grep -Ev '^\[ *[0-9]+%\] (Built target|Building|Linking)' || true
test "${PIPESTATUS[0]}" -eq 0
