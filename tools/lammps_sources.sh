#!/usr/bin/env bash
# Current LAMMPS sources from Debian: the orig tarball of the lammps source package of each apt
# suite named (default: bookworm trixie sid), fetched with apt-get source --download-only through a
# private apt configuration made from the machine's own apt sources (deb-src entries on the same
# mirror; lists, downloads and trees under BUILD, never committed), unpacked without doc,
# examples, bench and potentials. Cached: a second call neither downloads nor unpacks.
# tools/setup.sh calls it; the tests read the cache only (--cached: no network, no apt).
# Usage: tools/lammps_sources.sh [--build BUILD] [--cached] [SUITE ...]
# Prints one line per suite: SUITE VERSION TREE   (exit status 1 if one is missing; with
# --cached, a suite is missing when no earlier call fetched it: BUILD/current-src/suites lists
# what was fetched)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${GRANVIB_BUILD:-$here/build}
cached=0
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --cached) cached=1; shift ;;
    *) break ;;
  esac
done
suites=${*:-bookworm trixie sid}
manifest=$build/current-src/suites
if [ $cached -eq 1 ]; then
  fail=0
  for suite in $suites; do
    line=$(awk -v s="$suite" '$1 == s' "$manifest" 2>/dev/null | tail -1 || true)
    tree=${line##* }
    if [ -z "$line" ] || [ ! -f "$tree/src/lammps.h" ]; then
      echo "[lammps-sources] no cached LAMMPS source of $suite in $build/current-src" >&2
      fail=1
      continue
    fi
    echo "$line"
  done
  exit $fail
fi
# the private lists always hold these suites (and any other asked for): one update serves all
aptsuites=$(echo bookworm trixie sid $suites | tr ' ' '\n' | awk '!seen[$0]++' | tr '\n' ' ')
srcroot=$build/current-src
apt=$build/apt-current
mkdir -p "$srcroot" "$apt"/{lists/partial,cache/archives/partial,parts}
log() { echo "[lammps-sources] $*" >&2; }

# private apt configuration: deb-src entries for the wanted suites on the machine's own mirror
aptopts=(-o "Dir::Etc::SourceList=$apt/sources.list" -o "Dir::Etc::SourceParts=$apt/parts"
         -o "Dir::State::Lists=$apt/lists" -o "Dir::Cache=$apt/cache" -o "APT::Sandbox::User=root")
make_sources() {
  local f uri key
  : >"$apt/sources.list"
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    case "$f" in *granvib*) continue ;; esac
    # the first stanza of type deb with component main whose suites are not -security
    read -r uri key < <(awk 'BEGIN{RS=""} /(^|\n)Types:[^\n]*deb/ && /Components:[^\n]*main/ &&
        !/Suites:[^\n]*-security/ { u=""; k="";
        n=split($0, L, "\n"); for (i=1;i<=n;i++) { if (L[i] ~ /^URIs:/) { split(L[i], a, " "); u=a[2] }
                                                  if (L[i] ~ /^Signed-By:/) { split(L[i], b, " "); k=b[2] } }
        if (u != "") { print u, k; exit } }' "$f") || true
    [ -n "${uri:-}" ] && break
  done
  if [ -z "${uri:-}" ] && [ -f /etc/apt/sources.list ]; then
    uri=$(awk '$1=="deb" && $0 ~ / main/ && $0 !~ /security/ { for (i=2;i<=NF;i++) if ($i ~ /^[a-z]+:\/\//) { print $i; exit } }' /etc/apt/sources.list)
  fi
  [ -n "${uri:-}" ] || { log "no Debian mirror found in the apt sources"; exit 1; }
  local opt=""
  [ -n "${key:-}" ] && opt="[signed-by=$key] "
  for s in $aptsuites; do echo "deb-src ${opt}$uri $s main" >>"$apt/sources.list"; done
}
make_sources
if [ -z "$(find "$apt/lists" -name '*Sources*' -mmin -1440 2>/dev/null | head -1)" ] ||
   [ "$(cat "$apt/.suites" 2>/dev/null)" != "$aptsuites" ]; then
  log "apt-get update (private lists, suites: $aptsuites)"
  apt-get "${aptopts[@]}" update -qq
  echo "$aptsuites" >"$apt/.suites"
fi

# version of lammps in a suite, from the private lists
suite_version() {
  apt-cache "${aptopts[@]}" madison lammps 2>/dev/null |
    awk -F' *[|] *' -v s="$1/main" '$NF ~ " "s" Sources$" { print $2 }' | sort -V | tail -1 | grep .
}

# orig tarball downloaded and unpacked into $srcroot/<YYYYMMDD> (without doc, examples, bench,
# potentials); prints the tree
get_tree() {
  local ver=$1 date dl tb tmp
  date=${ver%%[+.~-]*}
  local tree=$srcroot/$date
  if [ ! -f "$tree/.version" ] || [ "$(cat "$tree/.version")" != "$ver" ]; then
    dl=$srcroot/$ver
    mkdir -p "$dl"
    if ! ls "$dl"/lammps_*.orig.tar.* >/dev/null 2>&1; then
      log "downloading lammps $ver (source package)"
      # the .dsc may be missing from the mirror; the orig tarball is all that is needed
      (cd "$dl" && apt-get "${aptopts[@]}" source --download-only -qq "lammps=$ver" >/dev/null 2>&1) || true
    fi
    tb=$(ls "$dl"/lammps_*.orig.tar.* 2>/dev/null | head -1)
    [ -n "$tb" ] || { log "no orig tarball for lammps $ver"; return 1; }
    log "unpacking $(basename "$tb")"
    rm -rf "$tree" "$tree.tmp"; mkdir -p "$tree.tmp"
    tar xf "$tb" -C "$tree.tmp" --exclude=doc --exclude=examples --exclude=bench --exclude=potentials
    # some tarballs have a top folder, some not
    if [ "$(ls "$tree.tmp" | wc -l)" -eq 1 ] && [ -d "$tree.tmp/$(ls "$tree.tmp")/src" ]; then
      mv "$tree.tmp/$(ls "$tree.tmp")" "$tree"; rmdir "$tree.tmp"
    else
      mv "$tree.tmp" "$tree"
    fi
    echo "$ver" >"$tree/.version"
  fi
  echo "$tree"
}


fail=0
for suite in $suites; do
  ver=$(suite_version "$suite") || { log "no lammps source package in $suite"; fail=1; continue; }
  tree=$(get_tree "$ver") || { fail=1; continue; }
  echo "$suite $ver $tree"
  # the manifest --cached reads: one line per suite, the newest fetch last
  { grep -v "^$suite " "$manifest" 2>/dev/null || true; echo "$suite $ver $tree"; } >"$manifest.tmp"
  mv "$manifest.tmp" "$manifest"
done
exit $fail
