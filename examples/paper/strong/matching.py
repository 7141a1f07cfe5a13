#!/usr/bin/python3
"""Hard against soft at strong driving, in the limit that matches the hard engine.

The paper's system (examples/scenes/headline.toml: R = 14.5, A = 0.348, c = 0.91, c_w = 0.68,
c_b = 0.88) at N = 700 and 2100, v_b = 7.86 (nu = 5.65) and 15.7 (nu = 11.3). For each point:
the exact hard engine (no TC model) over several seeds, and the soft engine (LAMMPS) at levels
PAIR_TC:RATIO[:SEEDS][:bBASE]: the pair contact time t_c, the wall contact RATIO times slower, the
base contact as short as the pairs' (or BASE times slower). Both engines average over the same window (equilibrate, average), since
at v_b = 15.7 beta still drifts over hundreds of time units; errors are the seed-to-seed
standard errors (granvib merge). The soft limit in which the hard engine's sequence of binary
collisions is exact: t_c -> 0 with the wall slower than the pairs (a pair collision onto a
sliding particle is a three-body contact, whose soft outcome depends on the ratio).

  examples/paper/strong/matching.py run [--jobs J] [--only POINT ...] [--hard-only] [--levels L ...]
                                                                     missing runs, merged
  examples/paper/strong/matching.py report [--out FILE] [--only POINT ...]
                            the tables (markdown); with --only and an existing FILE, only those
                            points' sections of FILE are replaced (the others stay as they are)

POINT is N:NU for the 20-unit equilibration, N:NU:EQ+AV otherwise (e.g. 700:11.3:100+400).

Runs go to runs/strong/N<N>-nu<NU>/{hard,soft-<tc>-w<ratio>[-b<base>]}/s<seed> (from the repo
root).
"""
from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "python"))
from granvib import results as res  # noqa: E402
from granvib.compare import profile_diff  # noqa: E402

SCENE = "examples/scenes/headline.toml"
# (N, nu, equilibrate, average, seeds, soft levels "pair_tc:ratio")
POINTS = [
    (700, 11.3, 20, 80, 4, ["3e-3:1", "3e-3:3.33", "3e-3:10", "3e-3:30", "2e-3:10", "1e-3:10",
                            "1e-3:1:2"]),
    # the steady state (beta = beta_wall): the paper's window, 100 + 400
    (700, 11.3, 100, 400, 4, ["3e-3:10", "2e-3:10", "1e-3:10"]),
    (700, 5.65, 20, 40, 4, ["3e-3:10", "2e-3:10", "1e-3:10"]),
    (2100, 11.3, 20, 40, 4, ["3e-3:10", "2e-3:10", "1e-3:10", "1e-3:1:2"]),
    # the same point after the start's slow collective oscillation has decayed (100 + 100)
    (2100, 5.65, 100, 100, 4, ["3e-3:10", "2e-3:10", "1e-3:10:2"]),
    # the base's contact time moves the soft beta here: base/pair ratios at two pair levels; the
    # two stiffest levels with 8 seeds (the gap to the hard engine is ~2 sigma with 4); the
    # wall/pair ratio, and the wall's contact time at a fixed ratio and fixed at another ratio
    (2100, 5.65, 20, 40, 4, ["3e-3:10", "2e-3:10:8", "1e-3:10:8", "2e-3:10:b3.3", "2e-3:10:b10",
                             "1e-3:10:b3.3", "1e-3:10:b10", "2e-3:1:8", "2e-3:3.33", "1e-3:1",
                             "3e-3:3.33"]),
]
HARD_SEEDS = 8    # the hard engine is cheap: more seeds than the soft levels
EDMD = os.environ.get("GRANVIB_EDMD", str(ROOT / "build/bin/granvib-edmd"))


def point_dir(n, nu, eq=20, av=None):
    """runs/strong/N<N>-nu<NU>, with -eq<EQ>-av<AV> for the steady-state window"""
    tag = f"-eq{eq:g}-av{av:g}" if eq != 20 else ""
    return ROOT / "runs" / "strong" / f"N{n}-nu{nu:g}{tag}"


def point_key(point):
    """N:NU, or N:NU:EQ+AV for a point with another window than the 20-unit equilibration"""
    n, nu, eq, av = point[:4]
    return f"{n}:{nu:g}" + (f":{eq:g}+{av:g}" if eq != 20 else "")


def select(only):
    keys = [point_key(p) for p in POINTS]
    bad = [k for k in only if k not in keys]
    if bad:
        sys.exit(f"matching.py: no point {', '.join(bad)}; the points are {', '.join(keys)}")
    return [p for p in POINTS if not only or point_key(p) in only]


def header(point):
    n, nu, eq, av, seeds = point[:5]
    return (f"**N = {n}, v_b = {4 * 0.348 * nu:.3g}** (equilibrate {eq}, average {av}; soft: "
            f"{seeds} seeds per level)")


def splice(old, new, points):
    """old report text with the sections of the given points replaced by (or appended from) new;
    a section runs from its header line to the next header"""
    def key(h):    # (the header up to its seed count, which may change)
        return h.split("; soft:")[0]

    def sections(text):
        out, cur = {}, None
        for line in text.splitlines():
            if line.startswith("**N = "):
                cur = key(line)
                out[cur] = []
            if cur is not None:
                out[cur].append(line)
        return out

    olds, news = sections(old), sections(new)
    for p in points:
        h = key(header(p))
        if h in news:
            olds[h] = news[h]
    order = [key(header(p)) for p in POINTS]
    return "\n".join(line for h in sorted(olds, key=lambda h: order.index(h) if h in order else 99)
                     for line in olds[h]) + "\n"


def parse_level(lv, seeds):
    """PAIR_TC:RATIO[:SEEDS][:bBASE] -> (tc, ratio, seeds, base ratio or None)"""
    parts = lv.split(":")
    base = next((p[1:] for p in parts[2:] if p.startswith("b")), None)
    rest = [p for p in parts[2:] if not p.startswith("b")]
    return parts[0], parts[1], int(rest[0]) if rest else seeds, base


def level_name(lv):
    tc, ratio, _, base = parse_level(lv, 0)
    return f"soft-{tc}-w{ratio}" + (f"-b{base}" if base else "")


def common(n, nu, eq, av, seed):
    return ["--set", f"system.particles={n}", "--set", f"base.frequency={nu}",
            "--set", f"run.seed={seed}", "--set", f"run.equilibrate={eq}",
            "--set", f"run.average={av}", "--set", "bins.attribution=particles"]


def jobs_of(point):
    n, nu, eq, av, seeds, levels = point
    d = point_dir(n, nu, eq, av)
    out = []
    for s in range(1, HARD_SEEDS + 1):
        for name, tc in (("hard", "1e-4"), ("hard-exact", "0")):
            o = d / name / f"s{s}"
            out.append((o, [EDMD, SCENE, "--out", str(o),
                            "--quiet", "--set", f"hard.tc={tc}"] + common(n, nu, eq, av, s)))
    for lv in levels:
        tc, ratio, ns, base = parse_level(lv, seeds)
        tw = f"{float(tc) * float(ratio):.6g}"
        tb = f"{float(tc) * float(base):.6g}" if base else tc
        for s in range(1, ns + 1):
            o = d / level_name(lv) / f"s{s}"
            out.append((o, [str(ROOT / "tools/granvib"), "run", SCENE, "--engine", "soft",
                            "--out", str(o), "--quiet"] + common(n, nu, eq, av, s)
                        + ["--set", f"soft.tc={tc}", "--set", f"soft.tc_wall={tw}",
                           "--set", f"soft.tc_base={tb}"]))
    return out


def merge_point(point):
    n, nu, eq, av, seeds, levels = point
    d = point_dir(n, nu, eq, av)
    for name in ["hard", "hard-exact"] + [level_name(lv) for lv in levels]:
        runs = sorted(p.parent for p in (d / name).glob("s*/summary.json"))
        if runs:
            res.merge(runs, d / name / "merged")


def cmd_run(args):
    points = select(args.only)
    todo = [(o, c) for p in points for o, c in jobs_of(p)
            if not (o / "summary.json").exists() and not (o / "failed.txt").exists()]
    if args.levels:    # these soft levels only
        names = {level_name(lv) for lv in args.levels}
        todo = [j for j in todo if j[0].parent.name in names]
    todo.sort(key=lambda j: "soft" in j[0].parent.name)    # the cheap hard runs first
    if args.hard_only:
        todo = [j for j in todo if "soft" not in j[0].parent.name]
    print(f"{len(todo)} runs to do", flush=True)

    def one(job):
        o, c = job
        r = subprocess.run(["nice", "-n", "5"] + c, cwd=ROOT, stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True)
        if r.returncode:    # the exact hard engine stops at a collapse (exit 3): recorded
            o.mkdir(parents=True, exist_ok=True)
            (o / "failed.txt").write_text(r.stderr)
            print(f"FAILED {o.relative_to(ROOT)}: {r.stderr.strip()[:200]}", flush=True)
        else:
            print(f"done {o.relative_to(ROOT)}", flush=True)

    with ThreadPoolExecutor(args.jobs) as ex:
        list(ex.map(one, todo))
    for p in points:
        merge_point(p)


def load(d):
    s = d / "merged" / "summary.json"
    if not s.exists():
        return None
    return res.load_run(d / "merged")


def fit_line(x, y, e):
    """Weighted least squares y = a + b x: a, its error, b."""
    w = [1 / v ** 2 for v in e]
    S, Sx, Sy = sum(w), sum(wi * xi for wi, xi in zip(w, x)), sum(wi * yi for wi, yi in zip(w, y))
    Sxx = sum(wi * xi * xi for wi, xi in zip(w, x))
    Sxy = sum(wi * xi * yi for wi, xi, yi in zip(w, x, y))
    D = S * Sxx - Sx * Sx
    a, b = (Sxx * Sy - Sx * Sxy) / D, (S * Sxy - Sx * Sy) / D
    return a, math.sqrt(Sxx / D), b


def cmd_report(args):
    lines = []
    a = lines.append
    for point in select(args.only):
        n, nu, eq, av, seeds, levels = point
        d = point_dir(n, nu, eq, av)
        hard = load(d / "hard")
        if hard is None:
            continue
        ts = hard["summary"]
        ex = load(d / "hard-exact")
        failed = sorted(p.parent.name for p in (d / "hard-exact").glob("s*/failed.txt"))
        # the reference: the exact engine (no TC) over the seeds that run to the end
        ref = ex if ex is not None else hard
        hs = ref["summary"]
        hb, he = hs["beta"], hs["beta_err"]
        K = len(hs.get("beta_runs", []))
        a(header(point))
        a("")
        a(f"hard engine without any TC (tc = 0, the reference below): beta = {hb:.4f} +- "
          f"{he:.4f}, beta_wall = {hs['beta_wall']:.4f} over the {K} of {HARD_SEEDS} seeds that "
          f"run to the end" + (f" ({', '.join(failed)} stopped at a sphere pressed into the "
                               f"wall)" if failed else ""))
        a(f"hard engine, TC model on pairs (tc = 1e-4, all {HARD_SEEDS} seeds): beta = "
          f"{ts['beta']:.4f} +- {ts['beta_err']:.4f}")
        # the three-body contacts of the soft model: wall hits at the instant of the particle's
        # pair collision (pushed into the wall), per pair collision and their share of D_pw
        runs = [res.read_summary(p.parent) for p in (d / "hard-exact").glob("s*/summary.json")]
        runs = [r for r in runs if "wall_pushed" in r.get("counts", {})]
        if runs:
            per_pp = sum(r["counts"]["wall_pushed"] for r in runs) / sum(r["counts"]["pp"]
                                                                         for r in runs)
            share = sum(r["hard"]["D_pw_pushed"] for r in runs) / sum(r["D_pw"] for r in runs)
            a(f"pushed wall hits (at the instant of the particle's pair collision: three-body "
              f"contacts of the soft model): {per_pp:.2f} per pair collision, {100 * share:.1f} % "
              f"of D_pw")
        a("")
        a("| soft level (pair t_c : wall/pair) | t_c wall | base/pair | seeds | beta | vs hard | "
          "combined sigma | beta_wall | D_par(z) chi2/bin | D_perp(z) chi2/bin | wall s per seed |")
        a("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        ten = []
        for lv in levels:
            r = load(d / level_name(lv))
            if r is None:
                a(f"| {lv} | | | | not run | | | | | | |")
                continue
            s = r["summary"]
            b, e = s["beta"], s["beta_err"]
            tc, ratio = (float(v) for v in parse_level(lv, seeds)[:2])
            base = parse_level(lv, seeds)[3]
            nseeds = len(s.get("beta_runs", [])) or 1
            if ratio == 10 and not base and nseeds >= 2:    # (one run: block errors only)
                ten.append((tc, b, e))
            chis = []
            for q in ("D_pp_par", "D_pp_perp"):
                pd = profile_diff(ref["z"], r["z"], q, smooth=1.0, zmin=0.0)
                chis.append(f"{pd['chi2']:.2f}" if "chi2" in pd else "-")
            ws = s["performance"]["wall_seconds"] / max(1, s["performance"].get("runs", 1))
            a(f"| {':'.join(lv.split(':')[:2])} | {tc * ratio:.3g} | {base or 1} | "
              f"{nseeds} | {b:.4f} +- {e:.4f} | {100 * (b / hb - 1):+.2f} % | "
              f"{(b - hb) / math.hypot(e, he):+.2f} | {s['beta_wall']:.4f} | {chis[0]} | "
              f"{chis[1]} | {ws:.0f} |")
        a("")
        if len(ten) >= 2:
            x, y, e = zip(*ten)
            b0, e0, b1 = fit_line(x, y, e)
            a(f"wall 10x slower, fit beta = beta_0 + b1 t_c over t_c = "
              f"{', '.join(f'{v:g}' for v in x)}: beta_0 = {b0:.4f} +- {e0:.4f} "
              f"({100 * (b0 / hb - 1):+.2f} % vs hard, {(b0 - hb) / math.hypot(e0, he):+.2f} "
              f"combined sigma), b1 = {b1:.3g}")
            a("")
    text = "\n".join(lines) + "\n"
    if args.out and args.only and Path(args.out).exists():
        text = splice(Path(args.out).read_text(), text, select(args.only))
    if args.out:
        Path(args.out).write_text(text)
    print(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--jobs", type=int, default=1)
    r.add_argument("--only", nargs="*", default=[],
                   help="points N:NU[:EQ+AV], e.g. 700:11.3 or 700:11.3:100+400")
    r.add_argument("--hard-only", action="store_true", help="the hard engine's runs only")
    r.add_argument("--levels", nargs="*", default=[],
                   help="these soft levels only, e.g. 1e-3:10 or 2e-3:10:b3.3")
    p = sub.add_parser("report")
    p.add_argument("--out")
    p.add_argument("--only", nargs="*", default=[], help="these points' sections only")
    args = ap.parse_args()
    {"run": cmd_run, "report": cmd_report}[args.cmd](args)


if __name__ == "__main__":
    main()
