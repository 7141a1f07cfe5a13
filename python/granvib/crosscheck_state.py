"""`granvib crosscheck`: the hard engine's initial state from the soft state at the window's start.

Coordinates: x, y from the wall's axis (fix granvib/wall center; a periodic box: as they are),
z from the base's mean height z0. Soft spheres overlap a little; hard spheres must not. The
overlaps are resolved minimally: every overlapping pair is pushed apart along its line of centres,
each sphere by half the deficit (plus 1e-9), a sphere beyond the wall contact r = R - 1/2 is moved
radially onto it, one below the base contact z = 1/2 (the hard base is at its mean height at t = 0,
moving up) onto it; repeated until nothing overlaps (at most 10000 sweeps). Velocities are kept.
The report gives how far the atoms moved (largest and rms displacement) and the sweeps.

The state is written as the LAMMPS data file granvib-edmd --from-data reads (its
--initial-data format: `Atoms # sphere` id type diameter density x y z, `Velocities`).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .crosscheck_script import Refusal

MARGIN = 1e-9
DENSITY = 6.0 / math.pi


def species_of(d: dict) -> list[dict]:
    """The atom types of the state as the hard engine's species: one per type present, each of
    one diameter and one mass (else refused); the first species the one of d = m = 1 (the hard
    engine's units; refused when no type has it). [{'type', 'name', 'count', 'diameter',
    'mass'}], in the hard engine's order (type order, the unit species moved first)."""
    types = d["type"].astype(int)
    diam, mass = 2.0 * d["radius"], d["mass"]
    out = []
    for t in sorted(set(types.tolist())):
        sel = types == t
        dt, mt = diam[sel], mass[sel]
        if np.ptp(dt) > 1e-12 * dt.max() or np.ptp(mt) > 1e-12 * mt.max():
            raise Refusal(f"atom type {t}: {int(sel.sum())} atoms with diameters "
                          f"{dt.min():.6g} ... {dt.max():.6g} and masses {mt.min():.6g} ... "
                          f"{mt.max():.6g}: the hard engine's species are the atom types, each "
                          "of one diameter and one mass (give each size its own type)")
        out.append({"type": t, "name": f"type{t}", "count": int(sel.sum()),
                    "diameter": float(dt[0]), "mass": float(mt[0])})
    unit = [k for k, sp in enumerate(out)
            if abs(sp["diameter"] - 1.0) <= 1e-9 and abs(sp["mass"] - 1.0) <= 1e-9]
    if not unit:
        raise Refusal("atom types " + ", ".join(
            f"{sp['type']} (d = {sp['diameter']:.12g}, m = {sp['mass']:.12g})" for sp in out)
            + ": the hard engine's units are d = m = 1 of its first species; no atom type has "
            "them (set one type's diameter 1 and density 6/pi)")
    out.insert(0, out.pop(unit[0]))
    for sp in out:       # the hard engine's d and m: exactly 1 for the unit species
        if sp is out[0]:
            sp["diameter"] = sp["mass"] = 1.0
    return out


def check_particles(d: dict, start: dict, spec: dict) -> list[dict]:
    """The species (species_of), and every atom in the ledger's, base's, wall's and
    integrator's groups (the hard engine's particles)."""
    n = len(d["id"])
    species = species_of(d)
    for key, group in spec["groups"].items():
        if group is None:
            continue
        cnt = start.get(f"n_{key}")
        if cnt is not None and int(cnt) != n:
            raise Refusal(f"group {group} of the {key} fix holds {int(cnt)} of the {n} atoms: "
                          "atoms outside the GRANVIB groups (the hard engine moves every "
                          "particle under gravity, the base and the wall)")
    return species


def radii_of(d: dict, species: list[dict]) -> np.ndarray:
    """Each atom's radius as the hard engine has it (its species')."""
    r = {sp["type"]: 0.5 * sp["diameter"] for sp in species}
    return np.array([r[int(t)] for t in d["type"]])


def hard_coordinates(d: dict, spec: dict) -> np.ndarray:
    pos = np.stack([d["x"], d["y"], d["z"]], axis=1).copy()
    if spec["wall"]:
        cx, cy = spec["wall"]["center"]
        pos[:, 0] -= cx
        pos[:, 1] -= cy
    pos[:, 2] -= spec["base"]["z0"]
    return pos


def _pairs(pos: np.ndarray, box: tuple | None, cut: float = 1.0):
    """Pairs (i, j, displacement j - i) with |d| < cut (periodic box (lx, ly, x0, y0): minimum
    image in x and y)."""
    try:
        from scipy.spatial import cKDTree
    except ImportError:         # pragma: no cover (python3-scipy is a project dependency here)
        cKDTree = None
    if box is not None:
        lx, ly, x0, y0 = box
        p = pos.copy()
        p[:, 0] = (p[:, 0] - x0) % lx
        p[:, 1] = (p[:, 1] - y0) % ly
        zspan = p[:, 2].max() - p[:, 2].min() + 10.0
        p[:, 2] -= p[:, 2].min()
        if cKDTree is not None:
            t = cKDTree(p, boxsize=[lx, ly, zspan])
            ij = t.query_pairs(cut, output_type="ndarray")
        else:
            ij = _brute(p, cut, (lx, ly))
        dd = p[ij[:, 1]] - p[ij[:, 0]]
        dd[:, 0] -= lx * np.round(dd[:, 0] / lx)
        dd[:, 1] -= ly * np.round(dd[:, 1] / ly)
        return ij, dd
    if cKDTree is not None:
        ij = cKDTree(pos).query_pairs(cut, output_type="ndarray")
    else:
        ij = _brute(pos, cut, None)
    return ij, pos[ij[:, 1]] - pos[ij[:, 0]]


def _brute(p, cut, per):
    out = []
    for i in range(len(p) - 1):
        d = p[i + 1:] - p[i]
        if per:
            d[:, 0] -= per[0] * np.round(d[:, 0] / per[0])
            d[:, 1] -= per[1] * np.round(d[:, 1] / per[1])
        j = np.nonzero(np.einsum("ij,ij->i", d, d) < cut * cut)[0]
        out += [(i, i + 1 + k) for k in j]
    return np.array(out, dtype=int).reshape(-1, 2)


def _contacts(p: np.ndarray, box: tuple | None, rad: np.ndarray | None):
    """Pairs closer than r_i + r_j: (ij, displacement, distance, contact distance)."""
    cut = 1.0 if rad is None else 2.0 * float(rad.max())
    ij, dd = _pairs(p, box, cut)
    dist = np.linalg.norm(dd, axis=1) if len(ij) else np.zeros(0)
    rs = np.ones(len(ij)) if rad is None else rad[ij[:, 0]] + rad[ij[:, 1]]
    keep = dist < rs
    return ij[keep], dd[keep], dist[keep], rs[keep]


def overlaps(pos: np.ndarray, spec: dict, box: tuple | None, rad: np.ndarray | None = None,
             zb0: float = 0.0) -> dict:
    """The largest pair, wall and base overlaps of a state (hard coordinates; rad: each atom's
    radius, None: 1/2; zb0: the base's height at the window's start)."""
    ij, dd, dist, rs = _contacts(pos, box, rad)
    r_i = np.full(len(pos), 0.5) if rad is None else rad
    out = {"pairs": int(len(ij)), "pair_max": float((rs - dist).max()) if len(ij) else 0.0}
    if spec["wall"]:
        r = np.hypot(pos[:, 0], pos[:, 1])
        w = r - (spec["wall"]["radius"] - r_i)
        out["wall"] = int((w > 0).sum())
        out["wall_max"] = float(max(0.0, w.max()))
    b = zb0 + r_i - pos[:, 2]
    out["base"] = int((b > 0).sum())
    out["base_max"] = float(max(0.0, b.max()))
    return out


def resolve(pos: np.ndarray, spec: dict, box: tuple | None, max_sweeps: int = 10000,
            rad: np.ndarray | None = None, zb0: float = 0.0) -> dict:
    """Push overlapping pairs apart and atoms off the wall and the base (module doc; rad: each
    atom's radius, None: 1/2; zb0: the base's height at t = 0); returns the new positions and
    the displacement statistics."""
    p = pos.copy()
    R = spec["wall"]["radius"] if spec["wall"] else None
    r_i = np.full(len(p), 0.5) if rad is None else rad
    sweeps = 0
    for sweeps in range(1, max_sweeps + 1):
        moved = False
        ij, dd, dist, rs = _contacts(p, box, rad)
        if len(ij):
            bad = dist < rs + MARGIN * 0.5
            if bad.any():
                moved = True
                i, j = ij[bad, 0], ij[bad, 1]
                n = dd[bad] / dist[bad, None]
                push = 0.5 * (rs[bad] + MARGIN - dist[bad])[:, None] * n
                np.add.at(p, i, -push)
                np.add.at(p, j, push)
        if R is not None:
            r = np.hypot(p[:, 0], p[:, 1])
            out = r > R - r_i
            if out.any():
                moved = True
                s = (R - r_i[out] - MARGIN) / r[out]
                p[out, 0] *= s
                p[out, 1] *= s
        low = p[:, 2] < zb0 + r_i
        if low.any():
            moved = True
            p[low, 2] = zb0 + r_i[low] + MARGIN
        if not moved:
            break
    else:
        raise Refusal(f"the soft state's overlaps were not resolved in {max_sweeps} sweeps "
                      "(a bed compressed far beyond contact)")
    disp = np.linalg.norm(p - pos, axis=1)
    if box is not None:
        lx, ly, x0, y0 = box
        p[:, 0] = x0 + (p[:, 0] - x0) % lx
        p[:, 1] = y0 + (p[:, 1] - y0) % ly
    return {"positions": p, "sweeps": sweeps, "moved_max": float(disp.max()),
            "moved_rms": float(np.sqrt(np.mean(disp ** 2))),
            "moved_atoms": int((disp > 0).sum())}


def write_data(path: Path, pos: np.ndarray, vel: np.ndarray, box: dict, title: str,
               types: np.ndarray | None = None, species: list[dict] | None = None,
               spins: np.ndarray | None = None) -> None:
    """The data file granvib-edmd --from-data reads (ids 1..N in order): each atom's hard
    species number (types: the atoms' LAMMPS types, species: species_of's list; None: type 1,
    d = m = 1) with its diameter and density, and its spin (None: 0)."""
    g = repr
    species = species or [{"type": 1, "diameter": 1.0, "mass": 1.0}]
    kind = {sp["type"]: k for k, sp in enumerate(species)}
    L = [f"GRANVIB crosscheck: {title}, t = 0, z from the mean base height", "",
         f"{len(pos)} atoms", f"{len(species)} atom types", ""]
    for a in "xyz":
        lo, hi = box[a]
        L.append(f"{g(float(lo))} {g(float(hi))} {a}lo {a}hi")
    L += ["", "Atoms # sphere", ""]
    cols = []        # each species' diameter and density (unit spheres: 1 and 6/pi)
    for sp in species:
        d, m = float(sp["diameter"]), float(sp["mass"])
        rho = DENSITY if d == 1.0 and m == 1.0 else m / (math.pi / 6.0 * d ** 3)
        cols.append(("1" if d == 1.0 else g(d)) + " " + g(rho))
    for i, (x, y, z) in enumerate(pos):
        k = 0 if types is None else kind[int(types[i])]
        L.append(f"{i + 1} {k + 1} {cols[k]} {g(float(x))} {g(float(y))} {g(float(z))}")
    L += ["", "Velocities", ""]
    for i, (x, y, z) in enumerate(vel):
        w = "0 0 0" if spins is None else " ".join(g(float(c)) for c in spins[i])
        L.append(f"{i + 1} {g(float(x))} {g(float(y))} {g(float(z))} {w}")
    path.write_text("\n".join(L) + "\n")


def read_data(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ids, positions, velocities) of a data file of this format, by id."""
    atoms, vels, sec = {}, {}, None
    for line in Path(path).read_text().splitlines()[1:]:
        t = line.split("#")[0].split()
        if not t:
            continue
        if t[0] in ("Atoms", "Velocities", "Masses"):
            sec = t[0]
            continue
        if sec == "Atoms" and len(t) >= 7:
            atoms[int(t[0])] = [float(x) for x in t[4:7]]
        elif sec == "Velocities" and len(t) >= 4:
            vels[int(t[0])] = [float(x) for x in t[1:4]]
    ids = np.array(sorted(atoms))
    return ids, np.array([atoms[i] for i in ids]), np.array([vels[i] for i in ids])
