#!/usr/bin/python3
"""Paired timing of two EDMD benchmark commands on the two cores at the same time.

The machines here are VMs whose speed drifts by up to 1.5x within minutes (other guests on the
host), so before/after numbers taken one after the other are not comparable. This runs A on
cpu 0 and B on cpu 1 simultaneously, then swapped (and with the other process started first:
at N = 210000 the first-started one is ~10 % faster), and reports B/A per seed as the geometric
mean of the two runs, which cancels a per-core and a start-order bias. An A/A run gives the
method's own spread (bench/edmd/README.md).

  bench/edmd/pair_timing.py --passes 5 --a "build/bin/granvib-edmd-bench" \\
      --b "build/bin/granvib-edmd-bench --prefetch 0" -- --repeat 3 --measure 40 --sizes '' --no-strong

Everything after -- is passed to both commands (they must print granvib-edmd-bench --verbose
lines). Output: one line per pass, then the median ratio with its quartiles, and the medians of
the collisions/s of A and B. With --metric ns the ratio is of ns/event instead; A and B at two
sizes then give the cost-per-event ratio measured in one machine state:

  bench/edmd/pair_timing.py --metric ns --a "build/bin/granvib-edmd-bench --sizes 700 --measure 6000" \
      --b "build/bin/granvib-edmd-bench --sizes 210000 --warm 4 --measure 3" -- --repeat 1 --no-headline

That pairing needs the two timed windows to overlap: with the default warm-up (30 time units, the
state every other size is measured in) N = 210000 starts timing ~40 s after N = 700 has finished.
--solo runs A, B, A, B, ..., A one after the other on one core (the other idle) and reports each B
against the geometric mean of the A before and after it (a slow drift of the machine cancels,
a jump during one run does not: use several passes):

  bench/edmd/pair_timing.py --solo --metric ns --passes 5 \
      --a "build/bin/granvib-edmd-bench --sizes 700 --measure 6000" \
      --b "build/bin/granvib-edmd-bench --sizes 210000 --measure 3" -- --repeat 1 --no-headline
"""
import argparse
import math
import os
import re
import shlex
import statistics
import subprocess
import sys

SEED = re.compile(r"\s+seed (\d+): .*, ([0-9.]+) ns/event, ([0-9.e+]+) coll/s")


def parse(out, group):
    v = {}
    for line in out.splitlines():
        m = SEED.match(line)
        if m:
            v[int(m.group(1))] = float(m.group(group))
    return v


def pinned(cmd, common, core):
    """The command line of one bench run on one core, with the per-seed lines on."""
    return ["taskset", "-c", str(core)] + cmd + common + ["--verbose"]


def run_pair(a, b, common, core_a, core_b, a_first, group):
    def start(cmd, core):
        return subprocess.Popen(pinned(cmd, common, core), stdout=subprocess.PIPE, text=True)

    if a_first:
        pa = start(a, core_a)
        pb = start(b, core_b)
    else:
        pb = start(b, core_b)
        pa = start(a, core_a)
    oa, ob = pa.communicate()[0], pb.communicate()[0]
    if pa.returncode or pb.returncode:
        sys.exit(f"pair_timing: a command failed (exit {pa.returncode}, {pb.returncode})")
    return parse(oa, group), parse(ob, group)


def run_one(cmd, common, core, group):
    out = subprocess.run(pinned(cmd, common, core), stdout=subprocess.PIPE, text=True)
    if out.returncode:
        sys.exit(f"pair_timing: a command failed (exit {out.returncode})")
    return parse(out.stdout, group)


def solo(a, b, common, passes, group):
    """A B A B ... A on core 0; per B and seed the ratio to the geometric mean of its A's."""
    ratios, av, bv = [], [], []
    prev = run_one(a, common, 0, group)
    for p in range(passes):
        bb = run_one(b, common, 0, group)
        nxt = run_one(a, common, 0, group)
        for s in sorted(bb):
            if s in prev and s in nxt:
                ratios.append(bb[s] / math.sqrt(prev[s] * nxt[s]))
                av += [prev[s]]
                bv += [bb[s]]
        prev = nxt
        if not ratios:
            sys.exit("pair_timing: no common 'seed' lines in the outputs")
        print(f"pass {p}: median B/A so far {statistics.median(ratios):.3f}", flush=True)
    return ratios, av, bv


def main(argv):
    if "--" in argv:
        k = argv.index("--")
        own, common = argv[:k], argv[k + 1:]
    else:
        own, common = argv, []
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--a", required=True, help="command A (shell words)")
    ap.add_argument("--b", required=True, help="command B (shell words)")
    ap.add_argument("--passes", type=int, default=3)
    ap.add_argument("--metric", choices=["coll", "ns"], default="coll",
                    help="ratio of collisions/s (default) or of ns/event; ns with A and B at two "
                         "sizes gives the cost-per-event ratio under the same machine state")
    ap.add_argument("--solo", action="store_true",
                    help="A and B one after the other on one core (A B A ... A), not at once")
    args = ap.parse_args(own)
    group = 3 if args.metric == "coll" else 2
    unit = "collisions/s" if args.metric == "coll" else "ns/event"
    a, b = shlex.split(args.a), shlex.split(args.b)
    if args.solo:
        ratios, av, bv = solo(a, b, common, args.passes, group)
        report(ratios, av, bv, unit)
        return
    if (os.cpu_count() or 1) < 2:
        sys.exit("pair_timing: needs two cores")
    ratios, av, bv = [], [], []
    for p in range(args.passes):
        a1, b1 = run_pair(a, b, common, 0, 1, p % 2 == 0, group)
        a2, b2 = run_pair(a, b, common, 1, 0, p % 2 == 1, group)
        for s in sorted(a1):
            if s in b1 and s in a2 and s in b2:
                ratios.append(math.sqrt((b1[s] / a1[s]) * (b2[s] / a2[s])))
                av += [a1[s], a2[s]]
                bv += [b1[s], b2[s]]
        if not ratios:
            sys.exit("pair_timing: no 'seed' lines in the output (granvib-edmd-bench --verbose)")
        print(f"pass {p}: median B/A so far {statistics.median(ratios):.3f}", flush=True)
    report(ratios, av, bv, unit)


def report(ratios, av, bv, unit):
    r = sorted(ratios)
    print(f"B/A {unit}: median {statistics.median(r):.3f}  q1 {r[len(r) // 4]:.3f}  "
          f"q3 {r[(3 * len(r)) // 4]:.3f}  n={len(r)};  A median {statistics.median(av):.3e}  "
          f"B median {statistics.median(bv):.3e}")


if __name__ == "__main__":
    main(sys.argv[1:])
