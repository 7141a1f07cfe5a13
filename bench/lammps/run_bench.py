#!/usr/bin/python3
"""GRANVIB vs stock LAMMPS on the same settled bed: same atoms, timestep and steps.

  /usr/bin/python3 bench/lammps/run_bench.py [--lmp build/bin/lmp_granvib] [--repeat 3] [--quick]

Stage 1 (in.bench_setup) settles a bed with GRANVIB styles and writes a restart file; stage 2
(in.bench_run) reads it in each mode, runs nsteps and reports LAMMPS' loop time. Every mode is
run --repeat times, interleaved; the table shows the minimum. Writes results.md next to this file.
"""
import argparse
import os
import re
import shutil
import subprocess
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
MODES = ["stock", "granvib_off", "granvib_on", "granvib_pow"]


def lmp(args, exe, np=1, cwd=None):
    cmd = [exe] + args + ["-log", "none"]
    if np > 1:
        cmd = [shutil.which("mpirun"), "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True)
    if p.returncode != 0:
        raise RuntimeError(p.stdout[-3000:])
    m = re.findall(r"Loop time of ([0-9.eE+-]+) on", p.stdout)
    return float(m[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lmp", default=os.path.join(ROOT, "build", "bin", "lmp_granvib"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="small runs (smoke test)")
    a = ap.parse_args()
    pot = os.path.join(ROOT, "potentials")
    tmp = tempfile.mkdtemp(prefix="granvib_bench_")
    systems = [("2100", "14.5", 20000, 10000, [1]), ("20000", "30.0", 20000, 2000, [1, 2])]
    if a.quick:
        systems = [("2100", "14.5", 2000, 500, [1]), ("20000", "30.0", 500, 100, [1, 2])]
    rows = []
    for n, r, nsettle, nsteps, nps in systems:
        rst = os.path.join(tmp, f"bed{n}.rst")
        lmp(["-in", os.path.join(HERE, "in.bench_setup"), "-var", "N", n, "-var", "R", r,
             "-var", "nsettle", str(nsettle), "-var", "out", rst, "-var", "potdir", pot],
            a.lmp, np=2, cwd=tmp)
        for np in nps:
            best = {m: float("inf") for m in MODES}
            for _ in range(a.repeat):
                for m in MODES:
                    t = lmp(["-in", os.path.join(HERE, "in.bench_run"), "-var", "mode", m,
                             "-var", "R", r, "-var", "nsteps", str(nsteps), "-var", "in", rst,
                             "-var", "potdir", pot], a.lmp, np=np, cwd=tmp)
                    best[m] = min(best[m], t)
            rows.append((n, np, nsteps, best))
    lines = ["| N | ranks | steps | stock (s) | granvib off (s) | ratio | granvib on (s) | ratio |"
             " granvib on + power every step (s) | ratio |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for n, np, nsteps, b in rows:
        s = b["stock"]
        lines.append(f"| {n} | {np} | {nsteps} | {s:.3f} | {b['granvib_off']:.3f} | "
                     f"{b['granvib_off'] / s:.3f} | {b['granvib_on']:.3f} | "
                     f"{b['granvib_on'] / s:.3f} | {b['granvib_pow']:.3f} | "
                     f"{b['granvib_pow'] / s:.3f} |")
    speed = {}
    for n, np, _, b in rows:
        speed.setdefault(n, {})[np] = b
    for n, d in speed.items():
        if 1 in d and 2 in d:
            lines.append("")
            lines.append(f"MPI speed-up 1 -> 2 ranks, N = {n}: " + ", ".join(
                f"{m} {d[1][m] / d[2][m]:.2f}" for m in MODES))
    text = "\n".join(lines) + "\n"
    print(text)
    with open(os.path.join(HERE, "results.md"), "w") as f:
        f.write(text)
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
