#!/usr/bin/env bash
# The current-LAMMPS tier: GRANVIB against the LAMMPS releases Debian ships as sources
# (trixie: 4 Feb 2025, sid: 4 Jul 2026; bookworm: 29 Sep 2021, the version of route 1, here
# built from source with PLUGIN), by every install route, with the LAMMPS pytest suite
# (unittest/lammps: collisions, restitution, ledger closure, 1 vs 2 ranks, restart, chunk maps,
# errors) and the ledger of examples/vibrobed/in.vibrobed_small.
#
#   tools/test_lammps_current.sh [--suites "bookworm trixie sid"] [--kinds "serial mpi omp"]
#                                [--routes "plugin package make prefix"] [--append]
#                                [--update-yaml]
#
# kinds: serial, mpi, omp (MPI with OpenMP and the OPENMP package: the suite, then the /omp
# styles through -sf omp against the plain ones, unittest/lammps/test_omp.py; not by default).
# routes: plugin, package, make (the defaults) and prefix: the plugin built against a LAMMPS
# install (cmake --install of the plugin route's build folder) instead of its build folder.
#
# For each suite: the orig tarball of Debian's lammps source package (apt-get source
# --download-only with a private apt configuration made from the machine's own apt sources;
# cached under build/, never committed; tools/lammps_sources.sh), unpacked; for each kind (serial, MPI): LAMMPS built with
# CMake (GRANULAR, PLUGIN, shared library; ccache and a kept build folder make reruns cheap), then
#   plugin   the project's CMake builds granvibplugin.so against that build folder; lmp loads it
#            from LAMMPS_PLUGIN_PATH
#   package  tools/install_lammps_package.sh puts GRANVIB into the source tree, the same build
#            folder is reconfigured with -DPKG_GRANVIB=on (only what changes is recompiled);
#            on LAMMPS 4 Jul 2026 also LAMMPS' own force-style harness: that folder with
#            -DENABLE_TESTING=on (googletest from Debian's /usr/src/googletest, libyaml-dev)
#            builds test_fix_timestep and runs it on unittest/lammps/force-styles/*.yaml
#            (fix granvib/base, granvib/wall, granvib/ledger with compute granvib/power: positions,
#            velocities and global vectors after a run, after a restart, against the reference
#            data in the files; --update-yaml regenerates that data with the harness's -u)
#   make     (serial and mpi kinds) a copy of the tree built with LAMMPS' make: make yes-granular
#            yes-granvib serial (or mpi: Open MPI's mpicxx)
# Results: build/current/results.txt (one line per version, kind and route; --append adds to it
# instead of starting it afresh) and the exit status (non-zero if any suite failed). Run as root on Debian (installs ccache).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GRANVIB_BUILD:-$here/build}
suites="bookworm trixie sid"
kinds="serial mpi"
routes="plugin package make"
append=0
update_yaml=0
while [ $# -gt 0 ]; do
  case "$1" in
    --suites) suites=$2; shift 2 ;;
    --kinds) kinds=$2; shift 2 ;;
    --routes) routes=$2; shift 2 ;;
    --append) append=1; shift ;;
    --update-yaml) update_yaml=1; shift ;;
    -h|--help) sed -n '2,35p' "$0"; exit 0 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
jobs=${GRANVIB_JOBS:-2}
cur=$build/current
srcroot=$build/current-src
mkdir -p "$cur"
export CCACHE_DIR=${CCACHE_DIR:-$build/ccache}
results=$cur/results.txt
[ "$append" = 1 ] || : >"$results"
fail=0
log() { echo "[lammps-current] $*" >&2; }

# what the tier needs besides the default set-up
"$here/tools/setup.sh" "$build" >/dev/null 2>&1 || "$here/tools/setup.sh" "$build"
if ! command -v ccache >/dev/null; then
  log "installing ccache"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends ccache >/dev/null
fi
# LAMMPS' force-style harness reads its YAML files with libyaml
if ! dpkg-query -W -f='${Status}' libyaml-dev 2>/dev/null | grep -q "ok installed"; then
  log "installing libyaml-dev"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends libyaml-dev >/dev/null
fi

# the sources of each suite (tools/lammps_sources.sh: cached download and unpacked tree)
sources=$("$here/tools/lammps_sources.sh" --build "$build" $suites) || fail=1

# LAMMPS built with CMake in $cur/<date>-<kind>, GRANVIB package on or off
build_lammps() {
  local tree=$1 bdir=$2 kind=$3 pkg=$4 mpi=off omp=off
  [ "$kind" = mpi ] && mpi=on
  [ "$kind" = omp ] && mpi=on && omp=on
  cmake -S "$tree/cmake" -B "$bdir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" \
    -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache \
    -DBUILD_SHARED_LIBS=on -DBUILD_MPI=$mpi -DBUILD_OMP=$omp -DPKG_OPENMP=$omp -DPKG_GRANULAR=on -DPKG_PLUGIN=on \
    -DPKG_GRANVIB=$pkg -DENABLE_TESTING=off -DBUILD_TOOLS=off -DBUILD_LAMMPS_SHELL=off -DWITH_JPEG=off -DWITH_PNG=off \
    -DWITH_FFMPEG=off -DWITH_GZIP=off -DWITH_CURL=off -DLAMMPS_MACHINE= >"$bdir.cmake.log" 2>&1 ||
    { tail -20 "$bdir.cmake.log" >&2; return 1; }
  cmake --build "$bdir" -j "$jobs" >"$bdir.build.log" 2>&1 || { grep -B2 -A8 'error' "$bdir.build.log" | head -40 >&2; return 1; }
}

# LAMMPS' force-style harness (test_fix_timestep) on the GRANVIB YAML files, in the package
# build folder reconfigured with the tests on; one line into $results
run_yaml() {
  local label=$1 bdir=$2 tree=$3 ver=$4 gt=$cur/googletest-debian.tar.gz sha exe y out n=0 bad=0
  local tb top d
  [ -f "$gt" ] || tar czf "$gt" -C /usr/src googletest
  # LAMMPS' unittest CMake adds three example folders the unpacked tree leaves out: from the
  # cached orig tarball
  tb=$(ls "$srcroot/$ver"/lammps_*.orig.tar.* 2>/dev/null | head -1)
  for d in examples/plugins examples/COUPLE/plugin examples/COUPLE/simple; do
    [ -d "$tree/$d" ] || [ -z "$tb" ] || {
      top=$(tar tf "$tb" | grep -m1 "$d/" | sed "s|$d/.*||")
      tar xf "$tb" -C "$tree" --strip-components="$(echo -n "$top" | tr -cd / | wc -c)" \
        "$top$d"
    }
  done
  sha=$(sha256sum "$gt" | cut -d' ' -f1)
  if ! cmake "$bdir" -DENABLE_TESTING=on -DGTEST_URL="file://$gt" -DGTEST_SHA256="$sha" \
         >"$bdir.yaml.cmake.log" 2>&1 ||
     ! cmake --build "$bdir" --target test_fix_timestep -j "$jobs" >"$bdir.yaml.build.log" 2>&1; then
    tail -n 20 "$bdir.yaml.cmake.log" "$bdir.yaml.build.log" >&2
    echo "$label: force-style YAML: BUILD FAILED" | tee -a "$results"; fail=1
    return
  fi
  exe=$(find "$bdir" -name test_fix_timestep -type f -perm -u+x | head -1)
  local passed=()
  for y in "$here"/unittest/lammps/force-styles/fix-timestep-*.yaml; do
    n=$((n + 1))
    if [ "$update_yaml" = 1 ]; then
      "$exe" "$y" -d "$here/unittest/lammps/force-styles" -u >"$bdir.yaml.update.log" 2>&1 || true
    fi
    # FixTimestep.plain must run and pass (the omp and kokkos variants skip: no such styles)
    if out=$("$exe" "$y" -d "$here/unittest/lammps/force-styles" 2>&1) &&
       echo "$out" | grep -q '^\[       OK \] FixTimestep.plain'; then
      passed+=("$(basename "$y" .yaml)")
    else
      bad=$((bad + 1))
      echo "$out" | grep -E 'Failure|FAILED|Expected|Which is|ERROR|Error' | head -20 >&2
    fi
  done
  [ $bad -eq 0 ] || fail=1
  echo "$label: force-style YAML (test_fix_timestep): $((n - bad)) of $n pass (${passed[*]})" |
    tee -a "$results"
}

# the LAMMPS pytest suite and the small example's ledger; one line into $results
run_suite() {
  local label=$1 lmp=$2 kind=$3; shift 3    # remaining: VAR=value environment entries
  local envs=("GRANVIB_LMP=$lmp" "GRANVIB_ROOT=$here" "PYTHONDONTWRITEBYTECODE=1" "$@")
  [ "$kind" = serial ] && envs+=("GRANVIB_LMP_SERIAL=1")
  local out rc=0 summary led1 led2=""
  # test_omp.py runs where the LAMMPS has the OPENMP package (the omp kind), skips elsewhere
  local tests=(test_potentials.py test_collisions.py test_base_motion.py test_ledger.py test_errors.py
               test_guard_rails.py test_numerics.py test_groups.py test_pair_styles.py
               test_rotation.py test_contact_models.py test_omp.py test_coding_standard.py)
  out=$(cd "$here/unittest/lammps" && env "${envs[@]}" /usr/bin/python3 -m pytest -q -p no:cacheprovider \
        "${tests[@]}" 2>&1) || rc=$?
  summary=$(echo "$out" | tail -1)
  [ $rc -eq 0 ] || { fail=1; echo "$out" | grep -E '^(FAILED|ERROR)' | head -20 >&2 || true; }
  local tmp; tmp=$(mktemp -d)
  # the example as it ships, after the prelude if there is one
  local prelude=""
  for e in "$@"; do case "$e" in GRANVIB_LMP_PRELUDE=*) prelude=${e#GRANVIB_LMP_PRELUDE=} ;; esac; done
  printf '%s\ninclude %s\n' "$prelude" "$here/examples/vibrobed/in.vibrobed_small" >"$tmp/in.small"
  led1=$(cd "$tmp" && env "${envs[@]}" "$lmp" -in in.small -var potdir "$here/potentials" \
         -log none 2>&1 | grep '^LEDGER' | tail -1) || true
  local ledomp=""
  if [ "$kind" = omp ]; then
    ledomp=$(cd "$tmp" && env "${envs[@]}" OMP_NUM_THREADS=2 "$lmp" -sf omp -pk omp 2 -in in.small \
             -var potdir "$here/potentials" -log none 2>&1 | grep '^LEDGER' | tail -1) || true
    [ -n "$ledomp" ] || { fail=1; ledomp="LEDGER (none: the example failed)"; }
  fi
  if [ "$kind" = mpi ] || [ "$kind" = omp ]; then
    led2=$(cd "$tmp" && env "${envs[@]}" mpirun --allow-run-as-root --oversubscribe -np 2 "$lmp" \
           -in in.small -var potdir "$here/potentials" -log none 2>&1 | grep '^LEDGER' | tail -1) || true
  fi
  rm -rf "$tmp"
  [ -n "$led1" ] || { fail=1; led1="LEDGER (none: the example failed)"; }
  {
    echo "$label: pytest: $summary"
    echo "$label: 1 rank  $led1"
    [ -z "$led2" ] || echo "$label: 2 ranks $led2"
    [ -z "$ledomp" ] || echo "$label: 1 rank, -sf omp, 2 threads $ledomp"
  } | tee -a "$results"
}

# the 2021 reference: Debian's LAMMPS with lmp_granvib (the default build)
if [ -x "$build/bin/lmp_granvib" ]; then
  tmp=$(mktemp -d)
  led=$(cd "$tmp" && "$build/bin/lmp_granvib" -in "$here/examples/vibrobed/in.vibrobed_small" \
        -var potdir "$here/potentials" -log none 2>&1 | grep '^LEDGER' | tail -1) || true
  rm -rf "$tmp"
  echo "29 Sep 2021 (Debian lmp_granvib): 1 rank  $led" | tee -a "$results"
fi

ndone=0
# (the loop reads the list from fd 3: LAMMPS, mpirun and pytest inside it read stdin)
while read -r suite ver tree <&3; do
  [ -n "$tree" ] || continue
  ndone=$((ndone + 1))
  date=$(basename "$tree")
  lver=$(sed -n 's/^#define LAMMPS_VERSION "\(.*\)"/\1/p' "$tree/src/version.h")
  for kind in $kinds; do
    bdir=$cur/$date-$kind
    if [[ " $routes " == *" plugin "* ]]; then
      log "$lver $kind: LAMMPS (CMake) without GRANVIB"
      if build_lammps "$tree" "$bdir" "$kind" off; then
        pdir=$cur/plugin-$date-$kind
        log "$lver $kind: plugin"
        if cmake -S "$here" -B "$pdir" -DGRANVIB_LAMMPS_BUILD="$bdir" -DGRANVIB_WITH_BENCH=OFF \
             -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >"$pdir.cmake.log" 2>&1 &&
           cmake --build "$pdir" --target granvibplugin -j "$jobs" >"$pdir.build.log" 2>&1; then
          # LAMMPS loads plugins from LAMMPS_PLUGIN_PATH at start-up from 2022 on; 2021 needs
          # a "plugin load" in the input
          if grep -q plugin_auto_load "$tree/src/PLUGIN/plugin.cpp"; then
            run_suite "$lver $kind plugin" "$bdir/lmp" "$kind" "LAMMPS_PLUGIN_PATH=$pdir/plugin"
          else
            run_suite "$lver $kind plugin" "$bdir/lmp" "$kind" \
              "GRANVIB_LMP_PRELUDE=plugin load $pdir/plugin/granvibplugin.so"
          fi
        else
          tail -30 "$pdir.cmake.log" "$pdir.build.log" >&2
          echo "$lver $kind plugin: BUILD FAILED" | tee -a "$results"; fail=1
        fi
      else
        echo "$lver $kind: LAMMPS BUILD FAILED" | tee -a "$results"; fail=1
      fi
    fi
    if [[ " $routes " == *" prefix "* ]]; then
      # the plugin against a LAMMPS install prefix (the build folder without GRANVIB, installed)
      prefix=$cur/$date-$kind-prefix
      log "$lver $kind: plugin against the install prefix $prefix"
      # the unpacked tree has no doc, bench and potentials (tools/lammps_sources.sh), which the
      # install copies: empty stand-ins
      mkdir -p "$tree/doc" "$tree/bench" "$tree/potentials"
      [ -f "$tree/doc/lammps.1" ] || : >"$tree/doc/lammps.1"
      if build_lammps "$tree" "$bdir" "$kind" off &&
         cmake --install "$bdir" --prefix "$prefix" >"$prefix.install.log" 2>&1; then
        pdir=$cur/plugin-prefix-$date-$kind
        if cmake -S "$here" -B "$pdir" -DGRANVIB_LAMMPS_BUILD="$prefix" \
             -DGRANVIB_LAMMPS_SOURCE="$tree" -DGRANVIB_WITH_BENCH=OFF \
             -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >"$pdir.cmake.log" 2>&1 &&
           cmake --build "$pdir" --target granvibplugin -j "$jobs" >"$pdir.build.log" 2>&1; then
          penv=("LAMMPS_PLUGIN_PATH=$pdir/plugin")
          grep -q plugin_auto_load "$tree/src/PLUGIN/plugin.cpp" ||
            penv=("GRANVIB_LMP_PRELUDE=plugin load $pdir/plugin/granvibplugin.so")
          # the installed lmp finds the installed liblammps through its RUNPATH or LD_LIBRARY_PATH
          libdir=$(dirname "$(find "$prefix" -name 'liblammps*.so*' | head -1)")
          run_suite "$lver $kind prefix" "$prefix/bin/lmp" "$kind" "${penv[@]}" \
            "LD_LIBRARY_PATH=$libdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
        else
          tail -30 "$pdir.cmake.log" "$pdir.build.log" >&2
          echo "$lver $kind prefix: BUILD FAILED" | tee -a "$results"; fail=1
        fi
      else
        echo "$lver $kind prefix: LAMMPS BUILD OR INSTALL FAILED" | tee -a "$results"; fail=1
      fi
    fi
    if [[ " $routes " == *" package "* ]]; then
      log "$lver $kind: package route (CMake, -DPKG_GRANVIB=on)"
      "$here/tools/install_lammps_package.sh" "$tree" >/dev/null
      if build_lammps "$tree" "$bdir" "$kind" on; then
        run_suite "$lver $kind package" "$bdir/lmp" "$kind"
        [ "$date" != 20260704 ] || run_yaml "$lver $kind package" "$bdir" "$tree" "$ver"
      else
        echo "$lver $kind package: BUILD FAILED" | tee -a "$results"; fail=1
      fi
    fi
    if [[ " $routes " == *" make "* ]] && { [ "$kind" = serial ] || [ "$kind" = mpi ]; }; then
      log "$lver $kind: package route (make yes-granvib $kind)"
      # one copy of the tree for both machines (make keeps their objects apart: Obj_serial,
      # Obj_mpi)
      mtree=$srcroot/$date-make
      if [ ! -f "$mtree/.version" ] || [ "$(cat "$mtree/.version")" != "$ver" ]; then
        rm -rf "$mtree"; cp -a "$tree" "$mtree"
      fi
      "$here/tools/install_lammps_package.sh" "$mtree" >/dev/null
      if [ "$kind" = serial ]; then
        mk=(serial CC="ccache g++" CCFLAGS="-O2 -std=c++17" LINK="g++" LINKFLAGS="-O -std=c++17")
      else
        mk=(mpi CC="ccache mpicxx" CCFLAGS="-O2 -std=c++17" LINK="mpicxx" LINKFLAGS="-O -std=c++17")
      fi
      if (cd "$mtree/src" && make -s yes-granular yes-granvib >/dev/null &&
          make -j "$jobs" "${mk[@]}" >"$cur/$date-make-$kind.build.log" 2>&1); then
        run_suite "$lver $kind make" "$mtree/src/lmp_$kind" "$kind"
      else
        grep -B2 -A8 'error' "$cur/$date-make-$kind.build.log" | head -40 >&2
        echo "$lver $kind make: BUILD FAILED" | tee -a "$results"; fail=1
      fi
    fi
  done
done 3<<<"$sources"
if [ "$ndone" -ne "$(echo $suites | wc -w)" ]; then
  log "only $ndone of the suites $suites were tested"; fail=1
fi
log "results in $results"
exit $fail
