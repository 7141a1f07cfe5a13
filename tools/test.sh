#!/usr/bin/env bash
# The whole default test suite (what CI runs): set-up + build if needed, then every test of the
# "unit" tier through ctest (GoogleTest and pytest). Validation runs: tools/test.sh -L validation
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GRANVIB_BUILD:-$here/build}
"$here/tools/build.sh"
cd "$build"
if [ $# -gt 0 ]; then
  exec ctest --output-on-failure -j "$(nproc)" "$@"
fi
ctest --output-on-failure -j "$(nproc)" -L unit
