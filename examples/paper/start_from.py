#!/usr/bin/python3
"""What starting a soft run from a steady hard state saves (`granvib run --engine soft
--start-from`), and that beta is unchanged: for each bed, seeds 1..K of a soft run that
equilibrates itself (equilibrate 100, average 40) against a hard run (100 + 20) and a soft run
from its final state (equilibrate 0, average 40), at t_c = 2e-3.

    /usr/bin/python3 examples/paper/start_from.py [--beds 700:5.65,700:11.3,2100:11.3]
        [--seeds 4] [--out runs/start_from]

Prints, per bed: the soft steps and wall seconds of both (means over the seeds), the saving, and
beta +- err of both (means of the seeds, errors from the runs' block errors) with their
difference in sigma; writes OUT/table.md.
"""
import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GRANVIB = [str(ROOT / "tools" / "granvib")]
SCENE = ROOT / "examples" / "scenes" / "headline.toml"


def run(args):
    t0 = time.time()
    p = subprocess.run(GRANVIB + args + ["--quiet"], capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(" ".join(args) + "\n" + p.stderr[-2000:])
    return time.time() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beds", default="700:5.65,700:11.3,2100:11.3")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--out", default="runs/start_from")
    a = ap.parse_args(argv)
    out = Path(a.out)
    lines = ["| N | v_b | self-equilibrated: steps, s | from hard: steps, s (+ hard s) | steps saved | "
             "beta self | beta from hard | difference |", "|---|---|---|---|---|---|---|---|"]
    for bed in a.beds.split(","):
        n, nu = bed.split(":")
        sets = ["--set", f"system.particles={n}", "--set", f"base.frequency={nu}",
                "--set", "soft.tc=2e-3", "--set", "soft.maps=false"]
        res = {"self": [], "from": [], "hard_s": []}
        for k in range(1, a.seeds + 1):
            d = out / f"N{n}_nu{nu}_s{k}"
            seed = ["--set", f"run.seed={k}"]
            w_self = run(["run", str(SCENE), "--engine", "soft", "--out", str(d / "self"),
                          "--set", "run.equilibrate=100", "--set", "run.average=40"] + sets + seed)
            w_hard = run(["run", str(SCENE), "--engine", "hard", "--out", str(d / "hard"),
                          "--set", "run.equilibrate=100", "--set", "run.average=20"] + sets + seed)
            w_from = run(["run", str(SCENE), "--engine", "soft", "--out", str(d / "from"),
                          "--start-from", str(d / "hard"), "--set", "run.equilibrate=0",
                          "--set", "run.average=40"] + sets + seed)
            for key, w in (("self", w_self), ("from", w_from)):
                s = json.loads((d / key / "summary.json").read_text())
                c = s["counts"]
                res[key].append((c["steps_equilibrate"] + c["steps_average"], w, s["beta"],
                                 s["beta_err"]))
            res["hard_s"].append(w_hard)
        m = {k: [sum(x[i] for x in v) / len(v) for i in range(3)] + [
            math.sqrt(sum(x[3] ** 2 for x in v)) / len(v)] for k, v in res.items() if k != "hard_s"}
        hs = sum(res["hard_s"]) / len(res["hard_s"])
        diff = m["from"][2] - m["self"][2]
        sig = math.hypot(m["from"][3], m["self"][3])
        vb = 4 * 0.348 * float(nu)
        lines.append(f"| {n} | {vb:.3g} | {m['self'][0]:.0f}, {m['self'][1]:.0f} | "
                     f"{m['from'][0]:.0f}, {m['from'][1]:.0f} (+ {hs:.1f}) | "
                     f"{1 - m['from'][0] / m['self'][0]:.0%} | {m['self'][2]:.4f} ± {m['self'][3]:.4f} | "
                     f"{m['from'][2]:.4f} ± {m['from'][3]:.4f} | {100 * diff / m['self'][2]:+.2f} % "
                     f"({diff / sig:+.1f} σ) |")
        print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
