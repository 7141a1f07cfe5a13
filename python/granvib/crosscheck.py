"""`granvib crosscheck IN.lammps [--var NAME VALUE ...] [--np K] [--out DIR] [--seeds K]`: the
user's own LAMMPS script against the exact hard-sphere engine over the same window from the same
state (doc/granvib-command.md, "Cross-checking your own LAMMPS script").

The jobs, one module each: crosscheck_script (reading the script, the refusals),
crosscheck_capture (the modified copy with the capture lines, the LAMMPS run, its outputs),
crosscheck_state (the hard engine's initial state: overlaps resolved, the data file),
crosscheck_contact (the pair restitution, exact or measured, and the trade-off bias); this
module maps them to a scene, runs the hard engine (granvib-edmd --from-data), summarises the soft
run in the output contract's keys and writes DIR/crosscheck.json and the report.

Errors: both sides' by the contract's block_ratio estimator over the same blocks of whole base
periods of the one window. A hard run from a given state does not depend on its seed; --seeds K
repeats it with [run] seed = 1 .. K and checks that the K results are identical (the seed is
recorded, it perturbs nothing).
"""
from __future__ import annotations

import json
import math
import shlex
import subprocess
import time
from pathlib import Path

import numpy as np

from . import contract
from . import results as res
from . import scene as sc
from .crosscheck_capture import (modified_script, read_dump, read_profile, read_series,
                                 read_start_line, type_count, window_plan)
from .crosscheck_capture import run as run_lammps
from .crosscheck_contact import pair_contact, tradeoff_bias, wall_tangential
from .crosscheck_script import Refusal, analyze, read_script
from .crosscheck_state import (check_particles, hard_coordinates, overlaps, radii_of, resolve,
                               write_data)

SPHERE = math.pi / 6.0
COMPARED = ("beta", "P_b", "D_pp", "D_pp_par", "D_pp_perp", "D_pp_rot", "D_pw", "T.x", "T.z",
            "T.rot", "beta_wall")
AGREE_SIGMA = 3.0
# [hard] tc where the hard engine needs the TC model (a rough wall or base, several sizes):
# short against the bed's times between collisions, long against round-off (--hard-tc)
HARD_TC = 1e-4


# ------------------------------------------------------------------------------------------
# the scene
# ------------------------------------------------------------------------------------------
def scene_for(spec: dict, n: int, c, plan: dict, box: dict | None, species=None,
              phase: float = 0.0, walls: dict | None = None, hard_tc: float | None = None
              ) -> dict:
    """The hard engine's scene for the window (raises Refusal for values the schema refuses).
    c: the pair contact (crosscheck_contact.pair_contact; a number: a smooth restitution);
    species: crosscheck_state.species_of's list (one species: none in the scene); phase: the
    base's at the window's start; walls: the wall's and base's friction (wall_tangential);
    hard_tc: [hard] tc (None: HARD_TC where the hard engine needs the TC model, else 0)."""
    b = spec["base"]
    if not isinstance(c, dict):
        c = {"restitution": c, "friction": 0.0, "tangential_restitution": -1.0}
    raw = {"system": {"particles": n, "gravity": spec["gravity"]},
           "base": {"waveform": b["waveform"], "amplitude": b["amplitude"],
                    "frequency": b["frequency"], "restitution": b["restitution"]},
           "particle": {"restitution": c["restitution"]},
           "run": {"seed": 1, "equilibrate": 0.0, "average": plan["window"],
                   "blocks": plan["blocks"], "sample_interval": 0.1},
           # the pair power half at each centre, as compute granvib/power attributes it
           "bins": {"attribution": "particles"}}
    if phase:
        raw["base"]["phase"] = phase
    rough = c["friction"] > 0 and c["tangential_restitution"] > -1
    for pc in (c.get("pairs") or {}).values():
        rough = rough or (pc["friction"] > 0 and pc["tangential_restitution"] > -1)
    if c["friction"] > 0:
        raw["particle"].update(friction=c["friction"],
                               tangential_restitution=c["tangential_restitution"])
    if rough:
        raw["particle"]["inertia"] = 0.4       # fix nve/sphere: solid spheres
    need_tc = False
    walls = walls or {}
    for key in ("wall", "base"):
        wt = walls.get(key)
        if wt and wt["friction"] > 0:
            raw.setdefault(key, {}).update(friction=wt["friction"],
                                           tangential_restitution=wt["tangential_restitution"])
            need_tc = need_tc or wt["tangential_restitution"] > -1
    if species and len(species) > 1:
        need_tc = True
        raw["species"] = [{"name": sp["name"], "count": sp["count"], "diameter": sp["diameter"],
                           "mass": sp["mass"]} for sp in species]
        raw["species_pair"] = []
        for key, pc in c["pairs"].items():
            a, bb = (int(x) for x in key.split("-"))
            if (a, bb) == (0, 0):
                continue
            e = {"a": species[a]["name"], "b": species[bb]["name"],
                 "restitution": pc["restitution"], "friction": pc["friction"],
                 "tangential_restitution": pc["tangential_restitution"]}
            raw["species_pair"].append(e)
    tc = hard_tc if hard_tc is not None else (HARD_TC if need_tc else 0.0)
    if tc:
        raw["hard"] = {"tc": tc}
    if spec["wall"]:
        raw["system"]["radius"] = spec["wall"]["radius"]
        raw.setdefault("wall", {})["restitution"] = spec["wall"]["restitution"]
    else:
        raw["system"].update(geometry="periodic", box_x=box["x"][1] - box["x"][0],
                             box_y=box["y"][1] - box["y"][0])
    try:
        scene = sc.validate(raw, "the script's bed")
    except sc.SceneError as e:
        raise Refusal(f"a base or wall the scene schema cannot express: {e}") from None
    scene["_meta"] = {"file": "crosscheck", "overrides": [], "explicit": raw}
    return scene


def base_phase(spec: dict, start: dict) -> float:
    """The base's phase at the window's start, in periods in (-1/2, 1/2], from z_b and v_b."""
    b = spec["base"]
    A = b["amplitude"]
    if A == 0:
        return 0.0
    u = (start["zb"] - b["z0"]) / A
    u = max(-1.0, min(1.0, u))
    if b["waveform"] == "sawtooth":
        s = u / 4.0 if start["vb"] >= 0 else 0.5 - u / 4.0
    else:       # z = A sin(2 pi s), v = 2 pi nu A cos(2 pi s): exact at the turning points too
        s = math.atan2((start["zb"] - b["z0"]) / A,
                       start["vb"] / (2 * math.pi * b["frequency"] * A)) / (2 * math.pi)
    s -= round(s)
    return s


def hard_phase(s: float) -> float:
    """[base] phase in [0, 1) of a phase in periods (0 within 1e-12 of a whole period)."""
    p = s - math.floor(s)
    return 0.0 if p < 1e-12 or p > 1.0 - 1e-12 else p


def base_height(spec: dict, phase: float) -> float:
    """The hard base's height at t = 0 at [base] phase p (granvib::BaseMotion::z(0))."""
    b = spec["base"]
    A = b["amplitude"]
    if b["waveform"] == "sine":
        return A * math.sin(2.0 * math.pi * phase)
    tri = 4.0 * phase if phase < 0.25 else (2.0 - 4.0 * phase if phase < 0.75 else
                                             4.0 * phase - 4.0)
    return A * tri


# ------------------------------------------------------------------------------------------
# the soft summary (output contract keys)
# ------------------------------------------------------------------------------------------
def soft_summary(spec: dict, plan: dict, series: np.ndarray, start: dict, d0: dict,
                 scene: dict, wall: float, np_: int) -> dict:
    names = contract.ledger_columns()
    nl = len(names)
    s0 = int(start["step"])
    steps = series[:, 0].astype(np.int64)
    rows = []
    for k, b in enumerate(plan["bounds"]):
        if k == 0:
            continue
        i = np.searchsorted(steps, s0 + b)
        if i >= len(steps) or steps[i] != s0 + b:
            raise RuntimeError(f"series.dat: no sample at the block boundary step {s0 + b}")
        rows.append(i)
    at = series[rows]
    col = {n: np.concatenate([[0.0], at[:, 2 + k]]) for k, n in enumerate(names)}
    tcol = np.concatenate([[start["time"]], at[:, 1]])
    pz0 = float(np.sum(d0["mass"] * d0["vz"]))
    pz = np.concatenate([[pz0], at[:, 2 + nl + 3]])
    blk = {n: np.diff(v) for n, v in col.items()}
    dt = np.diff(tcol)
    B = plan["blocks"]
    ns = plan["sample_every"]
    samp = ((steps - s0) % ns == 0) & (steps > s0)
    mv2 = np.zeros((B, 3))
    trot = np.zeros(B)
    cnt = np.zeros(B)
    nt = type_count(spec)
    per_type = np.zeros((B, nt, 5))      # per type: count, m v_a^2 (x, y, z), I |omega|^2 / 2
    for k in range(B):
        m = samp & (steps > s0 + plan["bounds"][k]) & (steps <= s0 + plan["bounds"][k + 1])
        mv2[k] = series[m, 2 + nl:2 + nl + 3].sum(axis=0)
        trot[k] = 2.0 / 3.0 * series[m, 2 + nl + 4].sum()    # <I |omega|^2> / 3
        cnt[k] = m.sum()
        if nt:
            per_type[k] = series[m, 2 + nl + 5:2 + nl + 5 + 5 * nt].sum(axis=0).reshape(nt, 5)
    br = contract.block_ratio

    def pair(q):
        v, e = q
        return (v if math.isfinite(v) else None), (e if math.isfinite(e) else None)

    def rate(*ns_):
        return pair(br(sum(blk[n] for n in ns_), dt))

    N = len(d0["id"])
    g = spec["gravity"]
    led = {n: float(col[n][-1]) for n in names}
    out = {"engine": "soft", "contract": contract.version(),
           "scene": {s: scene[s] for s in sc.SCHEMA if s in scene},
           "time": float(tcol[-1] - tcol[0]), "t_start": float(tcol[0]), "t_end": float(tcol[-1]),
           "window": {"start": float(tcol[0]), "end": float(tcol[-1]),
                      "block": plan["periods_per_block"] / spec["base"]["frequency"],
                      "blocks": B, "periods_per_block": plan["periods_per_block"],
                      "period": 1.0 / spec["base"]["frequency"]},
           "finished": True, "samples": int(cnt.sum())}
    rot = ("E_pp_rot",) if "E_pp_rot" in blk else ()
    for key, cols in (("P_b", ("E_b",)), ("D_pp", ("E_pp_par", "E_pp_perp") + rot),
                      ("D_pp_par", ("E_pp_par",)), ("D_pp_perp", ("E_pp_perp",)),
                      ("D_pw", ("E_pw",))):
        out[key], out[key + "_err"] = rate(*cols)
    out["beta"], out["beta_err"] = pair(br(-blk["E_pp_perp"], blk["E_pp_par"]))
    out["beta_wall"], out["beta_wall_err"] = pair(br(-blk["E_pw"], blk["E_b"]))
    if not spec["wall"]:
        out["beta_wall"] = out["beta_wall_err"] = None
    for k in ("delta_Phi", "delta_K_par", "delta_K_perp"):
        out[k] = led[k]
    par_terms = sum(abs(led[k]) for k in ("E_pp_par", "E_b", "delta_K_par", "delta_Phi",
                                          "delta_U_elastic"))
    perp_terms = sum(abs(led[k]) for k in ("E_pp_perp", "E_pw", "delta_K_perp"))
    rot_terms = sum(abs(led.get(k, 0.0)) for k in ("E_pp_rot", "E_pw_rot", "E_b_rot",
                                                  "delta_K_rot"))
    out["balance"] = {"par_residual": led["par_residual"] / par_terms if par_terms else None,
                      "perp_residual": led["perp_residual"] / perp_terms if perp_terms else None,
                      "rot_residual": (led.get("rot_residual", 0.0) / rot_terms if rot_terms
                                       else 0.0),
                      "par_residual_abs": led["par_residual"],
                      "perp_residual_abs": led["perp_residual"],
                      "rot_residual_abs": led.get("rot_residual", 0.0)}
    out["base_force_mean"], out["base_force_err"] = pair(br(N * g * dt + np.diff(pz), dt))
    out["base_force_expected"] = N * g
    from .soft_output import _spin_channel
    out.update(_spin_channel(blk, led, rate, out["P_b"], out["D_pw"]))
    T = {a: pair(br(mv2[:, i], cnt)) for i, a in enumerate("xyz")}
    T["rot"] = pair(br(trot, cnt))
    out["T"] = {a: T[a][0] for a in ("x", "y", "z", "rot")}
    out["T_err"] = {a: T[a][1] for a in ("x", "y", "z", "rot")}
    out["species"] = {}
    for e in scene.get("species") or []:        # names type<k>: atom type k
        t = int(e["name"][4:])
        if not 1 <= t <= nt:
            continue
        q = per_type[:, t - 1]
        Ts = {a: pair(br(q[:, 1 + i], q[:, 0])) for i, a in enumerate("xyz")}
        Ts["rot"] = pair(br(2.0 / 3.0 * q[:, 4], q[:, 0]))
        out["species"][e["name"]] = {
            "N": e["count"], "diameter": e["diameter"], "mass": e["mass"],
            "T": {a: v[0] for a, v in Ts.items()}, "T_err": {a: v[1] for a, v in Ts.items()},
            "P_b": None, "D_pw": None, "D_pp": None,
            "share": {"P_b": None, "D_pw": None, "D_pp": None}}
    out["counts"] = {"steps_average": int(plan["bounds"][-1]), "samples": int(cnt.sum()),
                     "blocks": B}
    out["performance"] = {"wall_seconds": wall, "np": np_,
                          "note": "the whole script, including anything before the window"}
    out["ledger_fix"] = led
    out["delta_U_elastic"] = led["delta_U_elastic"]
    with np.errstate(invalid="ignore", divide="ignore"):
        out["beta_blocks"] = [float(-x / y) if y else None
                              for x, y in zip(blk["E_pp_perp"], blk["E_pp_par"])]
    out["steady"] = contract.steadiness(out)
    return out


def soft_profile(spec: dict, plan: dict, start: dict, prof: tuple, bins: dict,
                 area: float, power: tuple | None = None) -> dict:
    """profiles_z columns z, eta (each atom's own volume), T_x, T_y, T_z from the per-sample
    chunk output, D_pp_par,
    D_pp_perp from the per-interval contact power (each output the mean summed power of the bin
    over the sample interval before it; an output belongs to the block its step ends in), all
    with their block errors."""
    steps, arr = prof
    s0 = int(start["step"])
    B = plan["blocks"]
    nz = bins["nz"]
    if arr.ndim != 3 or arr.shape[1] != nz:
        raise RuntimeError(f"profile_z.dat: {arr.shape[1] if arr.ndim == 3 else 0} chunks, the "
                           f"contract's z bins are {nz}")
    cnt = np.zeros((B, nz))
    vol = np.zeros((B, nz))
    erot = np.zeros((B, nz))
    mv2 = np.zeros((B, nz, 3))
    ns_b = np.zeros(B)
    for k in range(B):
        m = (steps > s0 + plan["bounds"][k]) & (steps <= s0 + plan["bounds"][k + 1])
        c = arr[m, :, 2]
        cnt[k] = c.sum(axis=0)
        mv2[k] = arr[m, :, 3:6].sum(axis=0)      # norm none: sums over the chunk's atoms
        vol[k] = arr[m, :, 6].sum(axis=0)        # each atom's own volume
        erot[k] = arr[m, :, 7].sum(axis=0)       # I |omega|^2 / 2
        ns_b[k] = m.sum()
    br = contract.block_ratio
    with np.errstate(invalid="ignore", divide="ignore"):
        eta, eta_e = br(vol, ns_b)
        Tq = [br(mv2[:, :, a], cnt) for a in range(3)] + [br(2.0 / 3.0 * erot, cnt)]
    s = 1.0 / (area * bins["dz"])
    out = {"z": bins["z_centres"], "eta": eta * s, "T_x": Tq[0][0], "T_y": Tq[1][0],
           "T_z": Tq[2][0]}
    err = {"eta_err": eta_e * s, "T_x_err": Tq[0][1], "T_y_err": Tq[1][1], "T_z_err": Tq[2][1]}
    if power is not None:
        psteps, parr = power
        if parr.ndim != 3 or parr.shape[1] != nz:
            raise RuntimeError(f"profile_P.dat: {parr.shape[1] if parr.ndim == 3 else 0} "
                               f"chunks, the contract's z bins are {nz}")
        pw = np.zeros((B, nz, 2))
        npw = np.zeros(B)
        for k in range(B):
            m = (psteps > s0 + plan["bounds"][k]) & (psteps <= s0 + plan["bounds"][k + 1])
            pw[k] = parr[m, :, 3:5].sum(axis=0)
            npw[k] = m.sum()
        with np.errstate(invalid="ignore", divide="ignore"):
            Dq = [br(pw[:, :, a], npw) for a in range(2)]
        out["D_pp_par"], out["D_pp_perp"] = Dq[0][0] / bins["dz"], Dq[1][0] / bins["dz"]
        err["D_pp_par_err"], err["D_pp_perp_err"] = Dq[0][1] / bins["dz"], Dq[1][1] / bins["dz"]
    out.update(err)
    out["T_rot"], out["T_rot_err"] = Tq[3]       # (last, as the hard engine writes them)
    return out


# ------------------------------------------------------------------------------------------
# the hard run
# ------------------------------------------------------------------------------------------
def run_hard(scene: dict, data: Path, out: Path) -> tuple[dict, float]:
    from . import hard
    out.mkdir(parents=True, exist_ok=True)
    (out / "scene.toml").write_text(sc.hard_scene_text(scene))
    cmd = [str(hard.binary()), str(out / "scene.toml"), "--from-data", str(data), "--out",
           str(out), "--quiet"]
    (out / "command.txt").write_text(" ".join(shlex.quote(c) for c in cmd) + "\n")
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode == 3:
        raise RuntimeError(f"granvib-edmd --from-data in {out}: an inelastic collapse (exit 3): "
                           "the bed is too dense or too inelastic for exact hard spheres without "
                           "the TC model (give it one: --hard-tc 1e-4):\n"
                           + (p.stderr.strip() or p.stdout.strip())[-2000:])
    if p.returncode != 0:
        raise RuntimeError(f"granvib-edmd --from-data failed (exit {p.returncode}) in {out}:\n"
                           + (p.stderr.strip() or p.stdout.strip())[-2000:])
    return res.read_summary(out), wall


# ------------------------------------------------------------------------------------------
# comparison
# ------------------------------------------------------------------------------------------
def _get(s: dict, dotted: str):
    if dotted.startswith("species."):          # species.<name>.T.<a>
        _, name, q, a = dotted.split(".")
        e = (s.get("species") or {}).get(name) or {}
        return (e.get(q) or {}).get(a), (e.get(q + "_err") or {}).get(a)
    if "." in dotted:
        a, b = dotted.split(".")
        return (s.get(a) or {}).get(b), (s.get(a + "_err") or {}).get(b)
    return s.get(dotted), s.get(dotted + "_err")


def verdict(soft: dict, hard: dict) -> dict:
    rows = {}
    worst = 0.0
    keys = list(COMPARED)
    for name, e in (soft.get("species") or {}).items():     # each species' temperatures
        if name in (hard.get("species") or {}):
            keys += [f"species.{name}.T.{a}" for a in ("x", "z", "rot")]
    for key in keys:
        (vs, es), (vh, eh) = _get(soft, key), _get(hard, key)
        if vs is None or vh is None:
            continue
        sig = math.sqrt((es or 0.0) ** 2 + (eh or 0.0) ** 2)
        d = vs - vh
        z = d / sig if sig > 0 else math.nan
        rows[key] = {"soft": vs, "soft_err": es, "hard": vh, "hard_err": eh, "diff": d,
                     "rel": d / vh if vh else None, "sigma": z if math.isfinite(z) else None}
        if math.isfinite(z):
            worst = max(worst, abs(z))
    return {"rows": rows, "max_sigma": worst, "threshold_sigma": AGREE_SIGMA,
            "verdict": "agree" if worst <= AGREE_SIGMA else "differ"}


def _pm(v, e):
    if v is None:
        return "-"
    return f"{v:.5g} +- {e:.2g}" if e else f"{v:.6g}"


def _rough_lines(cc: dict) -> list[str]:
    """The report's lines on friction, the species, the wall's and base's friction and tc."""
    c = cc["contact"]
    L = []
    sp = cc.get("species") or []
    for key, pc in (c.get("pairs") or {"0-0": c}).items():
        a, b = (int(x) for x in key.split("-"))
        who = (f"types {sp[a]['type']}-{sp[b]['type']}: " if sp else "")
        if pc.get("tangential_source", "smooth") == "smooth" and not sp:
            continue
        line = f"  {who}restitution {pc['restitution']:.6g} ({pc['source']})"
        if pc.get("tangential_source", "smooth") != "smooth":
            line += (f", friction mu = {pc['friction']:.6g}, beta_0 = "
                     f"{pc['tangential_restitution']:.6g} ({pc['tangential_source']}")
            if pc["tangential_source"] == "measured":
                line += f", spread {pc['tangential_spread']:.3g}"
            line += ")"
        L.append(line)
    if sp:
        L.insert(0, "species (atom types): " + ", ".join(
            f"{x['name']} N = {x['count']}, d = {x['diameter']:.6g}, m = {x['mass']:.6g}"
            for x in sp))
    for k, w in (cc.get("walls") or {}).items():
        if w["source"] != "smooth":
            L.append(f"  {k}: friction mu = {w['friction']:.6g}, beta_0 = "
                     f"{w['tangential_restitution']:.6g} ({w['source']})")
    if cc.get("hard_tc"):
        L.append(f"  hard engine: TC model, [hard] tc = {cc['hard_tc']:g}")
    return L


def report_text(cc: dict) -> str:
    v = cc["verdict"]
    w, c, o = cc["window"], cc["contact"], cc["overlap_resolution"]
    dg, ob = cc["soft_diagnostics"], o["before"]
    spread = ""
    if c["source"] == "measured":
        spread = (f", spread {c['spread']:.3g} over impact speeds "
                  + ", ".join(f"{s:.3g}" for s in c["per_speed"]["speeds"]))
    L = [f"granvib crosscheck {cc['script']}" + (f" {cc['vars_text']}" if cc["vars_text"] else ""),
         f"window: {w['compared_periods']} base periods (t = {w['time']:.6g}, {w['blocks']} "
         f"blocks) from the ledger's definition at step {w['start_step']}; base phase there "
         f"{w['base_phase']:+.2e} periods",
         f"pair contact: restitution {c['restitution']:.6g} ({c['source']}{spread}), t_c = "
         f"{c['tc']:.4g}, dt / t_c = {dg['dt_over_tc']:.3g}",
         *_rough_lines(cc),
         f"overlaps at the window's start: pairs {ob['pair_max']:.3g} d (largest), base "
         f"{ob['base_max']:.3g} d" + (f", wall {ob['wall_max']:.3g} d" if "wall_max" in ob else ""),
         f"overlaps resolved: {o['moved_atoms']} atoms moved, max {o['moved_max']:.3g} d, rms "
         f"{o['moved_rms']:.3g} d ({o['sweeps']} sweeps)",
         (f"largest pair overlap in the soft window (samples): {dg['max_pair_overlap']:.3g} d; "
          if dg.get("max_pair_overlap") is not None else
          f"smallest pair distance in the soft window (samples): {dg['min_pair_distance']:.4g} "
          "d; ") + f"finite-stiffness bias: {dg['tradeoff'].get('note', '')}",
         "", f"  {'':10s} {'soft (LAMMPS)':>24s} {'hard (exact)':>24s} {'diff':>9s} {'sigma':>7s}"]
    for key, r in v["rows"].items():
        lab = key[8:].replace(".T.", " T.") if key.startswith("species.") else key
        L.append(f"  {lab:10s} {_pm(r['soft'], r['soft_err']):>24s} "
                 f"{_pm(r['hard'], r['hard_err']):>24s} "
                 f"{100 * r['rel'] if r['rel'] is not None else float('nan'):+8.2f}% "
                 f"{r['sigma'] if r['sigma'] is not None else float('nan'):+7.2f}")
    L.append("")
    L.append(f"verdict: {v['verdict']} (largest difference {v['max_sigma']:.2f} sigma; agree "
             f"within {v['threshold_sigma']:g})")
    L.append(f"wall time: LAMMPS {cc['wall_seconds']['lammps']:.1f} s (the whole script), hard "
             f"engine {cc['wall_seconds']['hard']:.2f} s")
    if cc.get("profile_chi2"):
        L.append("z profiles, chi2 per bin (soft - hard over the combined block errors): "
                 + ", ".join(f"{q} {x:.2f}" for q, x in cc["profile_chi2"].items()
                             if x is not None) + f"; D attribution: {cc['D_attribution']}")
    if cc.get("profiles"):
        L += ["", "z profiles (every 1 d; soft | hard, +- block errors):",
              f"  {'z':>5s} {'eta soft':>16s} {'eta hard':>16s} {'T_x soft':>15s} "
              f"{'T_x hard':>15s} {'T_z soft':>15s} {'T_z hard':>15s}"]
        for r in cc["profiles"]:
            L.append(f"  {r['z']:5.2f} " + " ".join(
                f"{_pm(r[q + '_' + w], r[q + '_' + w + '_err']):>{16 if q == 'eta' else 15}s}"
                for q in ("eta", "T_x", "T_z") for w in ("soft", "hard")))
    if cc.get("compare"):
        L += ["", "granvib compare hard soft:", cc["compare"]]
    return "\n".join(L)


# ------------------------------------------------------------------------------------------
# the command
# ------------------------------------------------------------------------------------------
def crosscheck(script: str | Path, variables: dict | None = None, np_: int = 1,
               out: str | Path | None = None, seeds: int = 1, quiet: bool = False,
               hard_tc: float | None = None) -> dict:
    script = Path(script)
    variables = dict(variables or {})
    if not script.exists():
        raise Refusal(f"{script}: no such script")
    out = Path(out) if out else Path("runs") / f"crosscheck-{script.name}"
    cmds = read_script(script, variables)
    spec = analyze(cmds)
    plan = window_plan(spec)
    out.mkdir(parents=True, exist_ok=True)
    # the bins of the profiles: the contract's defaults (the scene schema's [bins])
    prelim = scene_for(spec, 1, 0.9, plan, {"x": (0, 10), "y": (0, 10)})
    bins = contract.bins(prelim) if spec["wall"] else None
    if bins is None:
        bins = {"nz": contract.bins(prelim)["nz"], "dz": prelim["bins"]["dz"]}
    path = modified_script(script, cmds, spec, plan, out, bins)
    wall = run_lammps(script, path, variables, np_, out)
    start = read_start_line(out)
    d0 = read_dump(out / "start.dump")
    species = check_particles(d0, start, spec)
    rad = radii_of(d0, species)
    if abs(start["dt"] - spec["dt"]) > 1e-12 * spec["dt"]:
        raise Refusal(f"the timestep at the window's start is {start['dt']:.17g}, the script "
                      f"reads {spec['dt']:.17g} (changed by a command the crosscheck does not "
                      "read)")
    phase = base_phase(spec, start)
    nu = spec["base"]["frequency"]
    hphase = hard_phase(phase)          # the hard run's [base] phase
    zb0 = base_height(spec, hphase)
    box = None
    if not spec["wall"]:
        hdr = (out / "start.dump").read_text().splitlines()
        k = next(i for i, l in enumerate(hdr) if l.startswith("ITEM: BOX BOUNDS"))
        bx = [tuple(float(x) for x in hdr[k + 1 + a].split()[:2]) for a in range(2)]
        box = {"x": bx[0], "y": bx[1]}
    pos = hard_coordinates(d0, spec)
    vel = np.stack([d0["vx"], d0["vy"], d0["vz"]], axis=1)
    pbox = None if box is None else (box["x"][1] - box["x"][0], box["y"][1] - box["y"][0],
                                     box["x"][0], box["y"][0])
    poly = len(species) > 1
    before = overlaps(pos, spec, pbox, rad if poly else None, zb0)
    rs = resolve(pos, spec, pbox, rad=rad if poly else None, zb0=zb0)
    v_base = sc.base_speed({"base": {"waveform": spec["base"]["waveform"],
                                     "amplitude": spec["base"]["amplitude"],
                                     "frequency": nu}})
    contact = pair_contact(spec, rs["positions"], vel, v_base, species)
    walls = {"base": wall_tangential(spec["base"], spec["base"]["restitution"],
                                     spec["base"]["kn"], species, "fix granvib/base")}
    if spec["wall"]:
        walls["wall"] = wall_tangential(spec["wall"], spec["wall"]["restitution"],
                                        spec["wall"]["kn"], species, "fix granvib/wall")
    scene = scene_for(spec, len(d0["id"]), contact, plan, box, species, hphase, walls, hard_tc)
    hard_dir = out / "hard"
    hard_dir.mkdir(parents=True, exist_ok=True)
    R = spec["wall"]["radius"] if spec["wall"] else None
    zt = float(rs["positions"][:, 2].max()) + 1.0
    dbox = ({"x": (-R, R), "y": (-R, R), "z": (-spec["base"]["amplitude"] - 1.0, zt)} if R else
            {"x": box["x"], "y": box["y"], "z": (-spec["base"]["amplitude"] - 1.0, zt)})
    data = hard_dir / "start.data"
    spins = np.stack([d0["omegax"], d0["omegay"], d0["omegaz"]], axis=1)
    write_data(data, rs["positions"], vel, dbox, f"the state of {script.name} at the ledger's "
               f"definition (step {int(start['step'])}), overlaps resolved",
               types=d0["type"], species=species, spins=spins)
    hard, hwall = run_hard(scene, data, hard_dir)
    seed_runs = []
    for k in range(2, seeds + 1):
        sk = json.loads(json.dumps({s: scene[s] for s in list(sc.SCHEMA) + list(sc.LISTS)
                                    if s in scene}))
        sk["run"]["seed"] = k
        sk["_meta"] = {"file": "crosscheck", "overrides": [],
                       "explicit": dict(scene["_meta"]["explicit"], run=dict(
                           scene["_meta"]["explicit"]["run"], seed=k))}
        hk, _ = run_hard(sk, data, out / f"hard-seed{k}")
        seed_runs.append({"seed": k, "beta": hk.get("beta"),
                          "identical": hk.get("beta") == hard.get("beta")
                          and hk.get("P_b") == hard.get("P_b")})
    series = read_series(out / "series.dat")
    soft = soft_summary(spec, plan, series, start, d0, scene, wall, np_)
    soft_dir = out / "soft"
    soft_dir.mkdir(exist_ok=True)
    res.write_json_atomic(soft_dir / "summary.json", soft)
    if spec["wall"]:
        area = math.pi * R * R
    else:
        area = (box["x"][1] - box["x"][0]) * (box["y"][1] - box["y"][0])
    hb = contract.bins(scene)
    prof = soft_profile(spec, plan, start, read_profile(out / "profile_z.dat"), hb, area,
                        read_profile(out / "profile_P.dat"))
    res.write_profile(soft_dir / "profiles_z.csv", prof,
                      [f"GRANVIB crosscheck: the soft run's z profile over the window, "
                       f"{plan['blocks']} blocks; z from the base's mean height, dz = {hb['dz']:g}",
                       "eta: packing fraction; T_a = m <v_a^2>; D_pp_par, D_pp_perp: the pair "
                       "contact power per unit height (the per-atom attribution of compute "
                       "granvib/power); *_err: block_ratio over the blocks"])
    dmin = series[:, -1]
    dmin = dmin[np.isfinite(dmin) & (dmin > 0)]
    tc = contact["tc"]
    from . import compare
    cmp_text = compare.compare([hard_dir, soft_dir], plots=False)
    hp = res.read_profile(hard_dir / "profiles_z.csv")
    chi2 = {}
    for q in ("eta", "T_x", "T_z", "T_rot", "D_pp_par", "D_pp_perp"):
        dq = compare.profile_diff(hp, prof, q)
        chi2[q] = dq.get("chi2")
    # compute granvib/power: half of each contact's power at each atom for gran/hooke and
    # gran/hooke/history without friction (the hard run's attribution "particles"); the power
    # on each atom's own kinetic energy for the others, whose D profiles differ bin by bin
    per_contact = spec["pair"]["style"] in ("gran/hooke", "gran/hooke/history") and all(
        pc.get("tangential_source", "smooth") == "smooth" for pc in contact["pairs"].values())
    step = max(1, round(1.0 / hb["dz"]))
    profiles = []
    for i in range(0, len(prof["z"]), step):
        if not (prof["eta"][i] > 1e-3 or hp["eta"][i] > 1e-3):
            continue
        row = {"z": float(prof["z"][i])}
        for q in ("eta", "T_x", "T_z"):
            for w, src in (("soft", prof), ("hard", hp)):
                v, e = float(src[q][i]), float(src[q + "_err"][i])
                row[f"{q}_{w}"] = v if math.isfinite(v) else None
                row[f"{q}_{w}_err"] = e if math.isfinite(e) else None
        profiles.append(row)
    cc = {"script": str(script), "vars": variables,
          "vars_text": " ".join(f"--var {k} {v}" for k, v in variables.items()),
          "command": "granvib crosscheck " + " ".join(shlex.quote(x) for x in (
              [str(script)] + [w for k, v in variables.items() for w in ("--var", k, str(v))]
              + (["--np", str(np_)] if np_ > 1 else []))),
          "modified_script": str(path),
          "inserted_after": f"{cmds[spec['ledger_index']].file}:{cmds[spec['ledger_index']].end}",
          "window": {"start_step": int(start["step"]), "start_time": start["time"],
                     "ledger_steps": spec["run_total"], "ledger_time": plan["ledger_window"],
                     "compared_periods": plan["periods"], "blocks": plan["blocks"],
                     "periods_per_block": plan["periods_per_block"], "time": soft["time"],
                     "unused_periods": plan["unused_periods"],
                     "block_boundary_offsets_max": max(abs(x) for x in plan["bound_offsets"]),
                     "base_phase": phase},
          "contact": contact,
          "species": species if poly else [],
          "walls": walls,
          "hard_tc": scene["hard"]["tc"],
          "overlap_resolution": {"before": before, "sweeps": rs["sweeps"],
                                 "moved_max": rs["moved_max"], "moved_rms": rs["moved_rms"],
                                 "moved_atoms": rs["moved_atoms"]},
          "soft_diagnostics": {"tc": tc, "dt": spec["dt"], "dt_over_tc": spec["dt"] / tc,
                               "min_pair_distance": float(dmin.min()) if len(dmin) else None,
                               # (unit spheres: 1 - the smallest distance; with species the
                               # contact distances differ: not given)
                               "max_pair_overlap": float(1.0 - dmin.min()) if len(dmin)
                               and not poly else None,
                               "tradeoff": tradeoff_bias(tc)},
          "soft": soft, "hard": hard,
          "hard_seeds": seed_runs,
          "wall_seconds": {"lammps": wall, "hard": hwall},
          "verdict": verdict(soft, hard), "profiles": profiles,
          "profile_chi2": chi2,
          "D_attribution": "half at each atom (as the hard run)" if per_contact else
          "each atom's own kinetic energy (compute granvib/power per atom): the D profiles "
          "compare in their sums, not bin by bin", "compare": cmp_text}
    res.write_json_atomic(out / "crosscheck.json", cc)
    return cc


def main(a) -> int:
    variables = {}
    for name, value in a.var or []:
        variables[name] = value
    try:
        cc = crosscheck(a.script, variables, np_=a.np, out=a.out, seeds=a.seeds, quiet=a.quiet,
                        hard_tc=getattr(a, "hard_tc", None))
    except Refusal as e:
        print(f"granvib crosscheck: refused: {e}", file=__import__("sys").stderr)
        return 2
    print(report_text(cc))
    return 0
