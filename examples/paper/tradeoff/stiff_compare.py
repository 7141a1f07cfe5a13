#!/usr/bin/python3
"""Hard against soft at the stiffest shipped levels, with block errors over whole base periods.

  /usr/bin/python3 examples/paper/tradeoff/stiff_compare.py RUNS_DIR [RUNS_DIR ...]

Each RUNS_DIR (e.g. runs/stiff2100) holds soft-<tc>/ (granvib run --engine soft) and hard32/
(granvib merge of hard seeds over the same window). These soft runs were made before the
averaging window was rounded to whole base periods; their window [32, 72] is 45.2 periods, and
their own beta_err (blocks of 4 time units = 4.52 periods) is inflated by the base-phase-locked
par <-> perp exchange (about +-400 m g d in the cumulative tallies at N = 2100). Here the error is
recomputed from ledger.dat with blocks of 5 whole periods (boundaries at the nearest sample, at
most 0.05 time units = 0.06 periods off); the central value is the run's own (whole window).
"""
import json
import math
import sys
from pathlib import Path

import numpy as np


def period_blocks(ledger: Path, nu: float, k: int = 5):
    a = np.loadtxt(ledger)
    t, par, perp = a[:, 1], a[:, 4], a[:, 5]
    L = k / nu
    bounds = [0]
    while True:
        i = int(np.argmin(np.abs(t - len(bounds) * L)))
        if t[-1] < len(bounds) * L - 1e-9:
            break
        bounds.append(i)
    y, x = np.diff(par[bounds]), -np.diff(perp[bounds])
    B = len(x)
    rb = x.sum() / y.sum()
    err = math.sqrt(np.sum((x - rb * y) ** 2) / (B * (B - 1))) / abs(y.mean())
    return -perp[-1] / par[-1], err, B, t[bounds[-1]]


def main(dirs):
    print("| N | soft level | window | steps | wall s | soft beta | its block err (4.52 periods) "
          "| err, blocks of 5 periods | hard beta (4 seeds, same window) | soft vs hard | in sigma |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for d in map(Path, dirs):
        h = json.loads((d / "hard32" / "summary.json").read_text())
        for s in sorted(d.glob("soft-*")):
            f = s / "summary.json"
            if not f.exists():
                continue
            j = json.loads(f.read_text())
            nu = j["scene"]["base"]["frequency"]
            beta, err, B, tb = period_blocks(s / "ledger.dat", nu)
            diff = beta / h["beta"] - 1
            sig = (beta - h["beta"]) / math.hypot(err, h["beta_err"])
            first = next(ln for ln in open(s / "ledger.dat") if not ln.startswith("#"))
            led = [float(x) for x in first.split()]
            pf = j["performance"]
            print(f"| {j['scene']['system']['particles']} | t_c = {j['soft']['tc']:g} | "
                  f"[{led[0] * j['soft']['dt']:.2f}, {led[0] * j['soft']['dt'] + j['time']:.2f}] | "
                  f"{pf['steps']:.3g} | {pf['wall_seconds']:.0f} | {beta:.4f} | "
                  f"{j['beta_err']:.4f} | {err:.4f} ({B} blocks) | {h['beta']:.4f} +- "
                  f"{h['beta_err']:.4f} | {100 * diff:+.2f} % | {sig:+.2f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
