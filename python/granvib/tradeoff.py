"""`granvib tradeoff SCENE.toml`: the soft engine at a ladder of contact times t_c against the
hard engine on the same scene. Per level: t_c, dt, steps, wall time, beta +- err, beta error
relative to the hard engine, profile errors of D_par(z) and D_perp(z); a weighted fit
beta(t_c) = beta_inf + b1 t_c extrapolates to infinite stiffness; and the answer to "which
stiffness reaches a beta error below X at the least cost" (measured levels, and the fit's
largest admissible t_c with its predicted cost, since cost ~ 1/t_c).

The hard reference bins pair energy as the soft engine does (half at each centre:
[bins] attribution = "particles", unless --set gives it), so that the profiles compare bin by bin.
The hard reference is the mean of --hard-seeds independent runs (seeds run.seed, +1, ...;
default 4), so its profiles carry errors too (hard/ is their merge, see results.merge).
Folder (default runs/tradeoff-<scene>): hard/ (hard-s<seed>/), soft-<level>/ (resumable: finished runs are
kept), tradeoff.json, tradeoff.md, tradeoff.png.
"""
from __future__ import annotations

import json
import math
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from . import compare as cmp
from . import results as res
from . import scene as sc
from . import soft
from . import sweep as sw_mod

DEFAULT_TC = [0.04, 0.02, 0.01, 0.005]
SMOOTH = 1.0   # profiles compared after a running mean over 1 d (see compare.smoothed)


def ladder(scene: dict, tcs=None, levels=None) -> list[dict]:
    """[{'name', 'sets', 'tc'}] softest first."""
    if levels:
        return [{"name": f"soft-{lv}", "sets": [f'soft.level="{lv}"'], "tc": float(lv)}
                for lv in sorted(levels, key=lambda v: -float(v))]
    if tcs:
        return [{"name": f"soft-tc{tc:g}", "sets": [f"soft.tc={tc!r}"], "tc": float(tc)}
                for tc in sorted(tcs, reverse=True)]
    levels = soft.shipped_levels(scene)
    if levels:
        return [{"name": f"soft-{lv}", "sets": [f'soft.level="{lv}"'], "tc": float(lv)}
                for lv in levels]
    return ladder(scene, DEFAULT_TC)


def fit(tcs, betas, errs):
    """Weighted least squares beta = b0 + b1 tc; returns (b0, b0_err, b1, b1_err)."""
    x, y = np.asarray(tcs, float), np.asarray(betas, float)
    e = np.asarray(errs, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y, e = x[ok], y[ok], e[ok]
    if len(x) < 2:
        return math.nan, math.nan, math.nan, math.nan
    if not np.all(np.isfinite(e) & (e > 0)):
        e = np.ones_like(y)
    w = 1 / e ** 2
    A = np.vstack([np.ones_like(x), x]).T
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    b = cov @ (A.T @ (w * y))
    return float(b[0]), float(math.sqrt(cov[0, 0])), float(b[1]), float(math.sqrt(cov[1, 1]))


def analyse(hard_dir: Path, soft_dirs: list[tuple[dict, Path]], target: float) -> dict:
    h = res.load_run(hard_dir)
    hb, he = res.num(h["summary"].get("beta")), res.num(h["summary"].get("beta_err"), 0.0)
    rows = []
    for lv, d in soft_dirs:
        if not (d / "summary.json").exists():
            continue
        r = res.load_run(d)
        s = r["summary"]
        b, e = res.num(s.get("beta")), res.num(s.get("beta_err"), 0.0)
        so = s.get("soft") or {}
        perf = s.get("performance") or {}
        dpar = cmp.profile_diff(h["z"], r["z"], "D_pp_par", smooth=SMOOTH)
        dperp = cmp.profile_diff(h["z"], r["z"], "D_pp_perp", smooth=SMOOTH)
        sig = math.sqrt((he if math.isfinite(he) else 0) ** 2 + (e if math.isfinite(e) else 0) ** 2)
        rows.append({"level": lv["name"], "tc": res.num(so.get("tc"), lv["tc"]),
                     "dt": so.get("dt"), "steps": perf.get("steps"),
                     "wall_seconds": perf.get("wall_seconds"), "beta": b, "beta_err": e,
                     "beta_rel_error": (b - hb) / hb if hb else math.nan,
                     "beta_sigma": (b - hb) / sig if sig > 0 else math.nan,
                     "D_par_rms_rel": dpar.get("rms_rel"), "D_perp_rms_rel": dperp.get("rms_rel"),
                     "D_par_chi2": dpar.get("chi2"), "D_perp_chi2": dperp.get("chi2"),
                     "dir": str(d)})
    b0, b0e, b1, b1e = fit([r["tc"] for r in rows], [r["beta"] for r in rows],
                           [r["beta_err"] for r in rows])
    ok = [r for r in rows if abs(r["beta_rel_error"]) < target]
    best = min(ok, key=lambda r: res.num(r["wall_seconds"], math.inf)) if ok else None
    answer = {"target": target}
    if best:
        answer["cheapest_measured"] = {k: best[k] for k in ("level", "tc", "wall_seconds",
                                                            "beta_rel_error")}
    if math.isfinite(b1) and b1 != 0 and hb:
        tc_max = target * abs(hb) / abs(b1)
        answer["fit_tc_max"] = tc_max
        answer["slope_resolved"] = bool(abs(b1) > 2 * b1e) if math.isfinite(b1e) else False
        if math.isfinite(b1e):
            # with the slope at its 2-sigma upper bound: a safe bound when it is not resolved
            answer["fit_tc_max_2sigma"] = target * abs(hb) / (abs(b1) + 2 * b1e)
        ref = next((r for r in rows if r["wall_seconds"]), None)
        if ref:
            answer["fit_predicted_wall_seconds"] = ref["wall_seconds"] * ref["tc"] / tc_max
    stat = min((r["beta_err"] / abs(hb) for r in rows if math.isfinite(r["beta_err"]) and hb),
               default=math.nan)
    answer["smallest_relative_stat_error"] = stat
    return {"hard": {"dir": str(hard_dir), "beta": hb, "beta_err": he,
                     "wall_seconds": (h["summary"].get("performance") or {}).get("wall_seconds")},
            "levels": rows,
            "fit": {"beta_inf": b0, "beta_inf_err": b0e, "slope": b1, "slope_err": b1e,
                    "beta_inf_vs_hard_rel": (b0 - hb) / hb if hb else math.nan},
            "answer": answer}


def table(a: dict) -> str:
    h = a["hard"]
    L = [f"hard engine: beta = {h['beta']:.4f} +- {h['beta_err']:.4f}, wall "
         f"{res.num(h['wall_seconds']):.3g} s", "",
         "| level | t_c | dt | steps | wall s | beta | beta err vs hard | in sigma | "
         "D_par(z) rms/max* | D_perp(z) rms/max* |",
         "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in a["levels"]:
        L.append(f"| {r['level']} | {r['tc']:.3g} | {res.num(r['dt']):.3g} | {r['steps']} | "
                 f"{res.num(r['wall_seconds']):.3g} | {r['beta']:.4f} +- {r['beta_err']:.4f} | "
                 f"{100 * r['beta_rel_error']:+.2f} % | {r['beta_sigma']:+.2f} | "
                 f"{res.num(r['D_par_rms_rel']):.3f} | {res.num(r['D_perp_rms_rel']):.3f} |")
    f = a["fit"]
    L.append("")
    L.append(f"(* RMS difference from the hard engine's profile divided by its largest |value|, "
             f"both smoothed over {SMOOTH:g} d in z)")
    L.append(f"fit beta(t_c) = beta_inf + b1 t_c: beta_inf = {f['beta_inf']:.4f} +- "
             f"{f['beta_inf_err']:.4f} ({100 * f['beta_inf_vs_hard_rel']:+.2f} % vs hard), "
             f"b1 = {f['slope']:.4g} +- {f['slope_err']:.2g}")
    an = a["answer"]
    X = an["target"]
    if "cheapest_measured" in an:
        c = an["cheapest_measured"]
        L.append(f"cheapest measured level with |beta error| < {100 * X:g} %: {c['level']} "
                 f"(t_c = {c['tc']:.3g}, {res.num(c['wall_seconds']):.3g} s, "
                 f"{100 * c['beta_rel_error']:+.2f} %)")
    else:
        L.append(f"no measured level reaches |beta error| < {100 * X:g} %")
    if "fit_tc_max" in an:
        L.append(f"from the fit: t_c <= {an['fit_tc_max']:.3g} keeps the systematic beta error "
                 f"below {100 * X:g} %" + (f", predicted wall time {an['fit_predicted_wall_seconds']:.3g} s"
                                          if "fit_predicted_wall_seconds" in an else ""))
        if not an.get("slope_resolved", True):
            L.append(f"  the t_c dependence is not resolved (slope within 2 sigma of 0); with the "
                     f"slope at its 2-sigma bound: t_c <= {an['fit_tc_max_2sigma']:.3g}")
    if math.isfinite(an.get("smallest_relative_stat_error", math.nan)):
        L.append(f"(smallest statistical error of a soft beta: "
                 f"{100 * an['smallest_relative_stat_error']:.2f} % of beta; a target below it "
                 "needs longer averaging, not stiffer contacts)")
    return "\n".join(L)


def figure(a: dict, path: Path) -> Path:
    from . import plot
    plt = plot.plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    rows = a["levels"]
    tc = [r["tc"] for r in rows]
    axes[0].errorbar(tc, [r["beta"] for r in rows], yerr=[r["beta_err"] for r in rows],
                     marker="o", capsize=3, label="soft (LAMMPS)")
    h = a["hard"]
    axes[0].axhspan(h["beta"] - h["beta_err"], h["beta"] + h["beta_err"], color="k", alpha=0.2,
                    label="hard (EDMD)")
    f = a["fit"]
    if math.isfinite(f["beta_inf"]) and tc:
        xs = np.linspace(0, max(tc), 50)
        axes[0].plot(xs, f["beta_inf"] + f["slope"] * xs, "--", label="linear fit")
    axes[0].set_xlabel("contact time t_c")
    axes[0].set_ylabel("beta")
    axes[0].legend(fontsize=8)
    axes[1].loglog([res.num(r["wall_seconds"]) for r in rows],
                   [abs(r["beta_rel_error"]) + 1e-6 for r in rows], "o-")
    for r in rows:
        axes[1].annotate(r["level"], (res.num(r["wall_seconds"]), abs(r["beta_rel_error"]) + 1e-6),
                         fontsize=7)
    axes[1].axhline(a["answer"]["target"], color="r", lw=0.8)
    axes[1].set_xlabel("wall time (s)")
    axes[1].set_ylabel("|beta - beta_hard| / beta_hard")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(a) -> int:
    scene = sc.load(a.scene, a.set or [])
    out = Path(a.out) if a.out else Path("runs") / f"tradeoff-{Path(a.scene).stem}"
    out.mkdir(parents=True, exist_ok=True)
    levels = ladder(scene, a.tc, getattr(a, 'levels', None))
    base = {"scene": Path(a.scene).resolve(), "np": a.np, "set": {}}
    fixed = list(a.set or [])
    jobs = []
    hard_sw = dict(base, engine="hard")
    K = max(1, a.hard_seeds)
    seed0 = scene["run"]["seed"]
    hard_names = ["hard"] if K == 1 else [f"hard-s{seed0 + k}" for k in range(K)]
    for k, name in enumerate(hard_names):
        sets = fixed + ([f"run.seed={seed0 + k}"] if K > 1 else [])
        if not any(x.startswith("bins.attribution=") for x in fixed):
            sets.append("bins.attribution=particles")    # bin as the soft engine does
        jobs.append((hard_sw, {"name": name, "sets": sets, "values": {}}))
    soft_sw = dict(base, engine="soft")
    for lv in levels:
        jobs.append((soft_sw, {"name": lv["name"], "sets": fixed + lv["sets"], "values": {}}))
    for swd, p in jobs:
        sc.load(swd["scene"], p["sets"])  # validate every level first
    todo = [(swd, p) for swd, p in jobs if not sw_mod.is_done(out, p)]
    print(f"tradeoff: {len(jobs)} runs ({len(jobs) - len(todo)} done) in {out}", file=sys.stderr)
    failed = []
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
        for name, rc, msg in ex.map(lambda j: sw_mod.run_point(j[0], j[1], out), todo):
            if not a.quiet:
                print(f"  {name}: {msg}", file=sys.stderr)
            if rc:
                failed.append(name)
    if K > 1:
        done = [out / n for n in hard_names if (out / n / "summary.json").exists()]
        if len(done) != K:
            print("tradeoff: a hard run failed; see " + str(out), file=sys.stderr)
            return 1
        import shutil
        if (out / "hard").exists():
            shutil.rmtree(out / "hard")
        res.merge(done, out / "hard")
    if not (out / "hard" / "summary.json").exists():
        print("tradeoff: the hard run failed; see " + str(out / "hard.log"), file=sys.stderr)
        return 1
    an = analyse(out / "hard", [(lv, out / lv["name"]) for lv in levels], a.target)
    res.write_json_atomic(out / "tradeoff.json", an)
    txt = table(an)
    (out / "tradeoff.md").write_text(txt + "\n")
    figure(an, out / "tradeoff.png")
    print(txt)
    print(f"\nwrote {out}/tradeoff.json, tradeoff.md, tradeoff.png")
    return 1 if failed else 0
