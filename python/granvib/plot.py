"""Paper-style pictures (matplotlib, Agg backend, PNG).

plot_run(DIR): contour maps in (r, z) of T_x, T_z, D_pp_perp, D_pp_par, eta (the paper's
Figs. 2 and 3) and the reduced profiles D(z), T_a(z), eta(z) with error bands where the CSV
has *_err columns. Sweep figures (beta against a parameter, profiles against a parameter) are
drawn by beta_figure / profile_figure, called by granvib sweep.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import results as res  # noqa: E402

LABELS = {
    "eta": r"$\eta$",
    "T_x": r"$T_x$", "T_y": r"$T_y$", "T_z": r"$T_z$",
    "D_pp_par": r"$\mathcal{D}^{\parallel}_{pp}$",
    "D_pp_perp": r"$\mathcal{D}^{\perp}_{pp}$",
}


def _grid(rz: dict, q: str):
    r = rz["r"] if "r" in rz else rz["x"]
    z = rz["z"]
    ru, zu = np.unique(r), np.unique(z)
    G = np.full((len(zu), len(ru)), np.nan)
    ir = np.searchsorted(ru, r)
    iz = np.searchsorted(zu, z)
    G[iz, ir] = rz[q]
    return ru, zu, G


def _ztop(zp: dict, frac=0.995) -> float:
    """Height below which a fraction frac of the particles is (from eta(z))."""
    if zp is None or "eta" not in zp:
        return None
    eta = np.nan_to_num(zp["eta"])
    c = np.cumsum(eta)
    if c[-1] <= 0:
        return None
    i = int(np.searchsorted(c, frac * c[-1]))
    return float(zp["z"][min(i, len(zp["z"]) - 1)]) + 1.0


def plot_run(run_dir, out=None) -> list[Path]:
    run = res.load_run(run_dir)
    out = Path(out) if out else Path(run_dir) / "plots"
    out.mkdir(parents=True, exist_ok=True)
    files = []
    s = run["summary"]
    title = _title(s)
    ztop = _ztop(run["z"])
    lat = "r" if run["rz"] is not None else "x"
    if run["rz"] is not None or run.get("xz") is not None:
        rz = run["rz"] if run["rz"] is not None else run["xz"]
        qs = [q for q in ("T_x", "T_z", "D_pp_perp", "D_pp_par", "eta") if q in rz]
        fig, axes = plt.subplots(1, len(qs), figsize=(3.2 * len(qs), 4.2), squeeze=False)
        for ax, q in zip(axes[0], qs):
            ru, zu, G = _grid(rz, q)
            finite = np.isfinite(G)
            if not finite.any():
                ax.set_title(LABELS.get(q, q) + " (no data)")
                continue
            # colour scales from the 99th percentile, so a few bins at the wall do not wash
            # out the rest (values beyond are drawn in the end colours)
            if q.startswith("D_"):
                v = np.nanpercentile(np.abs(G), 99) or np.nanmax(np.abs(G)) or 1.0
                cs = ax.contourf(ru, zu, np.clip(G, -v, v), levels=np.linspace(-v, v, 21),
                                 cmap="RdBu_r")
            else:
                lo, hi = np.nanpercentile(G, 0.5), np.nanpercentile(G, 99)
                hi = hi if hi > lo else lo + 1.0
                cs = ax.contourf(ru, zu, np.ma.masked_invalid(np.clip(G, lo, hi)),
                                 levels=np.linspace(lo, hi, 21), cmap="viridis")
            fig.colorbar(cs, ax=ax, shrink=0.85)
            ax.set_xlabel(lat)
            ax.set_ylabel("z")
            if ztop:
                ax.set_ylim(0, ztop)
            ax.set_title(LABELS.get(q, q) + f"({lat}, z)")
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        f = out / f"maps_{lat}z.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(f)
    if run["z"] is not None:
        zp = run["z"]
        fig, axes = plt.subplots(1, 3, figsize=(12, 4))
        for q, c in (("D_pp_par", "C0"), ("D_pp_perp", "C3")):
            _line(axes[0], zp, q, c, LABELS[q] + "(z)")
        axes[0].axhline(0, color="k", lw=0.5)
        axes[0].set_ylabel("energy per time per height")
        for q, c in (("T_x", "C0"), ("T_y", "C2"), ("T_z", "C3")):
            if q in zp:
                _line(axes[1], zp, q, c, LABELS[q] + "(z)")
        axes[1].set_ylabel("granular temperature (m g d)")
        _line(axes[2], zp, "eta", "k", r"$\eta(z)$")
        axes[2].set_ylabel("packing fraction")
        for ax in axes:
            ax.set_xlabel("z")
            if ztop:
                ax.set_xlim(0, ztop)
            ax.legend(fontsize=8)
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        f = out / "profiles_z.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(f)
    return files


SYMBOLS = {"system.particles": "N", "base.frequency": "nu", "particle.restitution": "c",
           "wall.restitution": "c_w", "base.restitution": "c_b", "base.amplitude": "A",
           "system.radius": "R", "soft.tc": "t_c"}


def symbol(key: str) -> str:
    return SYMBOLS.get(key, key.split(".")[-1])


def _line(ax, zp, q, color, label, **kw):
    if q not in zp:
        return
    z, y = zp["z"], zp[q]
    ax.plot(z, y, color=color, label=label, **kw)
    e = zp.get(q + "_err")
    if e is not None and np.isfinite(e).any():
        ax.fill_between(z, y - e, y + e, color=color, alpha=0.25, lw=0)


def _title(s: dict) -> str:
    sc = s.get("scene") or {}
    try:
        b = sc["base"]
        vb = 4 * b["amplitude"] * b["frequency"]
        return (f"{s.get('engine')} engine: N = {sc['system']['particles']}, R = "
                f"{sc['system']['radius']}, v_b = {vb:.3g}, c = {sc['particle']['restitution']}, "
                f"c_w = {sc['wall']['restitution']}, t = {res.num(s.get('time')):.4g}")
    except (KeyError, TypeError):
        return f"{s.get('engine')} engine"


def beta_figure(rows: list[dict], x: str, series: str | None, path: Path, xlabel=None,
                title="", xscale="linear") -> Path:
    """beta (with beta_err error bars) against column x, one line per value of column series."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    groups = {}
    for r in rows:
        groups.setdefault(r.get(series) if series else None, []).append(r)
    for i, (k, rs) in enumerate(sorted(groups.items(), key=lambda kv: (kv[0] is None, kv[0]))):
        rs = sorted(rs, key=lambda r: r[x])
        xs = [r[x] for r in rs]
        ys = [res.num(r.get("beta")) for r in rs]
        es = [res.num(r.get("beta_err"), 0.0) for r in rs]
        es = [0.0 if math.isnan(e) else e for e in es]
        lab = f"{symbol(series)} = {k:g}" if series and isinstance(k, (int, float)) else \
            (f"{symbol(series)} = {k}" if series else None)
        line = ax.errorbar(xs, ys, yerr=es, marker="o", capsize=3, label=lab, color=f"C{i % 10}")
        bad = [(r[x], res.num(r.get("beta"))) for r in rs
               if abs(res.num(r.get("unsteady"), 0.0)) > 0.02]
        if bad:
            ax.plot(*zip(*bad), "o", mfc="white", mec=line[0].get_color(), ms=9, zorder=5)
    if any(abs(res.num(r.get("unsteady"), 0.0)) > 0.02 for r in rows):
        ax.plot([], [], "o", mfc="white", mec="k",
                label="open: not steady (stored energy > 2 % of input)")
    ax.set_xlabel(xlabel or x)
    ax.set_ylabel(r"$\beta = -D^{\perp}_{pp}/D^{\parallel}_{pp}$")
    ax.set_xscale(xscale)
    if series or ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def profile_figure(runs: list[tuple[str, Path]], path: Path, title="", zmax=None) -> Path:
    """D_perp(z) (A) and D_par(z) (B) for several runs (label, dir), as the paper's Figs. 4-7."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for i, (lab, d) in enumerate(runs):
        f = Path(d) / "profiles_z.csv"
        if not f.exists():
            continue
        zp = res.read_profile(f)
        c = f"C{i % 10}"
        _line(axes[0], zp, "D_pp_perp", c, lab)
        _line(axes[1], zp, "D_pp_par", c, lab)
        if zmax is None:
            zt = _ztop(zp)
            zmax_i = zt
        else:
            zmax_i = zmax
        for ax in axes:
            if zmax_i:
                ax.set_xlim(0, max(ax.get_xlim()[1] if i else 0, zmax_i))
    axes[0].set_ylabel(LABELS["D_pp_perp"] + "(z)")
    axes[1].set_ylabel(LABELS["D_pp_par"] + "(z)")
    for ax, t in zip(axes, ("(A) perpendicular", "(B) parallel")):
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("z")
        ax.set_title(t, fontsize=9)
        ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
