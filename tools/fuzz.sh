#!/usr/bin/env bash
# libFuzzer on the hard engine's scene parser (fuzz/scene_fuzzer.cpp).
#   tools/fuzz.sh              build in build-fuzz/ and fuzz for $GRANVIB_FUZZ_TIME s (default 60)
#   tools/fuzz.sh FILE...      run the target once on each FILE (reproduce a crash artifact)
# Installs clang and libclang-rt-14-dev (Debian) when missing. The corpus grows in
# build-fuzz/corpus (seeded from examples/scenes, examples/paper and unittest/edmd/data);
# crashes are written to build-fuzz/artifacts/ and make the script exit non-zero. Inputs that
# once failed are kept in fuzz/regressions/ and replayed before every fuzzing run.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
out=${GRANVIB_FUZZ_BUILD:-$here/build-fuzz}
time_s=${GRANVIB_FUZZ_TIME:-60}
cxx=$(command -v clang++-14 || command -v clang++ || true)
rt=$(ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a 2>/dev/null | head -1 || true)
if [ -z "$cxx" ] || [ -z "$rt" ]; then
  echo "[fuzz] installing clang libclang-rt-14-dev" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends clang-14 libclang-rt-14-dev >/dev/null
  cxx=$(command -v clang++-14 || command -v clang++)
fi
mkdir -p "$out/corpus" "$out/artifacts"
bin=$out/scene_fuzzer
srcs=("$here/fuzz/scene_fuzzer.cpp" "$here/tools/edmd/scene.cpp" "$here/tools/edmd/scene.h"
      "$here/python/granvib/scene_schema.toml" "$here/tools/gen_scene_schema.py")
rebuild=0
[ -x "$bin" ] || rebuild=1
for s in "${srcs[@]}"; do [ "$s" -nt "$bin" ] && rebuild=1; done
if [ $rebuild -eq 1 ]; then
  echo "[fuzz] building $bin with $cxx" >&2
  mkdir -p "$out/generated"
  /usr/bin/python3 "$here/tools/gen_scene_schema.py" "$here/python/granvib/scene_schema.toml" \
                   "$out/generated/scene_schema.h"
  "$cxx" -std=c++17 -g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined \
         -fno-sanitize-recover=undefined -I"$here/tools/edmd" -I"$here/src/GRANVIB" -I"$out/generated" \
         "$here/fuzz/scene_fuzzer.cpp" "$here/tools/edmd/scene.cpp" -o "$bin.tmp"
  mv "$bin.tmp" "$bin"
fi
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
if [ $# -gt 0 ]; then
  exec "$bin" "$@"
fi
# known crashers first (fuzz/regressions/): each must now pass
regs=("$here"/fuzz/regressions/*)
if [ -e "${regs[0]}" ]; then
  echo "[fuzz] replaying ${#regs[@]} regression input(s) from fuzz/regressions/" >&2
  "$bin" "${regs[@]}" 2>"$out/regressions.log" || { rc=$?; grep -E "^(scene_fuzzer:|Running:)" "$out/regressions.log" | tail -20 >&2; exit $rc; }
fi
seeds=$out/seeds
rm -rf "$seeds"; mkdir -p "$seeds"
for f in "$here"/examples/scenes/*.toml "$here"/examples/paper/*.toml "$here"/unittest/edmd/data/*.toml; do
  [ -f "$f" ] && cp "$f" "$seeds/$(basename "$(dirname "$f")")_$(basename "$f")"
done
printf -- '--set base.waveform=sine\n[system]\nparticles = 10\n' >"$seeds/override_sine.toml"
printf -- '[soft]\nlevel = "1e-3"\ntc = 1e-3\n' >"$seeds/soft_level.toml"
echo "[fuzz] fuzzing for ${time_s} s (corpus $out/corpus)" >&2
cd "$out"
"$bin" -max_total_time="$time_s" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
       -dict="$here/fuzz/scene.dict" -artifact_prefix="$out/artifacts/" -print_final_stats=1 \
       "$out/corpus" "$seeds" 2>"$out/fuzz.log" || { rc=$?; tail -60 "$out/fuzz.log" >&2; exit $rc; }
grep -E "^(stat::|Done|#[0-9]+ *DONE)" "$out/fuzz.log" | tail -8 >&2 || true
echo "[fuzz] no crash in ${time_s} s" >&2
