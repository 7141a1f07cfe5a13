#!/usr/bin/env bash
# ASan + UBSan build of both engines (granvib-edmd and the LAMMPS styles) in build-asan/, then the
# unit tier of the tests there. Usage: tools/sanitize.sh [ctest args, default -L unit]
#
# Notes
# - GRANVIB_SANITIZE="address;undefined" adds -fsanitize=address,undefined -fno-sanitize-recover
#   to every project target (granvib_edmd_core, granvib-edmd, the tests, libgranvib.so,
#   lmp_granvib). Debian's liblammps itself is not instrumented: errors inside LAMMPS proper are
#   not seen, but every access made by our styles is.
# - lmp_granvib links the ASan runtime itself, so it runs as is (also under mpirun). A python3
#   process that loads libgranvib.so into an in-process LAMMPS (unittest/python) does not: the
#   runtime must come first, so those tests run with LD_PRELOAD of libasan + libubsan (set here
#   for the whole ctest run; harmless for the instrumented binaries).
# - Leak checking is off (detect_leaks=0): Open MPI and liblammps keep allocations at exit that
#   are not ours and would fail every LAMMPS test.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GRANVIB_ASAN_BUILD:-$here/build-asan}
# reuse the LAMMPS source (internal headers) unpacked by tools/setup.sh for the normal build
lsrc=$here/build/lammps-src/tree
if [ ! -f "$lsrc/src/lammps.h" ]; then
  "$here/tools/setup.sh" "$here/build"
fi
# configure every time (cheap): test folders added since the last run are picked up
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      "-DGRANVIB_SANITIZE=address;undefined" -DGRANVIB_WITH_BENCH=OFF \
      -DGRANVIB_LAMMPS_SOURCE="$lsrc" >/dev/null
cmake --build "$build" -j "$(nproc)" 2>&1 | grep -Ev '^\[ *[0-9]+%\] (Built target|Building|Linking)' || true
test "${PIPESTATUS[0]}" -eq 0
asan=$(gcc -print-file-name=libasan.so)
ubsan=$(gcc -print-file-name=libubsan.so)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=0:halt_on_error=1:print_summary=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LD_PRELOAD="$asan $ubsan"
cd "$build"
if [ $# -eq 0 ]; then set -- -L unit; fi
ctest --output-on-failure -j "$(nproc)" "$@"
