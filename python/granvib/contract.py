"""The output contract (output_contract.toml, next to this file): what both engines write into a
run folder. This module reads it and applies it:

    bins(scene)            the lateral and vertical bins of the profiles (edges, centres, volumes)
    block_ratio(x, y)      the one error estimator: a ratio of window sums and its block error
    steadiness(summary)    the steadiness verdict (summary.steady) with the contract's thresholds
    check_run(run_dir)     every way a run folder departs from the contract, as a list of strings
    ledger_columns()       fix granvib/ledger's global vector, named as in the summary, read from
                           the enum in src/GRANVIB/fix_granvib_ledger.h

`granvib check DIR` prints check_run's findings.
"""
from __future__ import annotations

import functools
import json
import math
import re
from pathlib import Path

import numpy as np

from .scene import read_toml

CONTRACT_FILE = Path(__file__).with_name("output_contract.toml")


class ContractError(ValueError):
    """The contract file or the ledger header cannot be read as expected."""


@functools.lru_cache(maxsize=4)
def read(path: str | Path = CONTRACT_FILE) -> dict:
    """The contract file as a dict."""
    return read_toml(Path(path), "contract", ContractError)


def version() -> int:
    return int(read()["contract"]["version"])


# ------------------------------------------------------------------------------------------
# the ledger's global vector
# ------------------------------------------------------------------------------------------
# fix granvib/ledger's enum names -> the names the summary and the soft engine use
LEDGER_NAMES = {
    "TIME": "time", "EBASE": "E_b", "EWALL": "E_pw", "EPP_PAR": "E_pp_par",
    "EPP_PERP": "E_pp_perp", "DPHI": "delta_Phi", "DK_PAR": "delta_K_par",
    "DK_PERP": "delta_K_perp", "DELASTIC": "delta_U_elastic", "RES_PAR": "par_residual",
    "RES_PERP": "perp_residual", "BETA": "beta", "BETA_WALL": "beta_wall",
    "DK_ROT": "delta_K_rot", "EPP_ROT": "E_pp_rot", "RES_ROT": "rot_residual",
    # the base's and the wall's work split by channel (a rough base or wall: the base's par
    # part is EBASE - EBASE_PERP - EBASE_ROT, the wall's perp part EWALL - EWALL_PAR - EWALL_ROT)
    "EBASE_PERP": "E_b_perp", "EBASE_ROT": "E_b_rot", "EWALL_PAR": "E_pw_par",
    "EWALL_ROT": "E_pw_rot",
}


def ledger_header() -> Path:
    from . import repo_root
    return repo_root() / "src" / "GRANVIB" / "fix_granvib_ledger.h"


def ledger_enum(header: str | Path | None = None) -> list[str]:
    """The names of the first `enum { ... NVALUES }` in fix_granvib_ledger.h (the global vector's
    order), without NVALUES."""
    path = Path(header) if header is not None else ledger_header()
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ContractError(f"{path}: no such file (the ledger's definition)") from None
    text = re.sub(r"//[^\n]*|/\*.*?\*/", " ", text, flags=re.S)
    for m in re.finditer(r"enum\s*(?:\w+\s*)?\{([^}]*)\}", text):
        names = [n.split("=")[0].strip() for n in m.group(1).split(",") if n.strip()]
        if names and names[-1] == "NVALUES":
            return names[:-1]
    raise ContractError(f"{path}: no `enum {{ ..., NVALUES }}` (the ledger's global vector)")


def ledger_columns(header: str | Path | None = None) -> list[str]:
    """The ledger's global vector (1-based in LAMMPS: f_ledger[k] is element k - 1), named."""
    names = ledger_enum(header)
    known = LEDGER_NAMES
    missing = [n for n in names if n not in known]
    if missing:
        raise ContractError(f"{header or ledger_header()}: ledger value(s) {', '.join(missing)} "
                            "have no summary name in granvib.contract.LEDGER_NAMES")
    return [known[n] for n in names]


# ------------------------------------------------------------------------------------------
# the estimator
# ------------------------------------------------------------------------------------------
def block_ratio(x, y, axis: int = 0):
    """q = sum x / sum y over blocks (along `axis`) and its delta-method standard error
        q_err = sqrt(sum_k (x_k - q y_k)^2 / (B (B - 1))) / |Y / B|,
    NaN when B < 2 or Y = 0; q_err alone is NaN when fewer than two blocks have y_k != 0.
    Scalars for 1-d input, arrays (blocks axis removed) otherwise."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if 0 < y.ndim < x.ndim and axis == 0:     # one y per block for every x column
        y = y.reshape(y.shape + (1,) * (x.ndim - y.ndim))
    x, y = np.broadcast_arrays(x, y)
    B = x.shape[axis] if x.ndim else 0
    X, Y = x.sum(axis=axis), y.sum(axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.where(Y != 0, X / np.where(Y != 0, Y, 1.0), np.nan)
        if B >= 2:
            qb = np.expand_dims(q, axis)
            s = np.sum((x - qb * y) ** 2, axis=axis) / (B * (B - 1))
            seen = np.sum(y != 0, axis=axis)
            err = np.where((Y != 0) & (seen >= 2),
                           np.sqrt(s) / np.abs(np.where(Y != 0, Y, 1.0) / B), np.nan)
        else:
            err = np.full_like(q, np.nan)
    if np.ndim(q) == 0:
        return float(q), float(err)
    return q, err


# ------------------------------------------------------------------------------------------
# bins
# ------------------------------------------------------------------------------------------
def _count(length: float, width: float) -> int:
    return max(1, math.ceil(length / width - 1e-12))


def geometry(scene: dict) -> str:
    return (scene.get("system") or {}).get("geometry", "cylinder") or "cylinder"


def bins(scene: dict) -> dict:
    """The profiles' bins by the contract's rule, from a (resolved) scene:
    lateral: r in a cylinder (width dr from the axis, the last bin truncated at R), x in a
    periodic box (width dr from the box's low edge, the last truncated at box_x); vertical:
    width dz from the mean base height, ceil(zmax / dz) bins, all full width.
    Keys: geometry, lateral ("r" or "x"), L, dr, nr, r_edges, r_centres, dz, nz, z_edges,
    z_centres, area (nr: the lateral bins' cross sections), volume (nr: area * dz),
    slab (the whole cross section * dz: the z profile's volume)."""
    geo = geometry(scene)
    b = scene["bins"]
    dr, dz, zmax = float(b["dr"]), float(b["dz"]), float(b["zmax"])
    if geo == "periodic":
        L, Ly = float(scene["system"]["box_x"]), float(scene["system"]["box_y"])
    elif geo == "cylinder":
        L, Ly = float(scene["system"]["radius"]), None
    else:
        raise ContractError(f"system.geometry = {geo!r}: not cylinder or periodic")
    nr = _count(L, dr)
    r_edges = np.minimum(np.arange(nr + 1) * dr, L)
    r_edges[-1] = L
    nz = _count(zmax, dz)
    z_edges = np.arange(nz + 1) * dz
    if geo == "periodic":
        area = np.diff(r_edges) * Ly
        cross = L * Ly
    else:
        area = math.pi * np.diff(r_edges ** 2)
        cross = math.pi * L * L
    return {"geometry": geo, "lateral": "x" if geo == "periodic" else "r", "L": L, "dr": dr,
            "nr": nr, "r_edges": r_edges, "r_centres": 0.5 * (r_edges[:-1] + r_edges[1:]),
            "dz": dz, "nz": nz, "z_edges": z_edges, "z_centres": (np.arange(nz) + 0.5) * dz,
            "zmax": zmax, "area": area, "volume": area * dz, "slab": cross * dz}


def profile_files(scene: dict) -> dict[str, dict]:
    """{'map': {file, columns}, 'z': {file, columns}} for the scene's geometry."""
    p = read()["profiles"]
    return {"map": p["xz" if geometry(scene) == "periodic" else "rz"], "z": p["z"]}


# ------------------------------------------------------------------------------------------
# steadiness
# ------------------------------------------------------------------------------------------
def _num(v) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def smooth_boundaries(scene: dict) -> bool:
    """The wall and the base are smooth (friction 0 or tangential restitution -1)."""
    for sec in ("wall", "base"):
        x = scene.get(sec) or {}
        if (x.get("friction") or 0.0) > 0.0 and (x.get("tangential_restitution", -1.0)
                                                 or -1.0) > -1.0:
            return False
    return True


def steadiness(summary: dict) -> dict:
    """summary.steady by the contract's [steadiness]: energy_drift, beta_gap (cylinder only),
    force_gap, each null when its inputs are; "unsteady" with one reason per measure beyond its
    threshold, else "steady"."""
    th = read()["steadiness"]
    s = summary
    reasons = []
    drift = None
    parts = [_num(s.get(k)) for k in ("delta_Phi", "delta_K_par", "delta_K_perp")]
    if s.get("delta_K_rot") is not None:          # the spin's stored energy (rough spheres)
        parts.append(_num(s.get("delta_K_rot")))
    Pb, t = _num(s.get("P_b")), _num(s.get("time"))
    if None not in parts and Pb and t:
        drift = sum(parts) / (Pb * t)
        if abs(drift) > th["energy_drift_max"]:
            reasons.append(f"energy_drift = {drift:.3g}: the stored energy changed by "
                           f"{abs(drift):.1%} of the base's input (more than "
                           f"{th['energy_drift_max']:.0%})")
    gap = None
    # beta = beta_wall in a steady state only when the wall and the base are smooth: with
    # friction there they also exchange z, x-y and spin energy, and beta and beta_wall differ
    # by construction (beta_gap is then null)
    if geometry(s.get("scene") or {}) != "periodic" and smooth_boundaries(s.get("scene") or {}):
        b, bw = _num(s.get("beta")), _num(s.get("beta_wall"))
        be, bwe = _num(s.get("beta_err")), _num(s.get("beta_wall_err"))
        if b is not None and bw is not None:
            err = math.sqrt((be or 0.0) ** 2 + (bwe or 0.0) ** 2)
            scale = max(err, 0.01 * abs(b))
            if scale > 0:
                gap = (b - bw) / scale
                if abs(gap) > th["beta_gap_max"]:
                    reasons.append(f"beta_gap = {gap:.3g}: beta = {b:.4g} and beta_wall = "
                                   f"{bw:.4g} differ by more than {th['beta_gap_max']:g} of "
                                   "their combined error")
    fgap = None
    F, Fe = _num(s.get("base_force_mean")), _num(s.get("base_force_expected"))
    if F is not None and Fe:
        fgap = F / Fe - 1.0
        if abs(fgap) > th["force_gap_max"]:
            reasons.append(f"force_gap = {fgap:.3g}: the mean base force is {F:.5g}, N m g = "
                           f"{Fe:.5g} (more than {th['force_gap_max']:.0%} apart)")
    return {"verdict": "unsteady" if reasons else "steady", "energy_drift": drift,
            "beta_gap": gap, "force_gap": fgap, "reasons": reasons}


# ------------------------------------------------------------------------------------------
# checking a run folder
# ------------------------------------------------------------------------------------------
def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    header, rows = None, []
    for line in path.read_text().splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        if header is None:
            header = [h.strip() for h in s.split(",")]
            continue
        vals = []
        for x in s.split(","):
            try:
                vals.append(float(x))
            except ValueError:
                vals.append(math.nan)
        rows.append(vals)
    if header is None:
        return [], np.zeros((0, 0))
    if any(len(r) != len(header) for r in rows):
        raise ValueError("rows with a different number of fields than the header")
    return header, np.array(rows, dtype=float).reshape(-1, len(header))


def _close(a, b) -> bool:
    return np.allclose(a, b, rtol=1e-8, atol=1e-9)


def _fmt_list(v) -> str:
    return ", ".join(f"{x:.6g}" for x in v[:6]) + (" ..." if len(v) > 6 else "")


def check_run(run_dir: str | Path) -> list[str]:
    """Every departure of a run folder from the contract: summary keys and members, the extras
    by engine, the profile files' columns and order, and their bins against bins(scene)."""
    d = Path(run_dir)
    C = read()
    S = C["summary"]
    problems: list[str] = []
    try:
        s = json.loads((d / "summary.json").read_text())
    except FileNotFoundError:
        return [f"{d}/summary.json: missing"]
    except json.JSONDecodeError as e:
        return [f"{d}/summary.json: not valid JSON: {e}"]
    engine = s.get("engine")
    if engine not in S["extras"]:
        problems.append(f"summary.json: engine = {engine!r}: not one of "
                        + ", ".join(S["extras"]))
    if "contract" in s and s["contract"] != C["contract"]["version"]:
        problems.append(f"summary.json: contract = {s['contract']!r}: this contract is version "
                        f"{C['contract']['version']}")
    for k in S["keys"]:
        if k not in s:
            problems.append(f"summary.json: key {k} missing")
    extras = set(S["extras"].get(engine, []))
    for k in s:
        if k not in S["keys"] and k not in extras:
            problems.append(f"summary.json: key {k} is not in the contract (nor an extra of the "
                            f"{engine} engine: {', '.join(sorted(extras)) or 'none'})")
    for obj, members in S.items():
        if obj in ("keys", "extras") or not isinstance(members, list) or obj not in s:
            continue
        v = s[obj]
        if not isinstance(v, dict):
            problems.append(f"summary.json: {obj} is not an object")
            continue
        for m in members:
            if m not in v:
                problems.append(f"summary.json: {obj}.{m} missing")
        for m in v:
            if m not in members:
                problems.append(f"summary.json: {obj}.{m} is not in the contract ({obj}: "
                                f"{', '.join(members)})")
    st = s.get("steady")
    if isinstance(st, dict) and st.get("verdict") not in ("steady", "unsteady"):
        problems.append(f"summary.json: steady.verdict = {st.get('verdict')!r}: not \"steady\" "
                        "or \"unsteady\"")
    elif isinstance(st, dict) and all(k in s for k in ("scene", "time")):
        want = steadiness(s)["verdict"]
        if st.get("verdict") != want:
            problems.append(f"summary.json: steady.verdict = {st.get('verdict')!r}, the "
                            f"contract's thresholds give {want!r}")
    problems += _check_species(d, s, C)
    scene = s.get("scene")
    if not isinstance(scene, dict) or "bins" not in scene or "system" not in scene:
        problems.append("summary.json: scene has no [system] and [bins]: the bins cannot be "
                        "checked")
        return problems
    try:
        bb = bins(scene)
    except (KeyError, TypeError, ContractError) as e:
        problems.append(f"summary.json: scene: the bins cannot be derived ({e})")
        return problems
    maps_expected = not (engine == "soft" and not (scene.get("soft") or {}).get("maps", True))
    files = profile_files(scene)
    other = C["profiles"]["rz" if bb["geometry"] == "periodic" else "xz"]["file"]
    if (d / other).exists():
        problems.append(f"{other}: present in a {bb['geometry']} run (its map is "
                        f"{files['map']['file']})")
    tables = {}
    for kind, spec in files.items():
        path = d / spec["file"]
        if not path.exists():
            if maps_expected:
                problems.append(f"{spec['file']}: missing")
            continue
        try:
            header, arr = _read_csv(path)
        except (OSError, ValueError) as e:
            problems.append(f"{spec['file']}: cannot be read ({e})")
            continue
        if header != spec["columns"]:
            miss = [c for c in spec["columns"] if c not in header]
            extra = [c for c in header if c not in spec["columns"]]
            what = []
            if miss:
                what.append("missing " + ", ".join(miss))
            if extra:
                what.append("not in the contract: " + ", ".join(extra))
            if not what:
                what.append("in another order")
            problems.append(f"{spec['file']}: columns {', '.join(header)}; the contract's are "
                            f"{', '.join(spec['columns'])} ({'; '.join(what)})")
        col = {h: arr[:, i] for i, h in enumerate(header)}
        tables[kind] = col
        if kind == "map":
            lat = bb["lateral"]
            n = bb["nr"] * bb["nz"]
            if len(arr) != n:
                problems.append(f"{spec['file']}: {len(arr)} rows; the bins are {bb['nr']} x "
                                f"{bb['nz']} = {n}")
                continue
            want_l = np.repeat(bb["r_centres"], bb["nz"])
            want_z = np.tile(bb["z_centres"], bb["nr"])
            if lat in col and not _close(col[lat], want_l):
                bad = np.flatnonzero(~np.isclose(col[lat], want_l, rtol=1e-8, atol=1e-9))
                problems.append(f"{spec['file']}: {lat} centres {_fmt_list(col[lat][bad])} (rows "
                                f"{_fmt_list(bad + 1)}); the contract's bins give "
                                f"{_fmt_list(want_l[bad])}")
            if "z" in col and not _close(col["z"], want_z):
                bad = np.flatnonzero(~np.isclose(col["z"], want_z, rtol=1e-8, atol=1e-9))
                problems.append(f"{spec['file']}: z centres {_fmt_list(col['z'][bad])} (rows "
                                f"{_fmt_list(bad + 1)}); the contract's bins give "
                                f"{_fmt_list(want_z[bad])}")
        else:
            if len(arr) != bb["nz"]:
                problems.append(f"{spec['file']}: {len(arr)} rows; the bins are {bb['nz']}")
                continue
            if "z" in col and not _close(col["z"], bb["z_centres"]):
                bad = np.flatnonzero(~np.isclose(col["z"], bb["z_centres"], rtol=1e-8, atol=1e-9))
                problems.append(f"{spec['file']}: z centres {_fmt_list(col['z'][bad])} (rows "
                                f"{_fmt_list(bad + 1)}); the contract's bins give "
                                f"{_fmt_list(bb['z_centres'][bad])}")
    problems += _consistency(tables, bb, files)
    return problems


def _check_species(d: Path, s: dict, C: dict) -> list[str]:
    """summary.species against the summary's scene: one entry per [[species]] (none without),
    each with the contract's species_entry members, its N, diameter and mass the scene's, T and
    T_err with the members of T; with two or more species their z profile files
    (profiles_z.{name}.csv) with the contract's columns and z bins."""
    out = []
    sp = s.get("species")
    scene = s.get("scene") if isinstance(s.get("scene"), dict) else {}
    want = [e.get("name") for e in scene.get("species") or []] if scene else []
    if not isinstance(sp, dict):
        return out if sp is None and "species" not in s else [
            "summary.json: species is not an object"]
    for name in want:
        if name not in sp:
            out.append(f"summary.json: species.{name} missing (a [[species]] of the scene)")
    for name, e in sp.items():
        if name not in want:
            out.append(f"summary.json: species.{name}: not a [[species]] of the scene")
            continue
        if not isinstance(e, dict):
            out.append(f"summary.json: species.{name} is not an object")
            continue
        for m in C["summary"]["species_entry"]:
            if m not in e:
                out.append(f"summary.json: species.{name}.{m} missing")
        for m in e:
            if m not in C["summary"]["species_entry"]:
                out.append(f"summary.json: species.{name}.{m} is not in the contract "
                           f"(species_entry: {', '.join(C['summary']['species_entry'])})")
        ref = next(x for x in scene["species"] if x.get("name") == name)
        for k, key in (("N", "count"), ("diameter", "diameter"), ("mass", "mass")):
            if k in e and ref.get(key) is not None and e[k] != ref[key]:
                out.append(f"summary.json: species.{name}.{k} = {e[k]!r}; the scene's "
                           f"[[species]] {name} has {key} = {ref[key]!r}")
        for t in ("T", "T_err"):
            if isinstance(e.get(t), dict) and set(e[t]) != set(C["summary"][t]):
                out.append(f"summary.json: species.{name}.{t} has members "
                           f"{', '.join(e[t])}; the contract's are {', '.join(C['summary'][t])}")
    if len(want) >= 2 and "bins" in scene:
        spec = C["profiles"]["species"]
        maps = not (s.get("engine") == "soft" and not (scene.get("soft") or {}).get("maps", True))
        nz = bins(scene)["nz"] if maps else None
        for name in want:
            f = d / spec["file"].format(name=name)
            if not f.exists():
                if maps:
                    out.append(f"{f.name}: missing (the z profile of the species {name})")
                continue
            try:
                header, arr = _read_csv(f)
            except (OSError, ValueError) as e:
                out.append(f"{f.name}: cannot be read ({e})")
                continue
            if header != spec["columns"]:
                out.append(f"{f.name}: columns {', '.join(header)}; the contract's are "
                           f"{', '.join(spec['columns'])}")
            if nz is not None and len(arr) != nz:
                out.append(f"{f.name}: {len(arr)} rows; the bins are {nz}")
    return out


def _consistency(tables: dict, bb: dict, files: dict) -> list[str]:
    """The z profile is the map summed over the lateral bins: eta(z) slab = Sum eta V and
    D(z) dz = Sum D V, layer by layer (to the CSV's 10 digits)."""
    m, z = tables.get("map"), tables.get("z")
    if m is None or z is None or len(m.get("z", [])) != bb["nr"] * bb["nz"] \
            or len(z.get("z", [])) != bb["nz"]:
        return []
    out = []
    V = np.repeat(bb["volume"], bb["nz"])
    for q, scale in (("eta", bb["slab"]), ("D_pp_par", bb["dz"]), ("D_pp_perp", bb["dz"])):
        if q not in m or q not in z:
            continue
        summed = np.nansum((m[q] * V).reshape(bb["nr"], bb["nz"]), axis=0)
        prof = np.nan_to_num(z[q]) * scale
        tol = 1e-7 * max(np.nanmax(np.abs(prof)), np.nanmax(np.abs(summed)), 1e-300) + 1e-12
        bad = np.flatnonzero(np.abs(summed - prof) > tol)
        if len(bad):
            k = bad[0]
            out.append(f"{files['z']['file']}: {q}(z) is not the map summed over the lateral bins "
                       f"(z = {bb['z_centres'][k]:.6g}: {prof[k] / scale:.6g}; the map gives "
                       f"{summed[k] / scale:.6g}; {len(bad)} of {bb['nz']} layers)")
    return out


def differences(run_a: str | Path, run_b: str | Path) -> list[str]:
    """What two run folders of one scene do not share: summary keys and members (beyond each
    engine's extras), the scene's values (but the engines' own sections), profile columns, bin
    centres."""
    a, b = Path(run_a), Path(run_b)
    C = read()
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    out = []
    ea = set(C["summary"]["extras"].get(sa.get("engine"), []))
    eb = set(C["summary"]["extras"].get(sb.get("engine"), []))
    ka, kb = set(sa) - ea, set(sb) - eb
    for k in sorted(ka - kb):
        out.append(f"summary key {k}: in {a.name} only")
    for k in sorted(kb - ka):
        out.append(f"summary key {k}: in {b.name} only")
    for k in sorted(ka & kb):
        if k in ("counts", "performance", "scene"):
            continue
        if isinstance(sa[k], dict) and isinstance(sb[k], dict):
            for m in sorted(set(sa[k]) ^ set(sb[k])):
                out.append(f"summary {k}.{m}: in {a.name if m in sa[k] else b.name} only")
    qa, qb = sa.get("scene") or {}, sb.get("scene") or {}
    for sec in sorted((set(qa) | set(qb)) - {"soft", "hard"}):
        xa, xb = qa.get(sec) or {}, qb.get(sec) or {}
        if isinstance(xa, list) or isinstance(xb, list):    # [[species]], [[species_pair]]
            if xa != xb:
                out.append(f"scene [[{sec}]]: {xa!r} in {a.name}, {xb!r} in {b.name}")
            continue
        for k in sorted(set(xa) | set(xb)):
            if xa.get(k, "(none)") != xb.get(k, "(none)"):
                out.append(f"scene {sec}.{k}: {xa.get(k, '(none)')!r} in {a.name}, "
                           f"{xb.get(k, '(none)')!r} in {b.name}")
    names = {C["profiles"][p]["file"] for p in C["profiles"] if p != "species"}
    for e in (qa.get("species") or []):
        names.add(C["profiles"]["species"]["file"].format(name=e["name"]))
    for name in sorted(names):
        pa, pb = a / name, b / name
        if pa.exists() != pb.exists():
            out.append(f"{name}: in {(a if pa.exists() else b).name} only")
            continue
        if not pa.exists():
            continue
        ha, xa = _read_csv(pa)
        hb, xb = _read_csv(pb)
        if ha != hb:
            out.append(f"{name}: columns {', '.join(ha)} against {', '.join(hb)}")
        for c in ("r", "x", "z"):
            if c in ha and c in hb:
                ca, cb = xa[:, ha.index(c)], xb[:, hb.index(c)]
                if len(ca) != len(cb) or not _close(ca, cb):
                    out.append(f"{name}: {c} bins differ ({len(ca)} against {len(cb)} rows)")
    return out
