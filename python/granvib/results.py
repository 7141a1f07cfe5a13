"""Run directories: summary.json and the profile CSVs (the output contract of issue 3).

Both engines write, into a run directory DIR:
  summary.json       engine, scene, time, counts, P_b, D_pp, D_pp_par, D_pp_perp, D_pw,
                     delta_Phi, delta_K_par, delta_K_perp, beta, beta_err, beta_wall,
                     balance {par_residual, perp_residual}, base_force_mean, T {x, y, z},
                     performance {wall_seconds, ...}
  profiles_rz.csv    r,z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp  (bin centres; '#' comments)
  profiles_z.csv     z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp    (D reduced: 2 pi Int D(r,z) r dr)
Optional trailing columns NAME_err hold statistical errors (block averages) where known.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

RZ_COLUMNS = ["r", "z", "eta", "T_x", "T_y", "T_z", "D_pp_par", "D_pp_perp"]
Z_COLUMNS = ["z", "eta", "T_x", "T_y", "T_z", "D_pp_par", "D_pp_perp"]
PROFILE_QUANTITIES = ["eta", "T_x", "T_y", "T_z", "D_pp_par", "D_pp_perp"]

UNITS = {
    "eta": "-", "T_x": "m g d", "T_y": "m g d", "T_z": "m g d",
    "D_pp_par(r,z)": "m g d / (sqrt(d/g) d^3)", "D_pp_par(z)": "m g d / (sqrt(d/g) d)",
}


def read_summary(run_dir: str | Path) -> dict:
    path = Path(run_dir) / "summary.json"
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no summary.json (the run did not finish?)") from None


def write_json_atomic(path: str | Path, data: dict) -> None:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2, default=_json_default)
        f.write("\n")
    os.replace(tmp, path)


def _json_default(o):
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def read_profile(path: str | Path) -> dict[str, np.ndarray]:
    """A profile CSV as {column: array}; lines starting with # are comments; the header is the
    first non-comment line."""
    path = Path(path)
    header = None
    rows = []
    with open(path) as f:
        for line in f:
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            if header is None:
                header = [h.strip() for h in s.split(",")]
                continue
            rows.append([_num(x) for x in s.split(",")])
    if header is None:
        raise ValueError(f"{path}: no header line")
    arr = np.array(rows, dtype=float).reshape(-1, len(header))
    return {h: arr[:, i] for i, h in enumerate(header)}


def _num(x: str) -> float:
    x = x.strip()
    try:
        return float(x)
    except ValueError:
        return math.nan


def write_profile(path: str | Path, columns: dict[str, np.ndarray], comments: list[str]) -> None:
    path = Path(path)
    names = list(columns)
    n = len(next(iter(columns.values()))) if columns else 0
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        for c in comments:
            f.write(f"# {c}\n")
        f.write(",".join(names) + "\n")
        for i in range(n):
            f.write(",".join(f"{columns[k][i]:.10g}" for k in names) + "\n")
    os.replace(tmp, path)


def load_run(run_dir: str | Path) -> dict:
    """{'dir', 'summary', 'z' (profiles_z or None), 'rz' (profiles_rz or None)}"""
    run_dir = Path(run_dir)
    out = {"dir": run_dir, "summary": read_summary(run_dir), "z": None, "rz": None}
    for key, name in (("z", "profiles_z.csv"), ("rz", "profiles_rz.csv")):
        p = run_dir / name
        if p.exists():
            try:
                out[key] = read_profile(p)
            except ValueError:
                out[key] = None
    return out


def label(run: dict) -> str:
    s = run["summary"]
    return f"{run['dir'].name} ({s.get('engine', '?')})"


def num(x, default=math.nan) -> float:
    try:
        return float(x) if x is not None else default
    except (TypeError, ValueError):
        return default
