"""`granvib compare DIR_A DIR_B [...]`: side-by-side ledger and beta (with errors), profile
differences against the first run, and overlay plots of D_par(z), D_perp(z), T_alpha(z), eta(z).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import results as res

ROWS = [("engine", "engine"), ("time", "t"), ("P_b", "P_b"), ("D_pp", "D_pp"),
        ("D_pp_par", "D_pp_par"), ("D_pp_perp", "D_pp_perp"), ("D_pw", "D_pw"),
        ("beta", "beta"), ("beta_wall", "beta_wall"), ("balance.par_residual", "par residual"),
        ("balance.perp_residual", "perp residual"), ("T.x", "T_x"), ("T.z", "T_z"),
        ("base_force_mean", "base force"), ("base_force_expected", "N m g"),
        ("steady.verdict", "steady"), ("performance.wall_seconds", "wall s")]
MAP_QUANTITIES = ["eta", "T_x", "T_y", "T_z", "D_pp_par", "D_pp_perp"]


def _err_key(dotted: str) -> str:
    """The contract's error of a summary value: P_b -> P_b_err, T.x -> T_err.x."""
    if dotted == "base_force_mean":
        return "base_force_err"
    head, _, tail = dotted.partition(".")
    return f"{head}_err" + (f".{tail}" if tail else "")


def map_diff(a: dict, b: dict, q: str) -> dict:
    """Bin by bin b - a of a map column on identical bins: chi2 per bin and the fraction within
    2 sigma, over bins where both are finite and have errors and both runs' eta > 1e-3 (a bin
    visited in only one block has a zero block error)."""
    if q not in a or q not in b or len(a[q]) != len(b[q]):
        return {}
    d = b[q] - a[q]
    ea, eb = a.get(q + "_err"), b.get(q + "_err")
    if ea is None or eb is None:
        return {}
    sig = np.sqrt(ea ** 2 + eb ** 2)
    w = np.isfinite(d) & np.isfinite(sig) & (sig > 0)
    if "eta" in a and "eta" in b:
        w &= (np.nan_to_num(a["eta"]) > 1e-3) & (np.nan_to_num(b["eta"]) > 1e-3)
    if not w.any():
        return {}
    x = d[w] / sig[w]
    return {"chi2": float(np.mean(x ** 2)), "within2": float(np.mean(np.abs(x) <= 2)),
            "nbins": int(w.sum())}


def _get(s: dict, dotted: str):
    cur = s
    for k in dotted.split("."):
        if not isinstance(cur, dict) or k not in cur:
            return None
        cur = cur[k]
    return cur


def _cell(x, e=None) -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    x = res.num(x)
    if e is not None and not math.isnan(res.num(e)):
        return f"{x:.4f}+-{res.num(e):.4f}"
    return f"{x:.6g}"


def smoothed(p: dict | None, width: float) -> dict | None:
    """The profile with every column (but z) averaged over a running window of `width` in z
    (errors divided by sqrt(bins)); width 0 = unchanged. The soft engine attributes a contact's
    power half to each atom (at +- n_z/2 from the contact point where the hard engine bins it),
    so D(z) of the two engines are compared after smoothing over about one diameter."""
    if p is None or width <= 0 or len(p["z"]) < 2:
        return p
    dz = float(np.median(np.diff(p["z"])))
    k = int(round(width / dz))
    if k <= 1:
        return p
    ker = np.ones(k)
    out = {"z": p["z"]}
    for c, v in p.items():
        if c == "z":
            continue
        ok = np.isfinite(v)
        n = np.convolve(ok.astype(float), ker, mode="same")
        with np.errstate(invalid="ignore", divide="ignore"):
            if c.endswith("_err"):
                out[c] = np.sqrt(np.convolve(np.where(ok, v, 0.0) ** 2, ker, mode="same")) / n
            else:
                out[c] = np.convolve(np.where(ok, v, 0.0), ker, mode="same") / n
        out[c] = np.where(ok, out[c], np.nan)
    return out


def profile_diff(a: dict, b: dict, q: str, smooth: float = 0.0, zmin: float = 0.0) -> dict:
    """b - a for column q of two profiles_z tables on a's z grid (b interpolated), over the
    common z range where both are finite (temperatures: where a's eta > 1e-3). rms_rel: RMS difference / max |a|;
    chi2: mean of (diff / combined error)^2 where both have q_err; within2: fraction within
    2 sigma."""
    if a is None or b is None or q not in a or q not in b:
        return {}
    if q.startswith("D_"):      # only the contact power is attributed differently
        a, b = smoothed(a, smooth), smoothed(b, smooth)
    za, ya = a["z"], a[q]
    zb, yb = b["z"], b[q]
    lo, hi = max(za.min(), zb.min()), min(za.max(), zb.max())
    m = (za >= max(lo, zmin)) & (za <= hi) & np.isfinite(ya)
    if "eta" in a and q.startswith("T_"):
        m &= np.nan_to_num(a["eta"]) > 1e-3     # temperatures only where there is a bed
    okb = np.isfinite(yb)
    if m.sum() < 2 or okb.sum() < 2:
        return {}
    yb_i = np.interp(za[m], zb[okb], yb[okb])
    d = yb_i - ya[m]
    scale = np.nanmax(np.abs(ya[m])) or 1.0
    out = {"max_abs": float(np.nanmax(np.abs(d))), "rms_rel": float(np.sqrt(np.nanmean(d ** 2))
                                                                    / scale),
           "scale": float(scale)}
    ea, eb = a.get(q + "_err"), b.get(q + "_err")
    if ea is not None or eb is not None:
        ea_m = ea[m] if ea is not None else 0.0
        eb_i = np.interp(za[m], zb[okb], eb[okb]) if eb is not None else 0.0
        sig = np.sqrt(np.asarray(ea_m) ** 2 + np.asarray(eb_i) ** 2)
        w = (sig > 0) & np.isfinite(sig) & (np.abs(ya[m]) > 1e-3 * scale)
        if w.any():
            x = d[w] / sig[w]
            out["chi2"] = float(np.mean(x ** 2))
            out["within2"] = float(np.mean(np.abs(x) <= 2))
            out["nbins"] = int(w.sum())
    return out


def slab_integrals(p: dict, q: str, split: float = 2.0) -> tuple[float, float]:
    """Int D(z) dz below and above z = split (the split is at a bin edge for dz | split)."""
    z, y = p["z"], np.nan_to_num(p[q])
    dz = float(np.median(np.diff(z))) if len(z) > 1 else 1.0
    return float(y[z < split].sum() * dz), float(y[z >= split].sum() * dz)


def compare(dirs, out=None, plots=True, smooth=0.0, zmin=0.0) -> str:
    runs = [res.load_run(d) for d in dirs]
    names = [Path(d).name for d in dirs]
    w = max(20, *(len(n) for n in names)) + 2
    L = [f"{'':16s}" + "".join(f"{n:>{w}s}" for n in names)]
    for key, lab in ROWS:
        cells = []
        for r in runs:
            s = r["summary"]
            v = _get(s, key)
            e = _get(s, _err_key(key)) if not isinstance(v, str) else None
            cells.append(_cell(v, e))
        L.append(f"{lab:16s}" + "".join(f"{c:>{w}s}" for c in cells))
    a = runs[0]["summary"]
    from . import contract
    L.append("")
    L.append(f"output contract against {names[0]} (shared keys, columns and bins):")
    for d, n in zip(dirs[1:], names[1:]):
        diff = contract.differences(dirs[0], d)
        L.append(f"  {n}: " + ("same keys, columns and bins" if not diff else
                               f"{len(diff)} difference(s)"))
        L += [f"    {x}" for x in diff]
    for r, n in zip(runs[1:], names[1:]):
        for key in ("rz", "xz"):
            ma, mb = runs[0][key], r[key]
            if ma is None or mb is None:
                continue
            lat = "x" if key == "xz" else "r"
            if len(ma["z"]) != len(mb["z"]) or not (
                    np.allclose(ma["z"], mb["z"]) and np.allclose(ma[lat], mb[lat])):
                continue
            for q in MAP_QUANTITIES:
                m = map_diff(ma, mb, q)
                if m:
                    L.append(f"  {n}: map {q}({lat}, z) bin by bin: chi2/bin {m['chi2']:.2f}, "
                             f"within 2 sigma {100 * m['within2']:.0f} % of {m['nbins']} bins "
                             "(eta > 1e-3)")
    L.append("")
    L.append(f"against {names[0]}" + (f" (profiles smoothed over {smooth:g} d in z)" if smooth
                                       else "") + (f", bins with z >= {zmin:g}" if zmin else "")
             + ":")
    for r, n in zip(runs[1:], names[1:]):
        s = r["summary"]
        ba, bb = res.num(a.get("beta")), res.num(s.get("beta"))
        ea, eb = res.num(a.get("beta_err"), 0), res.num(s.get("beta_err"), 0)
        sig = math.sqrt((0 if math.isnan(ea) else ea) ** 2 + (0 if math.isnan(eb) else eb) ** 2)
        rel = (bb - ba) / ba if ba else math.nan
        L.append(f"  {n}: beta {bb - ba:+.4f} ({100 * rel:+.2f} %"
                 + (f", {(bb - ba) / sig:+.2f} sigma" if sig > 0 else "") + ")")
        for q in ("D_pp_par", "D_pp_perp", "T_x", "T_z", "eta"):
            d = profile_diff(runs[0]["z"], r["z"], q, smooth=smooth, zmin=zmin)
            if not d:
                continue
            txt = f"    {q + '(z)':12s} max|diff| {d['max_abs']:.4g}  rms/max|A| {d['rms_rel']:.3f}"
            if "chi2" in d:
                who = [n for n, rr in ((names[0], runs[0]), (n, r))
                       if rr["z"] is not None and q + "_err" in rr["z"]]
                txt += f"  chi2/bin {d['chi2']:.2f}  within 2 sigma {100 * d['within2']:.0f} % " \
                       f"of {d['nbins']} bins (errors of {', '.join(who)} only)" \
                       if len(who) == 1 else \
                       f"  chi2/bin {d['chi2']:.2f}  within 2 sigma {100 * d['within2']:.0f} % " \
                       f"of {d['nbins']} bins"
            L.append(txt)
        if runs[0]["z"] is not None and r["z"] is not None:
            for q in ("D_pp_par", "D_pp_perp"):
                if q in runs[0]["z"] and q in r["z"]:
                    (a1, a2), (b1, b2) = slab_integrals(runs[0]["z"], q), slab_integrals(r["z"], q)
                    L.append(f"    Int {q}(z) dz over z < 2: {a1:.5g} vs {b1:.5g}"
                             f" ({100 * (b1 - a1) / abs(a1) if a1 else math.nan:+.1f} %), z >= 2: "
                             f"{a2:.5g} vs {b2:.5g} "
                             f"({100 * (b2 - a2) / abs(a2) if a2 else math.nan:+.1f} %)")
    if plots:
        files = overlay(runs, names, out or Path(dirs[0]) / "compare")
        L.append("")
        L.append("plots: " + ", ".join(str(f) for f in files))
    return "\n".join(L)


def overlay(runs, names, out) -> list[Path]:
    from . import plot
    plt = plot.plt
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5))
    panels = [("D_pp_par", axes[0, 0]), ("D_pp_perp", axes[0, 1]), ("T", axes[1, 0]),
              ("eta", axes[1, 1])]
    ztop = None
    for i, (r, n) in enumerate(zip(runs, names)):
        zp = r["z"]
        if zp is None:
            continue
        zt = plot._ztop(zp)
        ztop = max(ztop or 0, zt or 0) or None
        c = f"C{i % 10}"
        for q, ax in panels:
            if q == "T":
                plot._line(ax, zp, "T_x", c, f"{n} T_x", ls="--")
                plot._line(ax, zp, "T_z", c, f"{n} T_z")
            else:
                plot._line(ax, zp, q, c, n)
    for q, ax in panels:
        ax.set_xlabel("z")
        ax.set_ylabel({"T": "T_alpha(z)", "eta": "eta(z)"}.get(q, q + "(z)"))
        if ztop:
            ax.set_xlim(0, ztop)
        if q.startswith("D"):
            ax.axhline(0, color="k", lw=0.5)
        ax.legend(fontsize=7)
    fig.tight_layout()
    f = out / "compare_profiles.png"
    fig.savefig(f, dpi=110)
    plt.close(fig)
    return [f]
