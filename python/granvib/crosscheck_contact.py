"""`granvib crosscheck`: the pair contact's restitution and contact time, and the finite-stiffness
bias to expect at that contact time; the tangential restitution beta_0 of rough contacts.

Exact where the relation is (a linear spring-dashpot, granvib.physics.restitution with
m_eff = m/2): pair gran/hooke and gran/hooke/history without limit_damping, pair granular
hooke with damping mass_velocity (gamma_n = damp) or velocity (gamma_n = damp / m_eff).
Otherwise measured by LAMMPS itself: isolated head-on collisions of two spheres (d = m = 1, no
gravity) under the script's own pair_style and pair_coeff and timestep, at the bed's own impact
speeds (the 10, 30, 50, 70 and 90 % quantiles of the approaching normal speeds of the pairs
closer than 1.5 d in the window's first state, and the base speed), e = -v_n,after / v_n,before,
t_c = the time in contact; the hard engine gets the mean e, reported with its spread.

Friction: the pair's mu is the hard engine's Coulomb friction; its beta_0 (Walton's tangential
restitution of sticking contacts) is exact where the tangential force is a linear
spring-dashpot over a linear normal contact (gran/hooke/history, gran/hooke's viscous tangential
force, pair granular hooke with linear_history or linear_nohistory): the sticking contact's
-u(t_c) / u_0 (granvib.physics.tangential_restitution, q = 2/5, the pair's m_eff and t_c).
Otherwise measured by LAMMPS in isolated oblique collisions at tan psi = mu / 2 (sticking), spins
0, at the same impact speeds: the mean beta, with its spread. Each pair of species (atom types)
gets its own values (m_eff = m_i m_j / (m_i + m_j)).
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
    """Isolated head-on pair collisions of unit spheres in LAMMPS, one pair per speed."""
    m = measure_cases(pair_lines, dt, [{"ta": 1, "tb": 1, "da": 1.0, "db": 1.0, "ma": 1.0,
                                        "mb": 1.0, "vn": v, "ut": 0.0} for v in speeds], 1)
    return {"speeds": [float(v) for v in speeds], "e": m["e"], "tc": m["tc"]}


def measure_cases(pair_lines: list[str], dt: float, cases: list[dict], ntypes: int) -> dict:
    """Isolated pair collisions in LAMMPS under the script's pair_style, pair_coeff and
    timestep, no gravity, spins 0: case k is a sphere of type ta (diameter da, mass ma) and
    one of type tb approaching along z at the normal speed vn with the relative tangential
    velocity ut along x, 10 d_max apart from the others. e = -v_n,after / v_n,before, beta =
    -(u_after . u_before) / |u_before|^2 of the contact point's relative tangential velocity
    (spins included; n at the separation), t_c = the time in contact."""
    from . import lammps as granvib_lammps
    lmp = granvib_lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    K = len(cases)
    dmax = max(max(c["da"], c["db"]) for c in cases)
    sp = 10.0 * dmax
    try:
        span = sp * K + sp
        for c in ("units lj", "atom_style sphere", "dimension 3", "boundary f f f",
                  "comm_modify vel yes",
                  f"region gvx_box block {-sp} {span} {-sp} {sp} {-sp} {sp} units box",
                  f"create_box {ntypes} gvx_box"):
            lmp.command(c)
        gap = 1e-3
        for k, c in enumerate(cases):
            x = sp * k
            lmp.command(f"create_atoms {c['ta']} single {x} 0 {-0.5 * c['da'] - gap} units box")
            lmp.command(f"create_atoms {c['tb']} single {x} 0 {0.5 * c['db'] + gap} units box")
            for i, (d, m) in ((2 * k + 1, (c["da"], c["ma"])), (2 * k + 2, (c["db"], c["mb"]))):
                lmp.command(f"set atom {i} diameter {d!r}")
                lmp.command(f"set atom {i} density {m / (math.pi / 6.0 * d ** 3)!r}")
        for line in pair_lines:
            lmp.command(line)
        lmp.command(f"neighbor {0.3 * dmax} bin")
        lmp.command("neigh_modify delay 0 every 1 check yes")
        lmp.command(f"timestep {dt!r}")
        lmp.command("fix gvx_nve all nve/sphere")
        for k, c in enumerate(cases):
            M = c["ma"] + c["mb"]
            for i, sgn, mo in ((2 * k + 1, 1.0, c["mb"]), (2 * k + 2, -1.0, c["ma"])):
                lmp.command(f"group gvx_{i} id {i}")
                lmp.command(f"velocity gvx_{i} set {sgn * c['ut'] * mo / M!r} 0 "
                            f"{sgn * c['vn'] * mo / M!r} units box")
        lmp.command("run 0 post no")
        contact_steps = np.zeros(K)
        touched = np.zeros(K, dtype=bool)
        done = np.zeros(K, dtype=bool)
        rsum = np.array([0.5 * (c["da"] + c["db"]) for c in cases])
        final = [None] * K
        steps = 0
        while not done.all():
            lmp.command("run 1 pre no post no")
            steps += 1
            x = lmp.numpy.extract_atom("x")
            order = np.argsort(lmp.numpy.extract_atom("id"))
            xs = x[order]
            dd = xs[1::2] - xs[0::2]
            inside = np.linalg.norm(dd, axis=1) < rsum
            contact_steps += inside
            touched |= inside
            now = touched & ~inside & ~done
            if now.any():
                v = lmp.numpy.extract_atom("v")[order]
                w = lmp.numpy.extract_atom("omega")[order]
                for k in np.nonzero(now)[0]:
                    final[k] = (dd[k].copy(), v[2 * k].copy(), v[2 * k + 1].copy(),
                                w[2 * k].copy(), w[2 * k + 1].copy())
            done |= now
            if steps > 2_000_000:
                raise Refusal("the measured pair collisions did not end within 2e6 steps (an "
                              "overdamped or cohesive contact)")
    finally:
        lmp.close()
    e, beta = [], []
    for c, (dd, va, vb, wa, wb) in zip(cases, final):
        n = dd / np.linalg.norm(dd)
        vr = va - vb
        e.append(float(-(vr @ n) / c["vn"]))
        u = vr + np.cross(0.5 * c["da"] * wa + 0.5 * c["db"] * wb, n)
        ut = u - (u @ n) * n
        beta.append(float(-ut[0] / c["ut"]) if c["ut"] else None)
    return {"e": e, "beta": beta, "tc": [float(s * dt) for s in contact_steps]}


Q = 0.4         # I / (m r^2) of fix nve/sphere's solid spheres
TAN_PSI_PER_MU = 0.5     # the measured oblique collisions: tan psi = 0.5 mu (they stick)


def entry_for(pr: dict, ta: int, tb: int) -> dict:
    """The pair_coeff line that sets the pair of types ta, tb (the last that matches)."""
    from .crosscheck_script import type_matches
    hit = None
    for e in pr["entries"]:
        if (type_matches(e["I"], ta) and type_matches(e["J"], tb)) or (
                type_matches(e["I"], tb) and type_matches(e["J"], ta)):
            hit = e
    if hit is None:
        raise Refusal(f"no pair_coeff line sets the pair of atom types {ta} {tb}")
    return hit


def _smooth(e: dict) -> bool:
    return not (e["mu"] > 0 and (e["kt"] > 0 or e["gamma_t"] > 0 or e.get("x_gamma_t", 0) > 0
                                 or not e["tangential_exact"]))


def pair_contact(spec: dict, pos: np.ndarray, vel: np.ndarray, v_base: float,
                 species: list[dict] | None = None) -> dict:
    """The contact of each pair of species (species: crosscheck_state.species_of; None: unit
    spheres of type 1): {'restitution', 'tc', 'source': 'exact'|'measured', 'spread',
    'per_speed', 'friction', 'tangential_restitution', 'tangential_source', ...} for the pair of
    the first species at the top level, every pair under 'pairs' ("a-b", species indices)."""
    pr = spec["pair"]
    species = species or [{"type": 1, "diameter": 1.0, "mass": 1.0, "name": "type1"}]
    ntypes = max(sp["type"] for sp in species)
    pairs, speeds = {}, None
    for a in range(len(species)):
        for b in range(a, len(species)):
            A, B = species[a], species[b]
            e = entry_for(pr, A["type"], B["type"])
            meff = A["mass"] * B["mass"] / (A["mass"] + B["mass"])
            c = {"types": [A["type"], B["type"]], "line": e["line"], "m_eff": meff,
                 "friction": e["mu"]}
            gn = None
            if e["normal_exact"]:
                gn = e["gamma_n"] if e["gamma_n_per_mass"] else e["gamma_n"] / meff
                rest, tc = physics.restitution(e["kn"], gn, meff)
                c.update(restitution=rest, tc=tc, source="exact", spread=0.0, per_speed=None,
                         relation=f"linear spring-dashpot, k_n = {e['kn']:.10g}, gamma_n = "
                                  f"{gn:.10g}, m_eff = {meff:.10g}")
            if _smooth(e):
                c.update(tangential_restitution=-1.0, tangential_source="smooth",
                         friction=0.0 if not e["mu"] else e["mu"])
            elif e["normal_exact"] and e["tangential_exact"]:
                gt = e["gamma_t"] if "x_gamma_t" not in e else e["x_gamma_t"] * gn
                b0 = physics.tangential_restitution(e["kt"], gt, meff, Q, c["tc"])
                c.update(tangential_restitution=max(-1.0, min(1.0, b0)),
                         tangential_source="exact", tangential_relation=(
                             f"sticking tangential spring-dashpot, k_t = {e['kt']:.10g}, "
                             f"gamma_t = {gt:.10g}, m_eff = {meff:.10g}, q = {Q}, over t_c = "
                             f"{c['tc']:.6g}"))
            if "restitution" not in c or "tangential_restitution" not in c:
                if speeds is None:
                    speeds = impact_speeds(pos, vel, v_base)
                tp = TAN_PSI_PER_MU * e["mu"] if not _smooth(e) else 0.0
                cases = [{"ta": A["type"], "tb": B["type"], "da": A["diameter"],
                          "db": B["diameter"], "ma": A["mass"], "mb": B["mass"], "vn": v,
                          "ut": v * tp} for v in speeds]
                m = measure_cases(pr["lines"], spec["dt"], cases, ntypes)
                es = np.array(m["e"])
                if not (es > 0).all() or not (es <= 1.0 + 1e-6).all():
                    raise Refusal(f"pair_style {pr['style']}: measured restitution "
                                  f"{es.min():.4g} ... {es.max():.4g} of types {A['type']} "
                                  f"{B['type']} outside (0, 1]: not a contact the hard engine "
                                  "can follow")
                mid = len(speeds) // 2
                if "restitution" not in c:
                    c.update(restitution=float(min(1.0, es.mean())), tc=m["tc"][mid],
                             source="measured",
                             relation=f"{pr['style']} {e['model']}: isolated collisions at the "
                                      "bed's impact speeds",
                             spread=float(es.max() - es.min()),
                             std=float(es.std(ddof=1)) if len(es) > 1 else 0.0,
                             per_speed={"speeds": [float(v) for v in speeds], "e": m["e"],
                                        "tc": m["tc"]})
                if "tangential_restitution" not in c:
                    bs = np.array(m["beta"])
                    c.update(tangential_restitution=float(max(-1.0, min(1.0, bs.mean()))),
                             tangential_source="measured",
                             tangential_spread=float(bs.max() - bs.min()),
                             tangential_relation=(
                                 f"{pr['style']} {e.get('tangential')}: isolated oblique "
                                 f"collisions, tan psi = {tp:.4g} (sticking), spins 0, at the "
                                 "bed's impact speeds"),
                             tangential_per_speed={"speeds": [float(v) for v in speeds],
                                                   "beta": m["beta"]})
            pairs[f"{a}-{b}"] = c
    top = dict(pairs["0-0"])
    top["pairs"] = pairs
    return top


def wall_tangential(fix: dict, c: float, kn: float, species: list[dict], what: str) -> dict:
    """beta_0 of fix granvib/wall's or granvib/base's keyword tangential (F_t = -(k_t xi +
    m gamma_t u)) for a sphere of mass m against the wall: a sticking contact over the wall's
    normal contact time t_c(m) = sqrt(m (pi^2 + ln^2 c) / k_n); one value for every species
    (the hard engine's wall has one beta_0), else refused."""
    t = fix.get("tangential")
    if not t or t["mu"] <= 0 or (t["kt"] <= 0 and t["gamma_t"] <= 0):
        return {"friction": t["mu"] if t else 0.0, "tangential_restitution": -1.0,
                "source": "smooth"}
    vals = []
    for sp in species:
        m = sp["mass"]
        lc = math.log(c) if c > 0 else -math.inf
        tc = math.sqrt(m * (math.pi ** 2 + lc * lc) / kn)
        vals.append(physics.tangential_restitution(t["kt"], t["gamma_t"], m, Q, tc))
    if max(vals) - min(vals) > 1e-9:
        raise Refusal(f"{what} tangential {t['kt']:g} {t['gamma_t']:g} {t['mu']:g}: its "
                      "sticking tangential restitution differs between the species ("
                      + ", ".join(f"m = {sp['mass']:g}: {v:.6g}" for sp, v in zip(species, vals))
                      + "; gamma_t > 0 damps the heavier spheres' longer contacts more): the "
                      "hard engine's wall and base have one beta_0")
    return {"friction": t["mu"], "tangential_restitution": max(-1.0, min(1.0, vals[0])),
            "source": "exact", "relation": f"sticking tangential spring-dashpot, k_t = "
            f"{t['kt']:.10g}, gamma_t = {t['gamma_t']:.10g}, m = 1, q = {Q}, over the contact "
            "time of k_n and c"}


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
