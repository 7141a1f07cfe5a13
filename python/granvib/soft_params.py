"""The soft engine's contact parameters: the linear spring-dashpot (k_n, gamma_n) of each contact
from its restitution and contact time (granvib.physics), or from a shipped stiffness level in
potentials/ (tools/make_potentials.py)."""
from __future__ import annotations

import os
import re
from pathlib import Path

from . import physics


class SoftError(RuntimeError):
    """A scene the soft engine cannot run, or a failed LAMMPS run."""


def spring_dashpot(c: float, tc: float, meff: float, key: str = "") -> tuple[float, float]:
    """(k_n, gamma_n) of a linear spring-dashpot contact with restitution c and contact time tc
    for effective mass meff; force = k_n delta - meff gamma_n v_n (gran/hooke convention); the
    relation is granvib.physics.spring_dashpot; key names the restitution's scene key."""
    if not 0.0 < c <= 1.0:
        raise SoftError(f"{key or 'restitution'} {c}: the soft engine needs 0 < c <= 1 (a "
                        "linear dashpot cannot give c = 0)")
    return physics.spring_dashpot(c, tc, meff)


def potentials_dir() -> Path:
    from . import repo_root
    return Path(os.environ.get("GRANVIB_POTENTIALS", repo_root() / "potentials"))


def _c_tag(c: float) -> str:
    return f"{c:g}"


def read_potential(path: Path) -> dict:
    """The `variable gv_NAME equal VALUE` lines of a potentials/ include file."""
    out = {}
    for line in path.read_text(errors="replace").splitlines():
        t = line.split()
        if len(t) >= 4 and t[0] == "variable" and t[2] == "equal" and t[1].startswith("gv_"):
            try:
                out[t[1][3:]] = float(t[3])
            except ValueError:
                pass
    return out


def shipped_levels(scene: dict | None = None) -> list[str]:
    """Stiffness levels (contact-time tags, e.g. '1e-3') shipped in potentials/, softest first;
    with a scene: only files made for its restitution values."""
    d = potentials_dir()
    if not d.is_dir():
        return []
    pat = re.compile(r"granvib_c([0-9.]+)_cw([0-9.]+)_cb([0-9.]+)_tc([0-9.eE+-]+)\.inc$")
    levels = {}
    for f in d.iterdir():
        m = pat.match(f.name)
        if not m:
            continue
        if scene is not None and (
                float(m.group(1)) != scene["particle"]["restitution"]
                or float(m.group(2)) != scene["wall"]["restitution"]
                or float(m.group(3)) != scene["base"]["restitution"]):
            continue
        levels[m.group(4)] = float(m.group(4))
    return sorted(levels, key=lambda k: -levels[k])


def level_file(scene: dict, level: str) -> Path | None:
    d = potentials_dir()
    name = (f"granvib_c{_c_tag(scene['particle']['restitution'])}_cw"
            f"{_c_tag(scene['wall']['restitution'])}_cb{_c_tag(scene['base']['restitution'])}"
            f"_tc{level}.inc")
    f = d / name
    return f if f.exists() else None


def contact_parameters(scene: dict) -> dict:
    """Contact times, timestep, kn and damping. [soft] level = '1e-3' takes them from the shipped
    potentials/granvib_c<c>_cw<c_w>_cb<c_b>_tc<level>.inc (tools/make_potentials.py); a level
    whose file is not shipped for these restitution values (or [soft] tc) is computed here
    with the same exact relations. [soft] tc_wall and tc_base (when > 0) give the wall and base
    contacts their own contact times (their kn from the same relation); the timestep follows the
    shortest contact."""
    soft = scene["soft"]
    c = scene["particle"]["restitution"]
    cw = scene["wall"]["restitution"]
    cb = scene["base"]["restitution"]
    for key, v in (("particle.restitution", c), ("wall.restitution", cw),
                   ("base.restitution", cb)):
        spring_dashpot(v, 1.0, 1.0, key)       # c = 0 is refused, whichever the source
    source = None
    p = None
    if soft["level"]:
        f = level_file(scene, soft["level"])
        if f is not None:
            v = read_potential(f)
            need = ("tc", "kn_pp", "gamma_pp", "kn_wall", "kn_base")
            if all(k in v for k in need):
                tc = v["tc"]
                p = {"tc": tc, "dt": soft["dt_fraction"] * tc, "kn_pp": v["kn_pp"],
                     "gamma_pp": v["gamma_pp"], "kn_wall": v["kn_wall"],
                     "kn_base": v["kn_base"], "level": soft["level"], "level_file": str(f)}
        if p is None:
            try:
                tc = float(soft["level"])
            except ValueError:
                known = shipped_levels(scene) or shipped_levels()
                raise SoftError(f"[soft] level = {soft['level']!r}: not a shipped level for "
                                f"c = {c}, c_w = {cw}, c_b = {cb} (levels in {potentials_dir()}: "
                                f"{', '.join(known) or 'none'}); a level is a contact time like "
                                f"1e-3")
            source = "computed (no shipped file for these restitution values)"
    else:
        tc = soft["tc"]
    if p is None:
        kn_pp, g_pp = spring_dashpot(c, tc, 0.5)
        kn_w, _ = spring_dashpot(cw, tc, 1.0)
        kn_b, _ = spring_dashpot(cb, tc, 1.0)
        p = {"tc": tc, "dt": soft["dt_fraction"] * tc, "kn_pp": kn_pp, "gamma_pp": g_pp,
             "kn_wall": kn_w, "kn_base": kn_b, "level": soft["level"], "level_file": source}
    tw = soft.get("tc_wall", 0.0) or p["tc"]
    tb = soft.get("tc_base", 0.0) or p["tc"]
    if tw != p["tc"]:
        p["kn_wall"] = spring_dashpot(cw, tw, 1.0)[0]
    if tb != p["tc"]:
        p["kn_base"] = spring_dashpot(cb, tb, 1.0)[0]
    p["tc_wall"], p["tc_base"] = tw, tb
    p["dt"] = soft["dt_fraction"] * min(p["tc"], tw, tb)
    return p


# ------------------------------------------------------------------------------------------
# rough and polydisperse beds
# ------------------------------------------------------------------------------------------
INERTIA = 0.4       # LAMMPS' fix nve/sphere integrates solid spheres, I = 0.4 m r^2


def _rough(mu: float, beta0: float) -> bool:
    return mu > 0.0 and beta0 > -1.0


def species_list(scene: dict) -> list[dict]:
    """The scene's species, one LAMMPS atom type each (type = index + 1); without [[species]]
    one species of d = m = 1 (name None)."""
    sp = scene.get("species") or []
    if not sp:
        return [{"name": None, "count": scene["system"]["particles"], "diameter": 1.0,
                 "mass": 1.0}]
    return [dict(e) for e in sp]


def needs_extended_model(scene: dict) -> bool:
    """Friction anywhere or [[species]]: the soft engine's rough and polydisperse input (else
    the smooth one-type input of gran/hooke and fix nve)."""
    from . import scene as sc
    return sc.is_rough(scene) or bool(scene.get("species")) or bool(scene.get("species_pair"))


def pair_table(scene: dict, tc: float) -> list[dict]:
    """Per pair of species (types i <= j): restitution c, friction mu, tangential restitution
    beta0 ([[species_pair]] over [particle]), m_eff = m_i m_j / (m_i + m_j), and the contact
    parameters: the normal (k_n, gamma_n) for the contact time tc with that pair's m_eff (the
    contact time and restitution are what is held fixed from pair to pair: k_n grows with m_eff;
    gamma_n, a rate, does not depend on it) and, for a rough pair, the tangential (k_t, gamma_t)
    of granvib.physics.tangential_spring_dashpot for the same tc and m_eff."""
    sp = species_list(scene)
    p = scene["particle"]
    over = {}
    for e in scene.get("species_pair") or []:
        over[frozenset((e["a"], e["b"]))] = e
    out = []
    for i, a in enumerate(sp):
        for j in range(i, len(sp)):
            b = sp[j]
            e = over.get(frozenset((a["name"], b["name"])), {})
            c = e.get("restitution")
            mu = e.get("friction")
            b0 = e.get("tangential_restitution")
            c = p["restitution"] if c is None else c
            mu = p["friction"] if mu is None else mu
            b0 = p["tangential_restitution"] if b0 is None else b0
            where = (f"[[species_pair]] {a['name']}, {b['name']}" if e else "particle")
            meff = a["mass"] * b["mass"] / (a["mass"] + b["mass"])
            kn, gn = spring_dashpot(c, tc, meff, f"{where} restitution")
            row = {"i": i + 1, "j": j + 1, "c": c, "mu": mu, "beta0": b0, "meff": meff,
                   "kn": kn, "gamma_n": gn, "kt": 0.0, "gamma_t": 0.0, "rough": _rough(mu, b0),
                   "where": where}
            if row["rough"]:
                row["kt"], row["gamma_t"] = physics.tangential_spring_dashpot(b0, tc, meff,
                                                                              INERTIA)
            out.append(row)
    return out


def boundary_tangential(scene: dict, what: str, tc: float) -> dict | None:
    """The wall's or the base's tangential spring-dashpot (k_t, gamma_t, mu) for the reference
    sphere (m_eff = m = 1, contact time tc), or None when that contact is smooth. The fixes take
    one k_t and gamma_t for every atom (force -(k_t xi + m gamma_t u), as gran/hooke/history): a
    species of mass m then has the normal and tangential periods both scaled by sqrt(m), so
    their ratio, and with it the sticking restitution of an undamped (beta0 <= 0) contact, is
    the same for every species; a damped one (beta0 > 0) gives beta0^sqrt(m)."""
    sec = scene[what]
    mu, b0 = sec["friction"], sec["tangential_restitution"]
    if not _rough(mu, b0):
        return None
    kt, gt = physics.tangential_spring_dashpot(b0, tc, 1.0, INERTIA)
    return {"kt": kt, "gamma_t": gt, "mu": mu, "beta0": b0}


def check_extended(scene: dict) -> None:
    """Refuse what the soft engine cannot model in a rough or polydisperse bed."""
    from . import scene as sc
    q = scene["particle"]["inertia"]
    if sc.is_rough(scene) and abs(q - INERTIA) > 1e-12:
        raise SoftError(f"particle.inertia = {q:g}: the soft engine integrates solid spheres "
                        f"(LAMMPS' fix nve/sphere: I = {INERTIA} m r^2) and cannot give a rough "
                        f"bed another moment of inertia; use particle.inertia = {INERTIA} (or the "
                        "hard engine)")
