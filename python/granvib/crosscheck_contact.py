"""`granvib crosscheck`: the pair contact's restitution and contact time, and the finite-stiffness
bias to expect at that contact time.

Exact where the relation is (a linear spring-dashpot, granvib.physics.restitution with
m_eff = m/2): pair gran/hooke and gran/hooke/history without limit_damping, pair granular
hooke with damping mass_velocity (gamma_n = damp) or velocity (gamma_n = damp / m_eff).
Otherwise measured by LAMMPS itself: isolated head-on collisions of two spheres (d = m = 1, no
gravity) under the script's own pair_style and pair_coeff and timestep, at the bed's own impact
speeds (the 10, 30, 50, 70 and 90 % quantiles of the approaching normal speeds of the pairs
closer than 1.5 d in the window's first state, and the base speed), e = -v_n,after / v_n,before,
t_c = the time in contact; the hard engine gets the mean e, reported with its spread.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import physics
from .crosscheck_script import Refusal

QUANTILES = (0.1, 0.3, 0.5, 0.7, 0.9)


def impact_speeds(pos: np.ndarray, vel: np.ndarray, v_base: float) -> list[float]:
    from .crosscheck_state import _pairs
    ij, dd = _pairs(pos, None, cut=1.5)
    speeds = []
    if len(ij):
        n = dd / np.linalg.norm(dd, axis=1)[:, None]
        vn = np.einsum("ij,ij->i", vel[ij[:, 1]] - vel[ij[:, 0]], n)
        speeds = -vn[vn < 0]
    if len(speeds) >= 5:
        qs = [float(np.quantile(speeds, q)) for q in QUANTILES]
    else:
        s = float(np.sqrt(np.mean(np.sum(vel ** 2, axis=1)) / 3.0)) or 1.0
        qs = [0.3 * s, s, 3.0 * s]
    if v_base > 0:
        qs.append(v_base)
    return sorted({round(max(q, 1e-3), 12) for q in qs})


def measure(pair_lines: list[str], dt: float, speeds: list[float]) -> dict:
    """Isolated head-on pair collisions in LAMMPS, one pair per speed, 10 d apart."""
    from . import lammps as granvib_lammps
    lmp = granvib_lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    try:
        K = len(speeds)
        span = 10.0 * K + 10.0
        for c in ("units lj", "atom_style sphere", "dimension 3", "boundary f f f",
                  "comm_modify vel yes", f"region gvx_box block -5 {span} -5 5 -5 5 units box",
                  "create_box 1 gvx_box"):
            lmp.command(c)
        gap = 1e-3
        for k in range(K):
            x = 10.0 * k
            lmp.command(f"create_atoms 1 single {x} 0 {-0.5 - gap} units box")
            lmp.command(f"create_atoms 1 single {x} 0 {0.5 + gap} units box")
        lmp.command("set group all diameter 1.0")
        lmp.command(f"set group all density {6.0 / math.pi!r}")
        for line in pair_lines:
            lmp.command(line)
        lmp.command("neighbor 0.3 bin")
        lmp.command("neigh_modify delay 0 every 1 check yes")
        lmp.command(f"timestep {dt!r}")
        lmp.command("fix gvx_nve all nve/sphere")
        for k, v in enumerate(speeds):
            lmp.command(f"group gvx_a{k} id {2 * k + 1}")
            lmp.command(f"group gvx_b{k} id {2 * k + 2}")
            lmp.command(f"velocity gvx_a{k} set 0 0 {0.5 * v!r} units box")
            lmp.command(f"velocity gvx_b{k} set 0 0 {-0.5 * v!r} units box")
        lmp.command("run 0 post no")
        contact_steps = np.zeros(K)
        touched = np.zeros(K, dtype=bool)
        done = np.zeros(K, dtype=bool)
        steps = 0
        chunk = 1
        while not done.all():
            lmp.command(f"run {chunk} pre no post no")
            steps += chunk
            x = lmp.numpy.extract_atom("x")
            ids = lmp.numpy.extract_atom("id")
            order = np.argsort(ids)
            z = x[order, 2]
            sep = z[1::2] - z[0::2]
            inside = sep < 1.0
            contact_steps += inside * chunk
            touched |= inside
            done = touched & ~inside
            if steps > 2_000_000:
                raise Refusal("the measured pair collisions did not end within 2e6 steps (an "
                              "overdamped or cohesive contact)")
        v = lmp.numpy.extract_atom("v")
        ids = lmp.numpy.extract_atom("id")
        order = np.argsort(ids)
        vz = v[order, 2]
        e = (vz[1::2] - vz[0::2]) / np.array(speeds)
    finally:
        lmp.close()
    return {"speeds": [float(s) for s in speeds], "e": [float(x) for x in e],
            "tc": [float(s * dt) for s in contact_steps]}


def pair_contact(spec: dict, pos: np.ndarray, vel: np.ndarray, v_base: float) -> dict:
    """{'restitution', 'tc', 'source': 'exact'|'measured', 'spread', 'per_speed'}."""
    pr = spec["pair"]
    if pr["exact"]:
        e, tc = physics.restitution(pr["kn"], pr["gamma_n"], 0.5)
        return {"restitution": e, "tc": tc, "source": "exact",
                "relation": f"linear spring-dashpot, k_n = {pr['kn']:.10g}, gamma_n = "
                            f"{pr['gamma_n']:.10g}, m_eff = 1/2",
                "spread": 0.0, "per_speed": None}
    speeds = impact_speeds(pos, vel, v_base)
    m = measure(pr["lines"], spec["dt"], speeds)
    es = np.array(m["e"])
    if not (es > 0).all() or not (es <= 1.0 + 1e-6).all():
        raise Refusal(f"pair_style {pr['style']}: measured restitution {es.min():.4g} ... "
                      f"{es.max():.4g} outside (0, 1]: not a contact the hard engine can follow")
    mid = len(speeds) // 2
    return {"restitution": float(min(1.0, es.mean())), "tc": m["tc"][mid], "source": "measured",
            "relation": f"{pr['style']} {pr.get('model', '')}: isolated head-on collisions at "
                        "the bed's impact speeds",
            "spread": float(es.max() - es.min()), "std": float(es.std(ddof=1)) if len(es) > 1
            else 0.0, "per_speed": m}


def tradeoff_bias(tc: float) -> dict:
    """The beta error of the soft engine against the hard one measured at the nearest contact
    time of the project's trade-off data (examples/paper/tradeoff/*.json)."""
    from . import repo_root
    rows = []
    for f in sorted((repo_root() / "examples" / "paper" / "tradeoff").glob("N*.json")):
        try:
            d = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        for lv in d.get("levels", []):
            if lv.get("tc") and lv.get("beta_rel_error") is not None:
                sig = lv.get("beta_sigma")
                err = abs(lv["beta_rel_error"] / sig) if sig else None
                rows.append({"data": f.name, "tc": lv["tc"], "beta_rel_error":
                             lv["beta_rel_error"], "beta_rel_error_err": err})
    if not rows:
        return {"note": "no trade-off data found"}
    tcs = sorted({r["tc"] for r in rows})
    near = min(tcs, key=lambda t: abs(math.log(t / tc)))
    sel = [r for r in rows if r["tc"] == near]
    out = {"tc": tc, "nearest_measured_tc": near, "measured": sel}
    if tc > max(tcs) * 1.5:
        out["note"] = (f"t_c = {tc:.3g} is softer than every measured level (largest "
                       f"{max(tcs):g}): the bias there is not measured")
    elif tc < min(tcs) / 1.5:
        out["note"] = (f"t_c = {tc:.3g} is stiffer than every measured level (smallest "
                       f"{min(tcs):g}): the bias there is at most that level's")
    else:
        out["note"] = ("beta error of the soft engine against the hard one at t_c = "
                       f"{near:g}: " + ", ".join(
                           f"{r['data'][:-5]} {100 * r['beta_rel_error']:+.2f} % +- "
                           f"{100 * (r['beta_rel_error_err'] or 0):.2f} %" for r in sel))
    return out
