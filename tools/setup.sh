#!/usr/bin/env bash
# GRANVIB set-up: installs the Debian packages the project needs (idempotent, fast when done),
# fetches Debian's LAMMPS source package (for internal headers) and the sources of the current
# LAMMPS releases (trixie, sid; for the API test) into the build folder, once (cached).
# Usage: tools/setup.sh [BUILD_DIR]     (run as root on Debian bookworm)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
pkgs=(build-essential cmake pkg-config dpkg-dev
      lammps liblammps-dev python3-lammps openmpi-bin libopenmpi-dev
      libtoml11-dev libgtest-dev libgmock-dev libeigen3-dev
      python3-pytest python3-numpy python3-matplotlib python3-tqdm)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
done
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
# deb-src entry derived from the machine's own apt sources (no host is named here)
srcfile=/etc/apt/sources.list.d/granvib-deb-src.sources
need_update=0
if [ ! -f "$srcfile" ]; then
  tmp=$(mktemp)
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    case "$f" in *granvib*) continue ;; esac
    # keep only stanzas of type deb whose components include main, rewrite their type
    awk 'BEGIN{RS="";ORS="\n\n"} /(^|\n)Types:[^\n]*deb/ && /Components:[^\n]*main/ {
           gsub(/(^|\n)#[^\n]*/, ""); sub(/Types:[^\n]*/, "Types: deb-src"); print }' "$f" >>"$tmp"
  done
  if [ -f /etc/apt/sources.list ]; then
    grep -E '^deb ' /etc/apt/sources.list | sed 's/^deb /deb-src /' >/etc/apt/sources.list.d/granvib-deb-src.list || true
  fi
  if [ -s "$tmp" ]; then $SUDO cp "$tmp" "$srcfile"; fi
  rm -f "$tmp"
  need_update=1
fi
if [ ${#missing[@]} -gt 0 ] || [ $need_update -eq 1 ]; then
  echo "[setup] installing: ${missing[*]:-(none; refreshing deb-src)}" >&2
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  [ ${#missing[@]} -eq 0 ] || $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
# LAMMPS source of the installed version (internal headers), unpacked under the build folder
ver=$(dpkg-query -W -f='${source:Version}' lammps)
srcdir=$build/lammps-src
if [ ! -f "$srcdir/.version" ] || [ "$(cat "$srcdir/.version")" != "$ver" ]; then
  echo "[setup] fetching Debian source of lammps $ver" >&2
  rm -rf "$srcdir"; mkdir -p "$srcdir"
  (cd "$srcdir" && apt-get source -qq --download-only "lammps=$ver" >/dev/null &&
     dpkg-source -x --no-check ./*.dsc tree >/dev/null)
  echo "$ver" >"$srcdir/.version"
fi
echo "[setup] ok (lammps $ver, source in $srcdir/tree)" >&2
# the current LAMMPS releases' sources (trixie, sid) the API test compiles against: fetched once
# into $build/current-src (cached; tools/lammps_sources.sh), never by the tests themselves
cached_sources() { "$here/tools/lammps_sources.sh" --build "$build" --cached trixie sid; }
failed_mark=$build/current-src/.fetch-failed
if ! cached_sources >/dev/null 2>&1; then
  if [ -n "$(find "$failed_mark" -mmin -1440 2>/dev/null)" ]; then
    # a fetch failed less than a day ago: not retried on every build (rm the mark to retry now)
    echo "[setup] WARNING: the LAMMPS sources of trixie and sid could not be fetched at" \
         "$(date -r "$failed_mark" '+%F %R'); lammps_api_current is skipped (rm $failed_mark" \
         "to retry now)" >&2
  else
    echo "[setup] fetching the LAMMPS sources of trixie and sid (for lammps_api_current)" >&2
    if "$here/tools/lammps_sources.sh" --build "$build" trixie sid >/dev/null; then
      rm -f "$failed_mark"
    else
      missing_src=$(cached_sources 2>&1 >/dev/null |
                    sed -n 's/.*LAMMPS source of \([a-z]*\) .*/\1/p' || true)
      mkdir -p "$(dirname "$failed_mark")"; touch "$failed_mark"
      echo "[setup] WARNING: could not fetch the LAMMPS sources of $(echo $missing_src) (see the" \
           "messages above); the test lammps_api_current is skipped until tools/setup.sh" \
           "fetches them (retried after a day, or at once after rm $failed_mark)" >&2
    fi
  fi
fi
# Python: make `import granvib` work for Debian's /usr/bin/python3 (points at this checkout)
pth=$(/usr/bin/python3 -c 'import sys; print(next(p for p in sys.path if p.startswith("/usr/local/lib/python3") and p.endswith("dist-packages")))')
mkdir -p "$pth"
if [ "$(cat "$pth/granvib.pth" 2>/dev/null)" != "$here/python" ]; then
  echo "$here/python" | $SUDO tee "$pth/granvib.pth" >/dev/null
fi
