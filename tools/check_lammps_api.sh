#!/usr/bin/env bash
# Syntax-only compile of every GRANVIB source (styles, plugin, registration) against the LAMMPS
# headers of Debian's installed version (29 Sep 2021, C++11 as that LAMMPS builds) and of the
# current releases Debian ships as sources (trixie, sid: C++17), serial (STUBS) headers; plus a
# probe that the API granvib_compat.h detects is the tree's. Fast (~20 s). It never downloads:
# tools/setup.sh fetches the current sources (tools/lammps_sources.sh) into BUILD/current-src;
# where they are missing it exits with status 77 (CTest: skipped) and says which.
# Usage: tools/check_lammps_api.sh [BUILD]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-${GRANVIB_BUILD:-$here/build}}
gen=$(mktemp -d)
trap 'rm -rf "$gen"' EXIT
# the style lists the plugin and the registration include (as cmake/granvib_styles.cmake makes them)
for kind in Fix Compute Pair; do
  lc=$(echo "$kind" | tr A-Z a-z)
  for h in "$here"/src/GRANVIB/*.h; do
    grep -Eq "^[[:space:]]*${kind}Style[[:space:]]*\(" "$h" && echo "#include \"$(basename "$h")\""
  done >"$gen/granvib_style_$lc.h"
done
trees=("29Sep2021:$build/lammps-src/tree:c++11:0")
while read -r suite ver tree; do
  trees+=("$suite-$ver:$tree:c++17:1")
done < <("$here/tools/lammps_sources.sh" --build "$build" --cached trixie sid || true)
if [ ${#trees[@]} -ne 3 ]; then
  echo "check_lammps_api: SKIPPED: the LAMMPS sources of trixie and sid are not in" \
       "$build/current-src (tools/setup.sh fetches them; see its message)" >&2
  exit 77
fi
srcs=("$here"/src/GRANVIB/*.cpp "$here"/src/plugin/granvib_plugin.cpp "$here"/src/driver/granvib_register.cpp)
check_tree() {
  local name=$1 tree=$2 std=$3 expect=$4 f n=0 bad=0 extra
  [ -f "$tree/src/lammps.h" ] || { echo "check_lammps_api: no LAMMPS tree at $tree" >&2; return 1; }
  local flags=(-std="$std" -fsyntax-only -Wall -Wextra -Wno-unused-parameter -I"$here/src/GRANVIB"
               -I"$gen" -I"$here/src/driver" -isystem "$tree/src" -isystem "$tree/src/STUBS")
  [ -f "$tree/src/PLUGIN/lammpsplugin.h" ] && flags+=(-isystem "$tree/src/PLUGIN")
  for f in "${srcs[@]}"; do
    g++ "${flags[@]}" "$f" || { echo "FAILED: $f against $name" >&2; bad=1; }
    n=$((n + 1))
  done
  g++ "${flags[@]}" -DEXPECT_NEW_API="$expect" "$here/unittest/lammps/api/api_probe.cpp" ||
    { echo "FAILED: API detection against $name" >&2; bad=1; }
  echo "check_lammps_api: $name: $n sources + API probe ($std) $([ $bad -eq 0 ] && echo ok || echo FAILED)"
  return $bad
}
pids=()
for t in "${trees[@]}"; do
  IFS=: read -r name tree std expect <<<"$t"
  check_tree "$name" "$tree" "$std" "$expect" &
  pids+=($!)
done
fail=0
for p in "${pids[@]}"; do wait "$p" || fail=1; done
exit $fail
