#!/usr/bin/python3
"""GRANVIB vs stock LAMMPS on the same settled bed: same atoms, timestep and steps.

  /usr/bin/python3 bench/lammps/run_bench.py [--lmp build/bin/lmp_granvib] [--repeat 5]
      [--steps-small 10000] [--steps-large 10000] [--ranks 1,2,2:nocma] [--no-control] [--quick]

Stage 1 (in.bench_setup) settles a bed with GRANVIB styles and writes a restart file; stage 2
(in.bench_run) reads it in each mode, runs nsteps and reports LAMMPS' loop time. The modes are
run --repeat times, interleaved (stock, granvib_off, granvib_on, granvib_pow, then again); the
table shows the median and the minimum. On 2 ranks it also keeps LAMMPS' own breakdown (Pair,
Comm, Modify %, CPU use, Nlocal min/max) of the median run.

Control for the MPI speed-up (on unless --no-control): two independent 1-rank stock runs started
together, interleaved with the rest. 2 T_1 / T_together is the parallelism the machine offered
at the time (2.0 on two idle cores): a 2-rank run cannot beat it.
Writes results.md next to this file (or --out).
"""
import argparse
import datetime
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
ALL_MODES = ["stock", "granvib_off", "granvib_on", "granvib_pow"]


LABELS = {"stock": "stock", "granvib_off": "granvib off", "granvib_on": "granvib on",
          "granvib_pow": "granvib on + power every step"}


def clean_env():
    """The environment without the OMPI_*/PMIX_* variables an in-process LAMMPS leaves behind
    (they break a child mpirun)."""
    return {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}


# Open MPI's shared-memory transport copies messages above its eager limit (4 KB) with one
# process_vm_readv system call (CMA "single copy"); on this VM that costs more than it saves: the
# ghost exchange of N = 20000 (~500 atoms, 36 KB per message) spends 20 % of the 2-rank loop in
# Comm with it and 11 % without. The "nocma" variant switches it off for the run (the same as
# exporting OMPI_MCA_btl_vader_single_copy_mechanism=none).
MPI_VARIANTS = {"default": [], "nocma": ["--mca", "btl_vader_single_copy_mechanism", "none"]}


def command(args, exe, np=1, mpi="default"):
    cmd = [exe] + args + ["-log", "none"]
    if np > 1:
        cmd = ([shutil.which("mpirun"), "--allow-run-as-root", "--oversubscribe", "-np", str(np)]
               + MPI_VARIANTS[mpi] + cmd)
    return cmd


def parse(out):
    m = re.findall(r"Loop time of ([0-9.eE+-]+) on", out)
    r = {"loop": float(m[-1])}
    for sec in ("Pair", "Neigh", "Comm", "Modify"):
        s = re.findall(rf"^{sec}\s+\|.*\|\s*([0-9.]+)\s*$", out, re.M)
        if s:
            r[sec] = float(s[-1])
    c = re.findall(r"([0-9.]+)% CPU use", out)
    if c:
        r["cpu"] = float(c[-1])
    n = re.findall(r"^Nlocal:\s+([0-9.]+) ave\s+([0-9.]+) max\s+([0-9.]+) min", out, re.M)
    if n:
        r["nlocal"] = (int(float(n[-1][2])), int(float(n[-1][1])))
    return r


def lmp(args, exe, np=1, cwd=None, mpi="default"):
    p = subprocess.run(command(args, exe, np, mpi), cwd=cwd, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, universal_newlines=True, env=clean_env())
    if p.returncode != 0:
        raise RuntimeError(p.stdout[-3000:])
    return parse(p.stdout)


def together(args, exe, cwd):
    """Two 1-rank runs started at once; their loop times."""
    ps = [subprocess.Popen(command(args, exe), cwd=cwd, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, universal_newlines=True, env=clean_env())
          for _ in range(2)]
    outs = [p.communicate()[0] for p in ps]
    for p, o in zip(ps, outs):
        if p.returncode != 0:
            raise RuntimeError(o[-3000:])
    return [parse(o)["loop"] for o in outs]


def load():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", default=os.path.join(ROOT, "build", "bin", "lmp_granvib"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--steps-small", type=int, default=10000, help="steps at N = 2100")
    ap.add_argument("--steps-large", type=int, default=10000, help="steps at N = 20000")
    ap.add_argument("--ranks", default="1,2,2:nocma",
                    help="MPI runs at N = 20000 (comma-separated ranks[:variant]; variants: "
                    + ", ".join(MPI_VARIANTS) + ")")
    ap.add_argument("--modes", default=",".join(ALL_MODES),
                    help="modes to run (comma-separated, stock first for the ratios)")
    ap.add_argument("--sizes", default="2100,20000", help="systems to run (2100, 20000)")
    ap.add_argument("--no-control", action="store_true", help="skip the two-process control")
    ap.add_argument("--quick", action="store_true", help="small runs (smoke test)")
    ap.add_argument("--stock-wall", choices=["region", "zcylinder"], default="region",
                    help="stock cylinder wall: fix wall/gran/region (every LAMMPS version) or "
                    "fix wall/gran zcylinder (LAMMPS that still has the keyword)")
    ap.add_argument("--out", default=os.path.join(HERE, "results.md"), help="the table (Markdown)")
    a = ap.parse_args()
    modes = [m.strip() for m in a.modes.split(",")]
    if "stock" not in modes or any(m not in ALL_MODES for m in modes):
        ap.error("--modes: a comma-separated subset of " + ", ".join(ALL_MODES)
                 + " that includes stock")
    pot = os.path.join(ROOT, "potentials")
    tmp = tempfile.mkdtemp(prefix="granvib_bench_")
    configs = [x.strip() for x in a.ranks.split(",")]
    for c in configs:
        np_, _, v = c.partition(":")
        if not np_.isdigit() or (v and v not in MPI_VARIANTS):
            ap.error(f"--ranks: {c!r} is not RANKS[:VARIANT] with a variant in "
                     + ", ".join(MPI_VARIANTS))
    systems = [("2100", "14.5", 20000, a.steps_small, ["1"]),
               ("20000", "30.0", 20000, a.steps_large, configs)]
    if a.quick:
        systems = [("2100", "14.5", 2000, 500, ["1"]),
                   ("20000", "30.0", 500, 100, ["1", "2", "2:nocma"])]
    systems = [x for x in systems if x[0] in a.sizes.split(",")]
    started = datetime.datetime.utcnow().strftime("%d %b %Y")
    rows, notes, loads = [], [], []
    for n, r, nsettle, nsteps, cfgs in systems:
        rst = os.path.join(tmp, f"bed{n}.rst")
        lmp(["-in", os.path.join(HERE, "in.bench_setup"), "-var", "N", n, "-var", "R", r,
             "-var", "nsettle", str(nsettle), "-var", "out", rst, "-var", "potdir", pot],
            a.lmp, np=1, cwd=tmp)
        run = ["-in", os.path.join(HERE, "in.bench_run"), "-var", "R", r, "-var", "nsteps",
               str(nsteps), "-var", "in", rst, "-var", "potdir", pot,
               "-var", "stockwall", a.stock_wall]
        res = {(c, m): [] for c in cfgs for m in modes}
        ctrl = []
        for _ in range(a.repeat):
            for c in cfgs:
                np_, _, v = c.partition(":")
                for m in modes:
                    loads.append(load())
                    res[(c, m)].append(lmp(run + ["-var", "mode", m], a.lmp, np=int(np_),
                                           cwd=tmp, mpi=v or "default"))
            if len(cfgs) > 1 and not a.no_control:
                loads.append(load())
                ctrl.append(max(together(run + ["-var", "mode", "stock"], a.lmp, tmp)))
        for c in cfgs:
            med = {m: statistics.median(x["loop"] for x in res[(c, m)]) for m in modes}
            low = {m: min(x["loop"] for x in res[(c, m)]) for m in modes}
            rows.append((n, c, nsteps, med, low, res))
        if ctrl and "1" in cfgs:
            t1 = statistics.median(x["loop"] for x in res[("1", "stock")])
            tc = statistics.median(ctrl)
            notes.append(f"Control, N = {n}: two 1-rank stock runs together take {tc:.3f} s "
                         f"(median), one alone {t1:.3f} s: the machine offered "
                         f"{2 * t1 / tc:.2f}x parallelism (2.00 on two idle cores).")
    cmdline = " ".join(["bench/lammps/run_bench.py"] + sys.argv[1:])
    lines = [f"{started}, `{cmdline}`, load average "
             f"(1 min) during the runs {min(loads):.2f} - {max(loads):.2f} "
             f"(median {statistics.median(loads):.2f}); times: median (minimum) of "
             f"{a.repeat} interleaved runs, LAMMPS loop time in s; ratio = median / median of "
             "stock. Ranks `2:nocma`: Open MPI's CMA single-copy transport off "
             "(`--mca btl_vader_single_copy_mechanism none`).", "",
             "| N | ranks | steps | " + " | ".join(
                 LABELS[m] + ("" if m == "stock" else " | ratio") for m in modes) + " |",
             "|---|---|---|" + "---|" * (2 * len(modes) - 1)]
    for n, c, nsteps, med, low, _ in rows:
        s = med["stock"]
        cells = [f"{med[m]:.3f} ({low[m]:.3f})" + ("" if m == "stock" else f" | {med[m] / s:.3f}")
                 for m in modes]
        lines.append(f"| {n} | {c} | {nsteps} | " + " | ".join(cells) + " |")
    by_n = {}
    for n, c, _, med, low, res in rows:
        by_n.setdefault(n, {})[c] = (med, low, res)
    for n, d in by_n.items():
        if "1" not in d:
            continue
        for c in d:
            if c == "1":
                continue
            lines.append("")
            lines.append(f"MPI speed-up 1 -> {c} ranks, N = {n} (median / minimum): " + ", ".join(
                f"{m} {d['1'][0][m] / d[c][0][m]:.2f} / {d['1'][1][m] / d[c][1][m]:.2f}"
                for m in modes))
            paired = {m: statistics.median(x1["loop"] / x2["loop"] for x1, x2 in
                                           zip(d["1"][2][("1", m)], d[c][2][(c, m)]))
                      for m in modes}
            lines.append("")
            lines.append(f"Paired (median over repetitions of T_1 / T_{c} in the same "
                         "repetition): " + ", ".join(f"{m} {paired[m]:.2f}" for m in modes))
            lines.append("")
            lines.append(f"{c} ranks, N = {n}, LAMMPS breakdown of the median run "
                         "(% of loop time; CPU use; Nlocal min/max):")
            lines.append("")
            lines.append("| mode | Pair | Neigh | Comm | Modify | CPU use | Nlocal min/max |")
            lines.append("|---|---|---|---|---|---|---|")
            for m in modes:
                runs = sorted(d[c][2][(c, m)], key=lambda x: x["loop"])
                x = runs[len(runs) // 2]
                lines.append(f"| {m} | {x.get('Pair', 0):.1f} | {x.get('Neigh', 0):.1f} | "
                             f"{x.get('Comm', 0):.1f} | {x.get('Modify', 0):.1f} | "
                             f"{x.get('cpu', 0):.0f} % | {x['nlocal'][0]} / {x['nlocal'][1]} |")
    if notes:
        lines.append("")
        lines += notes
    text = "\n".join(lines) + "\n"
    print(text)
    with open(a.out, "w") as f:
        f.write(text)
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
