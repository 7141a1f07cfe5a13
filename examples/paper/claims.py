#!/usr/bin/python3
"""Check each claim of Krouskop & Talbot against the data in examples/paper/data/ (written by
the sweeps) and print a markdown table for report.md.

    /usr/bin/python3 examples/paper/claims.py            (from the repository root)

Profiles of the hard engine carry no per-bin errors; as a stand-in, "bin noise" is the scatter
of D_perp(z) about its 5-bin running mean inside the bed (eta > 0.01) above the peak at the
base (z > z_max + 1), stated with each table.
"""
import csv
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
sys.path.insert(0, str(HERE.parents[1] / "python"))
from granvib import results as res  # noqa: E402


def rows(name):
    f = DATA / f"{name}.csv"
    if not f.exists():
        return []
    with open(f) as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    out = []
    for r in csv.DictReader(lines):
        out.append({k: _num(v) for k, v in r.items()})
    return out


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return v


def profiles(name):
    d = DATA / name
    if not d.is_dir():
        return {}
    return {f.stem: res.read_profile(f) for f in sorted(d.glob("p*.csv"))
            if not f.stem.endswith("profiles_rz")}


def extrema(p):
    z, perp, par = p["z"], p["D_pp_perp"], p["D_pp_par"]
    i_max, i_min, j_min = int(np.nanargmax(perp)), int(np.nanargmin(perp)), int(np.nanargmin(par))
    # noise: scatter of D_perp(z) about its 5-bin running mean where the bed is (eta > 0.01)
    eta = p.get("eta")
    smooth = np.convolve(np.nan_to_num(perp), np.ones(5) / 5, mode="same")
    where = (eta > 0.01) if eta is not None else np.isfinite(perp)
    where &= z > z[i_max] + 1.0            # away from the sharp peak at the base
    noise = float(np.nanstd((perp - smooth)[where]) * math.sqrt(5 / 4))
    return {"perp_max": perp[i_max], "z_perp_max": z[i_max], "perp_min": perp[i_min],
            "z_perp_min": z[i_min], "par_min": par[j_min], "z_par_min": z[j_min],
            "par_pos_frac": float(np.mean(par[np.isfinite(par)] > 0)),
            "par_max": float(np.nanmax(par)), "noise": noise,
            "se_perp_min": float(p["D_pp_perp_err"][i_min]) if "D_pp_perp_err" in p else math.nan,
            "se_perp_max": float(p["D_pp_perp_err"][i_max]) if "D_pp_perp_err" in p else math.nan,
            "se_par_min": float(p["D_pp_par_err"][j_min]) if "D_pp_par_err" in p else math.nan}


def table(title, header, body):
    print(f"\n**{title}**\n")
    print("| " + " | ".join(header) + " |")
    print("|" + " --- |" * len(header))
    for b in body:
        print("| " + " | ".join(str(x) for x in b) + " |")


def fmt(x, e=None, d=3):
    if e is None or not math.isfinite(e):
        return f"{x:.{d}f}"
    return f"{x:.{d}f} +- {e:.{d}f}"


def beta_claims(name, xkey, xlabel, expect="rises"):
    rs = rows(name)
    if not rs:
        print(f"\n({name}: no data yet)")
        return
    Ns = sorted({r["system.particles"] for r in rs})
    xs = sorted({r[xkey] for r in rs})
    body = []
    for N in Ns:
        line = [int(N)]
        for x in xs:
            r = next((r for r in rs if r["system.particles"] == N and r[xkey] == x), None)
            line.append(fmt(r["beta"], r["beta_err"]) if r else "-")
        body.append(line)
    table(f"{name}: beta +- err (rows N, columns {xlabel})", ["N"] + [f"{x:g}" for x in xs], body)
    # integrated signs, beta vs beta_wall
    sgn = sum(1 for r in rs if r["D_pp_par"] < 0 < r["D_pp_perp"])
    steady = [r for r in rs if not (isinstance(r.get("unsteady"), float)
                                    and abs(r["unsteady"]) > 0.02)]
    dev = [abs(r["beta"] - r["beta_wall"]) / r["beta_err"] for r in steady
           if isinstance(r.get("beta_err"), float) and r["beta_err"] > 0]
    print(f"\n- D_pp_par < 0 < D_pp_perp at {sgn} of {len(rs)} points; 0 < beta < 1 at "
          f"{sum(1 for r in rs if 0 < r['beta'] < 1)} of {len(rs)}; over the {len(steady)} steady "
          "points |beta - beta_wall| / beta_err: "
          f"median {np.median(dev):.2f}, max {max(dev):.2f}")
    uns = [r for r in rs if isinstance(r.get("unsteady"), float) and abs(r["unsteady"]) > 0.02]
    if uns:
        print("- not steady (stored energy change > 2 % of the base's input over the window): "
              + ", ".join(f"{r['point']} ({100 * r['unsteady']:.0f} %, beta {r['beta']:.3f} vs "
                          f"beta_wall {r['beta_wall']:.3f})" for r in uns))
    tz = sum(1 for r in rs if r["T_z"] > r["T_x"])
    print(f"- T_z > T_x (bed averages) at {tz} of {len(rs)} points")
    # trends
    up = []
    for N in Ns:
        b = [next(r["beta"] for r in rs if r["system.particles"] == N and r[xkey] == x)
             for x in xs if any(r["system.particles"] == N and r[xkey] == x for r in rs)]
        up.append(all((b2 > b1) == (expect == "rises") for b1, b2 in zip(b, b[1:])))
    print(f"- beta {expect} monotonically with {xlabel} at fixed N for {sum(up)} of {len(Ns)} "
          "N values")
    dn = []
    for x in xs:
        b = [next(r["beta"] for r in rs if r["system.particles"] == N and r[xkey] == x)
             for N in Ns if any(r["system.particles"] == N and r[xkey] == x for r in rs)]
        dn.append(all(b2 < b1 for b1, b2 in zip(b, b[1:])))
    print(f"- beta falls monotonically with N at fixed {xlabel} for {sum(dn)} of {len(xs)} values")


def profile_claims(name, label):
    ps = profiles(name)
    if not ps:
        print(f"\n({name}: no data yet)")
        return {}
    body = []
    ex = {}
    for k, p in ps.items():
        e = extrema(p)
        ex[k] = e
        se = (lambda x: f" +- {x:.1f}" if math.isfinite(x) else "")
        body.append([k, f"{e['perp_max']:.1f}{se(e['se_perp_max'])} at z={e['z_perp_max']:.2f}",
                     f"{e['perp_min']:.1f}{se(e['se_perp_min'])} at z={e['z_perp_min']:.2f}",
                     f"{e['par_min']:.1f}{se(e['se_par_min'])} at z={e['z_par_min']:.2f}",
                     f"{e['par_max']:.2f}", f"{e['noise']:.1f}"])
    table(f"{name}: extrema of the reduced profiles ({label}; +- = s.e. over seeds where "
          "there are several)",
          ["point", "max D_perp(z)", "min D_perp(z)", "min D_par(z)", "max D_par(z)",
           "bin noise of D_perp(z)"], body)
    return ex


def maps_claims():
    f = DATA / "fig02_06_maps_N2100" / "p000_profiles_rz.csv"
    if not f.exists():
        print("\n(maps: no data yet)")
        return
    m = res.read_profile(f)
    par, perp, eta, z, r = m["D_pp_par"], m["D_pp_perp"], m["eta"], m["z"], m["r"]
    ip, jp, ke = int(np.nanargmax(perp)), int(np.nanargmin(par)), int(np.nanargmax(eta))
    ok = np.isfinite(par) & (par != 0)
    print("\n**maps (N = 2100, v_b = 1.57)**\n")
    print(f"- D_par(r,z) > 0 in {int(np.sum(par[ok] > 0))} of {int(ok.sum())} non-empty bins "
          f"(largest positive {np.nanmax(par):.3g} vs minimum {np.nanmin(par):.3g})")
    if "D_pp_par_err" in m:
        e = m["D_pp_par_err"]
        sig = ok & (par > 2 * e) & (e > 0)
        sig3 = ok & (par > 3 * e) & (e > 0)
        print(f"- with the seed-to-seed errors: D_par(r,z) > 2 s.e. in {int(sig.sum())} bins, "
              f"> 3 s.e. in {int(sig3.sum())} bins (of {int(ok.sum())}; expected by chance at "
              f"2 s.e. if D_par = 0 there: about 2.3 % of the bins tested)")
        if sig3.any():
            k = np.where(sig3)[0]
            print(f"  (r, z) of the > 3 s.e. bins: " + ", ".join(f"({r[i]:.2f}, {z[i]:.2f})"
                                                              for i in k[:8]))
    print(f"- max D_perp(r,z) = {perp[ip]:.3g} at (r, z) = ({r[ip]:.2f}, {z[ip]:.2f}); "
          f"min D_par(r,z) = {par[jp]:.3g} at ({r[jp]:.2f}, {z[jp]:.2f}); max eta = {eta[ke]:.3f} "
          f"at ({r[ke]:.2f}, {z[ke]:.2f})")
    s = res.read_profile(DATA / "fig02_06_maps_N2100" / "p000_profiles_z.csv")
    iz = int(np.nanargmax(s["eta"]))
    i1, j1, k1 = int(np.nanargmax(s["D_pp_perp"])), int(np.nanargmin(s["D_pp_par"])), \
        int(np.nanargmin(s["D_pp_perp"]))
    print(f"- reduced: max D_perp(z) {s['D_pp_perp'][i1]:.1f} at z = {s['z'][i1]:.2f}, min "
          f"D_par(z) {s['D_pp_par'][j1]:.1f} at z = {s['z'][j1]:.2f}, min D_perp(z) "
          f"{s['D_pp_perp'][k1]:.1f} at z = {s['z'][k1]:.2f}; max eta(z) {s['eta'][iz]:.3f} at "
          f"z = {s['z'][iz]:.2f}")
    tx, tz = np.nanmean(s["T_x"][s["eta"] > 0.01]), np.nanmean(s["T_z"][s["eta"] > 0.01])
    frac = np.mean((s["T_z"] > s["T_x"])[s["eta"] > 0.01])
    print(f"- T_z(z) > T_x(z) in {100 * frac:.0f} % of the slices with eta > 0.01 "
          f"(slice means {tz:.2f} vs {tx:.2f})")


if __name__ == "__main__":
    beta_claims("fig03_beta_vs_vb", "v_b", "v_b")
    beta_claims("fig04_beta_vs_c", "particle.restitution", "c")
    beta_claims("fig05_beta_vs_cw", "wall.restitution", "c_w", expect="falls")
    maps_claims()
    profile_claims("fig07_profiles_vs_N", "v_b = 1.57, N varied")
    profile_claims("fig08_profiles_vs_vb", "N = 2100, v_b varied (nu in the name)")
    profile_claims("fig09_profiles_vs_c", "N = 2100, c varied")
    profile_claims("fig10_profiles_vs_cw", "N = 2100, c_w varied")
