#!/usr/bin/python3
"""Cache lines per event of a granvib-edmd-bench window, from valgrind's cache simulation.

Timings on this VM drift by up to 1.5x within minutes; the number of lines an event needs from
beyond each cache level does not. This runs one bench command under callgrind with its cache
simulator, the first level set to the size of the machine's L2 and the last to the cache it has
beyond L2 (granvib-memlat finds it: ~6 MB on the 2-core VM), collecting only the bench's timed windows (its client
requests), and prints per event: instructions, and read / write lines missing each level.

  bench/edmd/cache_lines.py -- build/bin/granvib-edmd-bench --repeat 1 --no-headline \\
      --sizes 210000 --warm 4 --measure 0.1

Notes: valgrind does not model software prefetches or the hardware prefetchers, so these are the
lines the loads and stores need (a prefetched line still counts); the simulated caches are
LRU. The per-source-line split: callgrind_annotate --auto=yes --show=D1mr,DLmr --sort=D1mr OUT
with --keep OUT (bench/edmd/README.md). The misses no prefetch covers
(the ones an event waits for): run a build configured with
-DCMAKE_CXX_FLAGS_RELEASE="-O3 -DNDEBUG -g -DGRANVIB_PREFETCH_AS_LOAD", where each prefetch is a
one-byte load; the prefetches' lines then appear on the prefetch's source line.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

SEED = re.compile(r"^\s+seed \d+: (\d+) events,", re.M)


def parse_totals(path):
    events, totals = None, None
    with open(path) as f:
        for line in f:
            if line.startswith("events:"):
                events = line.split()[1:]
            elif line.startswith("totals:") or line.startswith("summary:"):
                totals = [int(x) for x in line.split()[1:]]
    if not events or totals is None:
        sys.exit(f"cache_lines: no event totals in {path}")
    return dict(zip(events, totals + [0] * (len(events) - len(totals))))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--l2", default="1048576,8", help="first simulated level: bytes,ways")
    ap.add_argument("--llc", default="6291456,12", help="last simulated level: bytes,ways")
    ap.add_argument("--keep", help="keep the callgrind output in this file")
    ap.add_argument("cmd", nargs=argparse.REMAINDER, help="-- BENCH ARGS (without --verbose)")
    args = ap.parse_args()
    cmd = args.cmd[1:] if args.cmd[:1] == ["--"] else args.cmd
    if not cmd:
        ap.error("no bench command after --")
    out = args.keep or tempfile.mkstemp(prefix="cache_lines.", suffix=".out")[1]
    try:
        vg = ["valgrind", "--tool=callgrind", "--collect-atstart=no", "--cache-sim=yes",
              f"--D1={args.l2},64", f"--LL={args.llc},64", f"--callgrind-out-file={out}"]
        r = subprocess.run(vg + cmd + ["--verbose"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
        if r.returncode:
            sys.exit(f"cache_lines: the command failed (exit {r.returncode}):\n{r.stderr[-2000:]}")
        n = sum(int(m) for m in SEED.findall(r.stdout))
        if n == 0:
            sys.exit("cache_lines: no 'seed' lines with an event count in the bench output")
        t = parse_totals(out)
    finally:
        if not args.keep and os.path.exists(out):
            os.remove(out)
    l2 = int(args.l2.split(",")[0]) >> 10
    llc = int(args.llc.split(",")[0]) >> 10
    print(f"events {n}  instructions/event {t.get('Ir', 0) / n:.1f}")
    print(f"lines/event beyond {l2} kB: read {t.get('D1mr', 0) / n:.2f} "
          f"write {t.get('D1mw', 0) / n:.2f}")
    print(f"lines/event beyond {llc} kB: read {t.get('DLmr', 0) / n:.2f} "
          f"write {t.get('DLmw', 0) / n:.2f}")


if __name__ == "__main__":
    main()
