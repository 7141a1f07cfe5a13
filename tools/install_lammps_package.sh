#!/usr/bin/env bash
# Installs GRANVIB into a LAMMPS source tree as one of its packages:
#   copies src/GRANVIB to LAMMPS/src/GRANVIB, adds GRANVIB to the package list of LAMMPS' CMake
#   (cmake/CMakeLists.txt, STANDARD_PACKAGES: -DPKG_GRANVIB=on) and of its make build
#   (src/Makefile, PACKAGE: make yes-granvib). Needs the GRANULAR package at build time.
# Usage: tools/install_lammps_package.sh LAMMPS_SOURCE_TREE     (idempotent; re-run to update)
# Then, CMake:  cmake -S LAMMPS/cmake -B build -DPKG_GRANULAR=on -DPKG_GRANVIB=on && cmake --build build
#       make:   cd LAMMPS/src && make yes-granular yes-granvib && make serial   (or make mpi)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
[ $# -eq 1 ] || { sed -n '2,9p' "$0" >&2; exit 2; }
tree=$(cd "$1" && pwd)
for f in src/lammps.h src/Makefile cmake/CMakeLists.txt src/GRANULAR/pair_gran_hooke_history.h; do
  [ -f "$tree/$f" ] || { echo "install_lammps_package: $tree/$f not found (not a LAMMPS source tree?)" >&2; exit 1; }
done
# the package folder: sources, headers and its README
rm -rf "$tree/src/GRANVIB"
mkdir -p "$tree/src/GRANVIB"
cp "$here"/src/GRANVIB/*.cpp "$here"/src/GRANVIB/*.h "$here"/src/GRANVIB/README "$tree/src/GRANVIB/"
# LAMMPS' CMake reads the package names from its own list
cm="$tree/cmake/CMakeLists.txt"
if ! grep -Eq '^[[:space:]]+GRANVIB$' "$cm"; then
  grep -q '^set(STANDARD_PACKAGES$' "$cm" ||
    { echo "install_lammps_package: no 'set(STANDARD_PACKAGES' list in $cm" >&2; exit 1; }
  sed -i '/^set(STANDARD_PACKAGES$/a\  GRANVIB' "$cm"
fi
# make: the PACKAGE list of src/Makefile (make yes-granvib, make package-status)
mk="$tree/src/Makefile"
if ! grep -Eq '^[[:space:]]+granvib \\$' "$mk"; then
  grep -q '^PACKAGE = \\$' "$mk" ||
    { echo "install_lammps_package: no 'PACKAGE = \\' list in $mk" >&2; exit 1; }
  sed -i '/^PACKAGE = \\$/a\	granvib \\' "$mk"
fi
ver=$(sed -n 's/^#define LAMMPS_VERSION "\(.*\)"/\1/p' "$tree/src/version.h")
echo "GRANVIB installed into $tree (LAMMPS $ver): cmake -DPKG_GRANVIB=on, or make yes-granvib"
