"""Run directories: summary.json and the profile CSVs, as the output contract
(output_contract.toml, read by granvib.contract) describes them for both engines:
  summary.json       engine, contract, scene, the window, P_b, D_pp, D_pp_par, D_pp_perp, D_pw
                     (each with its _err), delta_Phi, delta_K_par, delta_K_perp, beta, beta_wall
                     (with errors), balance, base_force_mean/err/expected, T, T_err, steady,
                     counts, performance, and each engine's extras
  profiles_rz.csv    r,z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp and their _err columns (a cylinder;
                     profiles_xz.csv with x in a periodic box); bin centres; '#' comments
  profiles_z.csv     z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp and their _err columns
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
    """{'dir', 'summary', 'z' (profiles_z or None), 'rz' (profiles_rz or None), 'xz'
    (profiles_xz, a periodic box's map, or None)}"""
    run_dir = Path(run_dir)
    out = {"dir": run_dir, "summary": read_summary(run_dir), "z": None, "rz": None, "xz": None}
    for key, name in (("z", "profiles_z.csv"), ("rz", "profiles_rz.csv"),
                      ("xz", "profiles_xz.csv")):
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


def merge(dirs, out: str | Path) -> dict:
    """Combine independent runs of one scene (e.g. different seeds) into one run folder: rates
    averaged, beta = -sum D_pp_perp / sum D_pp_par with its error from the spread over the runs
    (standard error of the mean; for one run its own beta_err), profiles averaged with *_err
    columns = standard error over the runs."""
    import warnings
    warnings.filterwarnings("ignore", message="Mean of empty slice")
    warnings.filterwarnings("ignore", message="Degrees of freedom")
    runs = [load_run(d) for d in dirs]
    if not runs:
        raise ValueError("merge: no run folders")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    S = [r["summary"] for r in runs]
    K = len(S)
    m = dict(S[0])
    for k in ("P_b", "D_pp", "D_pp_par", "D_pp_perp", "D_pw", "base_force_mean"):
        vals = [num(s.get(k)) for s in S]
        m[k] = float(np.mean(vals)) if all(math.isfinite(v) for v in vals) else None
    betas = np.array([num(s.get("beta")) for s in S])
    bw = np.array([num(s.get("beta_wall")) for s in S])
    m["beta"] = -m["D_pp_perp"] / m["D_pp_par"] if m["D_pp_par"] else math.nan
    m["beta_wall"] = -m["D_pw"] / m["P_b"] if m["P_b"] else math.nan
    if K > 1:
        m["beta_err"] = float(betas.std(ddof=1) / math.sqrt(K))
        m["beta_wall_err"] = float(bw.std(ddof=1) / math.sqrt(K))
    m["time"] = float(sum(num(s.get("time"), 0) for s in S))
    m["T"] = {a: float(np.mean([num((s.get("T") or {}).get(a)) for s in S])) for a in "xyz"}
    m["merged_from"] = [str(Path(d)) for d in dirs]
    m["beta_runs"] = betas.tolist()
    perf = {"wall_seconds": float(sum(num((s.get("performance") or {}).get("wall_seconds"), 0)
                                      for s in S)), "runs": K}
    m["performance"] = perf
    write_json_atomic(out / "summary.json", m)
    for key, name, cols in (("z", "profiles_z.csv", Z_COLUMNS),
                            ("rz", "profiles_rz.csv", RZ_COLUMNS),
                            ("xz", "profiles_xz.csv", ["x"] + RZ_COLUMNS[1:])):
        ps = [r[key] for r in runs if r[key] is not None]
        if len(ps) != K or any(len(p["z"]) != len(ps[0]["z"]) for p in ps):
            continue
        merged = {}
        for c in cols:
            stack = np.array([p[c] for p in ps])
            merged[c] = np.nanmean(stack, axis=0) if K > 1 else stack[0]
        if K > 1:
            for c in PROFILE_QUANTITIES:
                stack = np.array([p[c] for p in ps])
                merged[c + "_err"] = np.nanstd(stack, axis=0, ddof=1) / math.sqrt(K)
        write_profile(out / name, merged,
                      [f"mean of {K} runs: " + ", ".join(str(Path(d).name) for d in dirs),
                       "*_err: standard error of the mean over the runs"])
    return m
