"""`granvib`: one scene, two engines (doc/granvib-command.md).

  granvib run SCENE.toml --engine hard|soft [--set section.key=value ...] [--np K] --out DIR
  granvib show DIR
  granvib compare DIR_A DIR_B [...] [--out PLOTDIR]
  granvib sweep SWEEP.toml [--jobs K] [--dry-run] [--plot-only]
  granvib plot DIR [--out PLOTDIR]
  granvib tradeoff SCENE.toml [--tc ...] [--target 0.03] [--set ...] [--out DIR]
  granvib merge DIR... --out DIR    (combine independent runs, e.g. seeds: errors from spread)
  granvib check DIR...              (departures from the output contract)
  granvib keys                      (every scene key with its default, unit and range)
  granvib crosscheck IN.lammps [--var NAME VALUE ...] [--np K] [--out DIR] [--seeds K]
                     [--hard-tc TC]
                                    (your own LAMMPS script against the hard engine)
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from . import results as res
from . import scene as sc


def _fmt(x, digits=6) -> str:
    if x is None:
        return "-"
    if isinstance(x, (int,)) and not isinstance(x, bool):
        return str(x)
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(x):
        return "nan"
    return f"{x:.{digits}g}"


def _pm(v, e, digits=4) -> str:
    v, e = res.num(v), res.num(e)
    if math.isnan(e) or e == 0:
        return _fmt(v, digits + 2)
    return f"{v:.{digits}f} +- {e:.{digits}f}"


def scene_line(scene: dict) -> str:
    if not scene:
        return "(no scene in summary)"
    try:
        s = scene
        b = s["base"]
        vb = sc.base_speed({"base": {"waveform": b.get("waveform", "sawtooth"),
                                     "amplitude": b["amplitude"], "frequency": b["frequency"]}})
        sy = s["system"]
        where = (f"periodic box {sy.get('box_x')} x {sy.get('box_y')}"
                 if sy.get("geometry") == "periodic" else f"R = {sy['radius']}")
        return (f"N = {sy['particles']}, {where}, A = "
                f"{b['amplitude']}, nu = {b['frequency']} (v_b = {vb:.4g}, {b.get('waveform')}), "
                f"c = {s['particle']['restitution']}"
                + ("" if sy.get("geometry") == "periodic" else
                   f", c_w = {s['wall']['restitution']}") + f", c_b = {b['restitution']}")
    except (KeyError, TypeError):
        return "(scene: " + ", ".join(str(k) for k in scene) + ")"


def show_text(run_dir: str | Path) -> str:
    s = res.read_summary(run_dir)
    t = res.num(s.get("time"))
    L = [f"run {run_dir}   engine: {s.get('engine', '?')}",
         f"scene: {scene_line(s.get('scene') or {})}",
         f"averaging time t = {_fmt(t)} sqrt(d/g)"]
    st = s.get("steady") or {}
    if st.get("verdict") == "unsteady":
        L.append("WARNING: the averaging window is not steady (the means are not steady-state "
                 "values):")
        L += [f"  - {r}" for r in st.get("reasons") or []]
    L += ["",
         "energy ledger (rates, m g d per sqrt(d/g) time unit)",
         f"  {'quantity':42s} {'rate':>14s} {'/ P_b':>10s}"]
    Pb = res.num(s.get("P_b"))
    for key, desc in (("P_b", "power from the base"),
                      ("D_pp", "particle-particle"),
                      ("D_pp_par", "particle-particle, parallel (z)"),
                      ("D_pp_perp", "particle-particle, perp (x, y)"),
                      ("D_pw", "particle-wall")):
        v = res.num(s.get(key))
        L.append(f"  {key + '  ' + desc:42s} {_fmt(v, 8):>14s} {_fmt(v / Pb if Pb else math.nan, 4):>10s}")
    spin = any(res.num(s.get(k)) for k in ("D_pp_rot", "P_b_perp", "P_b_rot", "D_pw_par",
                                           "D_pw_rot") if s.get(k) is not None)
    if spin:    # rough contacts: the spin channel, and the base's and wall's parts
        for key, desc in (("D_pp_rot", "particle-particle, spin"),
                          ("P_b_par", "base into z"), ("P_b_perp", "base into x, y"),
                          ("P_b_rot", "base into spin"), ("D_pw_par", "wall, z"),
                          ("D_pw_perp", "wall, x, y"), ("D_pw_rot", "wall, spin")):
            v = res.num(s.get(key))
            L.append(f"  {key + '  ' + desc:42s} {_fmt(v, 8):>14s} "
                     f"{_fmt(v / Pb if Pb else math.nan, 4):>10s}")
    tot = sum(res.num(s.get(k)) for k in ("P_b", "D_pp", "D_pw"))
    L.append(f"  {'P_b + D_pp + D_pw (steady: 0)':42s} {_fmt(tot, 4):>14s} "
             f"{_fmt(tot / Pb if Pb else math.nan, 3):>10s}")
    L.append(f"  {'delta_Phi, delta_K_par, delta_K_perp':42s} "
             f"{_fmt(s.get('delta_Phi'), 5)}, {_fmt(s.get('delta_K_par'), 5)}, "
             f"{_fmt(s.get('delta_K_perp'), 5)}  (energy, m g d)")
    bal = s.get("balance") or {}
    L.append(f"  balance residuals: parallel {_fmt(bal.get('par_residual'), 3)}, perpendicular "
             f"{_fmt(bal.get('perp_residual'), 3)}"
             + (f", spin {_fmt(bal.get('rot_residual'), 3)}" if spin else "")
             + (f" (relative to {bal['relative_to']})" if bal.get("relative_to") else
                " (each relative to the sum of its channel's |terms|)"))
    L.append("")
    L.append(f"beta      = -D_pp_perp / D_pp_par = {_pm(s.get('beta'), s.get('beta_err'))}")
    bw_err = s.get("beta_wall_err")
    periodic = ((s.get("scene") or {}).get("system") or {}).get("geometry") == "periodic"
    L.append(f"beta_wall = -D_pw / P_b           = {_pm(s.get('beta_wall'), bw_err)}"
             + ("  (no wall: a periodic box)" if periodic else ""))
    T = s.get("T") or {}
    Te = s.get("T_err") or {}
    if T and Te:
        L.append(f"T_x, T_y, T_z = {_pm(T.get('x'), Te.get('x'))}, {_pm(T.get('y'), Te.get('y'))}, "
                 f"{_pm(T.get('z'), Te.get('z'))}  (m g d)")
    elif T:
        L.append(f"T_x, T_y, T_z = {_fmt(T.get('x'), 5)}, {_fmt(T.get('y'), 5)}, "
                 f"{_fmt(T.get('z'), 5)}  (m g d; T_z / T_x = "
                 f"{_fmt(res.num(T.get('z')) / res.num(T.get('x')) if res.num(T.get('x')) else math.nan, 4)})")
    if spin and T.get("rot") is not None:
        L.append(f"T_rot = <I w^2> / 3 = {_pm(T.get('rot'), Te.get('rot'))}  (m g d); rot_share = "
                 f"D_pp_rot / D_pp = {_pm(s.get('rot_share'), s.get('rot_share_err'))}")
    for name, q in (s.get("species") or {}).items():
        qT, qe = q.get("T") or {}, q.get("T_err") or {}
        share = q.get("share") or {}
        L.append(f"species {name} (N = {_fmt(q.get('N'))}, d = {_fmt(q.get('diameter'))}, "
                 f"m = {_fmt(q.get('mass'))}): T_x, T_y, T_z, T_rot = "
                 + ", ".join(_pm(qT.get(a), qe.get(a)) for a in ("x", "y", "z", "rot"))
                 + "; shares of P_b, D_pw, D_pp: "
                 + ", ".join(_fmt(share.get(k), 3) for k in ("P_b", "D_pw", "D_pp")))
    if s.get("base_force_mean") is not None:
        exp = s.get("base_force_expected")
        L.append(f"mean base force = {_pm(s['base_force_mean'], s.get('base_force_err'))}"
                 + (f"  (expected {_fmt(exp, 6)}: N m g"
                    + (", less the rough wall's vertical force" if
                       ((s.get("hard") or {}).get("wall_force_z") or 0) else "") + ")"
                    if exp is not None else ""))
    if st.get("verdict") == "steady":
        L.append("steady window: energy drift "
                 f"{_fmt(st.get('energy_drift'), 3)}, beta gap {_fmt(st.get('beta_gap'), 3)}, "
                 f"force gap {_fmt(st.get('force_gap'), 3)}")
    counts = s.get("counts") or {}
    if counts:
        L.append("counts: " + ", ".join(f"{k} {_fmt(v)}" for k, v in counts.items()))
    perf = s.get("performance") or {}
    if perf:
        L.append("performance: " + ", ".join(f"{k} {_fmt(v, 4)}" for k, v in perf.items()))
    if s.get("soft"):
        so = s["soft"]
        L.append(f"soft contacts: t_c = {_fmt(so.get('tc'))}, dt = {_fmt(so.get('dt'))}, "
                 f"kn_pp = {_fmt(so.get('kn_pp'))}, kn_wall = {_fmt(so.get('kn_wall'))}, "
                 f"kn_base = {_fmt(so.get('kn_base'))}, ranks {so.get('np')}")
    return "\n".join(L)


def cmd_run(a) -> int:
    scene = sc.load(a.scene, a.set or [])
    out = Path(a.out)
    if a.np is not None:
        scene["soft"]["np"] = a.np
    if a.start_from is not None and a.engine != "soft":
        print("granvib run: --start-from HARD_RUN_DIR starts a soft run from a hard state: it "
              "needs --engine soft", file=sys.stderr)
        return 2
    if a.engine == "hard":
        from . import hard
        hard.run(scene, out, quiet=a.quiet, resume=a.resume)
    else:
        from . import soft
        soft.run(scene, out, np_=a.np, progress=not a.quiet, start_from=a.start_from)
    if not a.quiet:
        print(f"wrote {out}/summary.json", file=sys.stderr)
    return 0


def cmd_show(a) -> int:
    for i, d in enumerate(a.dirs):
        if i:
            print()
        print(show_text(d))
    return 0


def cmd_compare(a) -> int:
    from . import compare
    print(compare.compare(a.dirs, out=a.out, plots=not a.no_plots, smooth=a.smooth,
                          zmin=a.zmin))
    return 0


def cmd_sweep(a) -> int:
    from . import sweep
    return sweep.main(a)


def cmd_plot(a) -> int:
    from . import plot
    files = plot.plot_run(a.dir, out=a.out)
    for f in files:
        print(f)
    return 0


def cmd_tradeoff(a) -> int:
    from . import tradeoff
    return tradeoff.main(a)


def cmd_merge(a) -> int:
    m = res.merge(a.dirs, a.out)
    print(f"merged {len(a.dirs)} runs into {a.out}: beta = {_pm(m['beta'], m.get('beta_err'))}")
    return 0


def cmd_check(a) -> int:
    from . import contract
    bad = 0
    for d in a.dirs:
        problems = contract.check_run(d)
        if problems:
            bad += 1
            print(f"{d}: {len(problems)} departure(s) from the output contract")
            for p in problems:
                print(f"  {p}")
        else:
            print(f"{d}: follows the output contract (version {contract.version()})")
    return 1 if bad else 0


def cmd_crosscheck(a) -> int:
    from . import crosscheck
    return crosscheck.main(a)


def cmd_keys(a) -> int:
    print(sc.describe())
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="granvib", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)

    r = sub.add_parser("run", help="run one scene with the hard or the soft engine")
    r.add_argument("scene")
    r.add_argument("--engine", choices=("hard", "soft"), required=True)
    r.add_argument("--set", action="append", metavar="section.key=value",
                   help="override a scene key (repeatable)")
    r.add_argument("--np", type=int, default=None, help="MPI ranks (soft engine)")
    r.add_argument("--out", required=True, help="run directory")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument("--start-from", default=None, metavar="HARD_RUN_DIR",
                   help="soft engine: start from a finished hard run's final state "
                        "(HARD_RUN_DIR/final.data); [run] equilibrate is 0 unless given")
    r.add_argument("--resume", action="store_true",
                   help="hard engine: continue from the checkpoint in --out")
    r.set_defaults(func=cmd_run)

    s = sub.add_parser("show", help="print the ledger, beta and counts of run directories")
    s.add_argument("dirs", nargs="+")
    s.set_defaults(func=cmd_show)

    c = sub.add_parser("compare", help="side-by-side table and overlay plots of runs")
    c.add_argument("dirs", nargs="+")
    c.add_argument("--out", default=None, help="folder for the PNGs (default DIR_A/compare)")
    c.add_argument("--no-plots", action="store_true")
    c.add_argument("--smooth", type=float, default=0.0, metavar="W",
                   help="compare profiles after a running mean over W (d) in z; 1.0 matches "
                   "the soft engine's per-atom attribution of contact power")
    c.add_argument("--zmin", type=float, default=0.0, metavar="Z",
                   help="bin-by-bin statistics only for z >= Z (e.g. 2: above the base layer)")
    c.set_defaults(func=cmd_compare)

    w = sub.add_parser("sweep", help="run a parameter sweep (parallel, resumable)")
    w.add_argument("sweep")
    w.add_argument("--jobs", type=int, default=None, help="parallel points (default: cores/np)")
    w.add_argument("--dry-run", action="store_true", help="list the points, write the Snakefile "
                   "and points list, run nothing")
    w.add_argument("--plot-only", action="store_true", help="only collect data and plot")
    w.add_argument("--out", default=None, help="override the sweep's output folder")
    w.add_argument("--set", action="append", metavar="section.key=value",
                   help="extra override applied to every point (e.g. run.average=20)")
    w.add_argument("--vary", action="append", metavar="section.key=v1,v2,...",
                   help="replace the values of one varied key (e.g. system.particles=700,2100)")
    w.add_argument("--quiet", action="store_true")
    w.set_defaults(func=cmd_sweep)

    pl = sub.add_parser("plot", help="paper-style pictures of one run")
    pl.add_argument("dir")
    pl.add_argument("--out", default=None, help="folder for the PNGs (default DIR/plots)")
    pl.set_defaults(func=cmd_plot)

    t = sub.add_parser("tradeoff", help="soft engine at a ladder of contact times vs hard")
    t.add_argument("scene")
    t.add_argument("--tc", type=float, nargs="+", default=None,
                   help="contact times (default: [soft] levels of potentials/ or 0.04 0.02 0.01 "
                   "0.005)")
    t.add_argument("--levels", nargs="+", default=None,
                   help="shipped stiffness levels to use (e.g. 1e-2 3e-3 1e-3), default all")
    t.add_argument("--target", type=float, default=0.03, help="relative beta error target")
    t.add_argument("--set", action="append", metavar="section.key=value")
    t.add_argument("--hard-seeds", type=int, default=4,
                   help="independent hard-engine runs (seeds) averaged into the reference")
    t.add_argument("--np", type=int, default=1)
    t.add_argument("--jobs", type=int, default=1, help="soft runs in parallel")
    t.add_argument("--out", default=None, help="folder (default runs/tradeoff-<scene>)")
    t.add_argument("--quiet", action="store_true")
    t.set_defaults(func=cmd_tradeoff)

    m = sub.add_parser("merge", help="combine independent runs (e.g. seeds) of one scene")
    m.add_argument("dirs", nargs="+")
    m.add_argument("--out", required=True)
    m.set_defaults(func=cmd_merge)

    ck = sub.add_parser("check", help="check run directories against the output contract")
    ck.add_argument("dirs", nargs="+")
    ck.set_defaults(func=cmd_check)

    x = sub.add_parser("crosscheck", help="your own LAMMPS script against the hard engine, "
                       "from the state at the start of its fix granvib/ledger window")
    x.add_argument("script", help="the LAMMPS input script")
    x.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="an index variable, as LAMMPS' -var NAME VALUE (repeatable)")
    x.add_argument("--np", type=int, default=1, help="MPI ranks for LAMMPS")
    x.add_argument("--out", default=None, help="folder (default runs/crosscheck-<script>)")
    x.add_argument("--seeds", type=int, default=1,
                   help="hard runs from the one state with [run] seed 1..K (checked identical: "
                        "the seed perturbs nothing; errors come from the window's blocks)")
    x.add_argument("--hard-tc", type=float, default=None, metavar="TC",
                   help="[hard] tc of the hard run (default 1e-4 where the hard engine needs "
                        "the TC model: a rough wall or base, several sizes; else 0)")
    x.add_argument("--quiet", action="store_true")
    x.set_defaults(func=cmd_crosscheck)

    k = sub.add_parser("keys", help="list every scene key")
    k.set_defaults(func=cmd_keys)
    return p


class Terminated(Exception):
    pass


def _terminate(signum, frame):
    raise Terminated(signum)


def main(argv=None) -> int:
    import signal
    import threading
    a = parser().parse_args(argv)
    if a.cmd != "sweep" and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)   # stop the engine child, then exit 143
    try:
        return a.func(a) or 0
    except sc.SceneError as e:
        print(f"granvib: scene error: {e}", file=sys.stderr)
        return 2
    except (RuntimeError, FileNotFoundError, ValueError) as e:
        print(f"granvib {a.cmd}: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("granvib: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("granvib: terminated (SIGTERM); the engine was stopped", file=sys.stderr)
        return 143
