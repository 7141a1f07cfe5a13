"""The soft-sphere engine: a scene -> a readable LAMMPS input in the run DIR -> lmp_granvib ->
the same summary.json and profile CSVs as the hard-sphere engine.

Model (doc/granvib-command.md): smooth spheres d = m = 1 with a linear spring-dashpot normal
contact (pair gran/hooke with no tangential force: xmu = 0, so no history and no rotation are
needed and plain fix nve integrates), the GRANVIB base (fix granvib/base) and cylinder wall (fix
granvib/wall), gravity. The pair contacts have the contact time t_c of [soft] tc or [soft]
level, the wall and base contacts the same unless [soft] tc_wall, tc_base give them their own;
with the exact linear spring-dashpot relations for the restitution c and the effective mass
m_eff (m/2 for a pair, m for the wall and the base):
    gamma_n = -2 ln(c) / t_c,    k_n = m_eff (pi^2 / t_c^2 + gamma_n^2 / 4)  (granvib.physics),
and the timestep is dt = dt_fraction * (the shortest contact time), shortened slightly so that a
base period is a whole
number of steps (the averaging window and its blocks are whole base periods, as in the hard
engine: scene.averaging_window).

Run layout: init.data (random non-overlapping positions in the cylinder, Maxwell velocities,
both from [run] seed), in.granvib (the input), log.lammps, ledger.dat (the ledger fix and
the global m<v_a^2> every sample), map_T.dat and map_P.dat (fix ave/chunk, one block per output)
when maps are on; then summary.json, profiles_rz.csv, profiles_z.csv.
"""
from __future__ import annotations

import math
import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from . import die_with_parent, physics, stop_process
from . import results as res
from . import scene as sc

# ledger global vector (fix granvib/ledger), 1-based LAMMPS indices
LEDGER = ["time", "E_b", "E_pw", "E_pp_par", "E_pp_perp", "delta_Phi", "delta_K_par",
          "delta_K_perp", "delta_U_elastic", "par_residual", "perp_residual", "beta",
          "beta_wall"]


class SoftError(RuntimeError):
    pass


# ------------------------------------------------------------------------------------------
# contact parameters
# ------------------------------------------------------------------------------------------
def spring_dashpot(c: float, tc: float, meff: float) -> tuple[float, float]:
    """(k_n, gamma_n) of a linear spring-dashpot contact with restitution c and contact time tc
    for effective mass meff; force = k_n delta - meff gamma_n v_n (gran/hooke convention); the
    relation is granvib.physics.spring_dashpot."""
    if not 0.0 < c <= 1.0:
        raise SoftError(f"restitution {c}: the soft engine needs 0 < c <= 1 (a linear dashpot "
                        "cannot give c = 0)")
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
# initial condition
# ------------------------------------------------------------------------------------------
def initial_state(scene: dict, rng: np.random.Generator | None = None):
    """Random non-overlapping positions in the cylinder above the base's top, Maxwell velocities.
    Returns (pos (N,3), vel (N,3), (zlo, zhi) of the fill region)."""
    N = scene["system"]["particles"]
    R = scene["system"]["radius"]
    A = scene["base"]["amplitude"]
    T = scene["run"]["temperature"]
    rng = rng or np.random.default_rng(scene["run"]["seed"])
    rmax = R - 0.5 - 1e-3
    zlo = A + 0.5 + 0.02
    if scene["run"]["init_height"] > 0:
        zhi = scene["run"]["init_height"] - 0.5
    else:
        fill = scene["soft"]["fill"]
        area = math.pi * max(rmax, 0.05) ** 2 if rmax > 0 else 1e-3
        zhi = zlo + N * (math.pi / 6) / (fill * area) + 1.0
    if zhi <= zlo:
        raise SoftError(f"[run] init_height = {scene['run']['init_height']}: below the base top")
    pos = np.empty((N, 3))
    cells: dict[tuple, list[int]] = {}
    n = 0
    tries = 0
    max_tries = 2000 * N + 10000
    while n < N:
        tries += 1
        if tries > max_tries:
            raise SoftError(f"[system] particles = {N}: cannot place them without overlap in "
                            f"the fill region z in [{zlo:.3g}, {zhi:.3g}] (raise "
                            "[run] init_height or lower [soft] fill)")
        rr = rmax * math.sqrt(rng.random()) if rmax > 0 else 0.0
        th = 2 * math.pi * rng.random()
        p = (rr * math.cos(th), rr * math.sin(th), zlo + (zhi - zlo) * rng.random())
        key = (math.floor(p[0]), math.floor(p[1]), math.floor(p[2]))
        ok = True
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for j in cells.get((key[0] + dx, key[1] + dy, key[2] + dz), ()):
                        q = pos[j]
                        if (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2 < 1.0001:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            pos[n] = p
            cells.setdefault(key, []).append(n)
            n += 1
    vel = rng.normal(0.0, math.sqrt(T), size=(N, 3)) if T > 0 else np.zeros((N, 3))
    return pos, vel, (zlo, zhi)


def write_data(path: Path, scene: dict, pos, vel, box) -> None:
    N = len(pos)
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = box
    density = 6.0 / math.pi  # mass 1 for diameter 1
    with open(path, "w") as f:
        f.write(f"GRANVIB initial condition: seed {scene['run']['seed']}, random non-overlapping "
                f"positions, Maxwell velocities at T = {scene['run']['temperature']}\n\n")
        f.write(f"{N} atoms\n1 atom types\n\n")
        f.write(f"{xlo:.6f} {xhi:.6f} xlo xhi\n{ylo:.6f} {yhi:.6f} ylo yhi\n"
                f"{zlo:.6f} {zhi:.6f} zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        for i, p in enumerate(pos, 1):
            f.write(f"{i} 1 1.0 {density:.15g} {p[0]:.12g} {p[1]:.12g} {p[2]:.12g}\n")
        f.write("\nVelocities\n\n")
        for i, v in enumerate(vel, 1):
            f.write(f"{i} {v[0]:.12g} {v[1]:.12g} {v[2]:.12g} 0 0 0\n")


# ------------------------------------------------------------------------------------------
# the input script
# ------------------------------------------------------------------------------------------
def _divisors(n: int) -> list[int]:
    small = [d for d in range(1, math.isqrt(n) + 1) if n % d == 0]
    return small + [n // d for d in reversed(small)]


def plan(scene: dict) -> dict:
    """Steps and sampling cadences, all integer steps and aligned with the base period.

    The averaging window is the hard engine's (sc.averaging_window: blocks of whole base
    periods). The timestep is shortened (by at most 1 %) so that a base period is exactly P
    steps, P a multiple of the power cadence pe; the sample cadence is the divisor of the block
    length closest to [run] sample_interval (trying at most 50 P, from the longest timestep, for
    one within 10 %). Blocks, samples and map outputs then fall on whole periods, and LAMMPS'
    fixes, which output on multiples of their Nfreq, line up with the window.
    """
    cp = contact_parameters(scene)
    w = sc.averaging_window(scene)
    T, kb = w["period"], w["periods_per_block"]
    pe = scene["soft"]["power_every"] or max(1, round(0.1 * cp["tc"] / cp["dt"]))
    c0 = math.ceil(T / cp["dt"] / pe)
    best = None
    for c in range(c0, max(c0 + 1, min(c0 + 50, math.floor(1.01 * c0) + 1))):
        P = pe * c                            # steps per base period (dt shortened, never longer)
        nfreq = kb * P
        target = scene["run"]["sample_interval"] / (T / P)
        ns = min(_divisors(nfreq), key=lambda d: (abs(math.log(d / target)), d))
        miss = abs(math.log(ns / target))
        if best is None or miss < best[0] - 1e-12:
            best = (miss, P, ns)
        if miss <= math.log(1.1):
            break
    _, P, ns = best
    dt = T / P
    nfreq = kb * P
    B = w["blocks"]
    navg = B * nfreq
    neq = w["start_blocks"] * nfreq
    thermo = max(1, min(navg, neq or navg) // 100)
    cp = dict(cp, dt=dt, dt_requested=cp["dt"])
    return dict(cp, blocks=B, sample_every=ns, power_every=pe, nfreq=nfreq, navg=navg, neq=neq,
                thermo=thermo, period_steps=P, window=w)


def bins(scene: dict) -> dict:
    R = scene["system"]["radius"]
    b = scene["bins"]
    nr = max(1, round(R / b["dr"]))
    nz = max(1, round(b["zmax"] / b["dz"]))
    return {"nr": nr, "dr": R / nr, "rmax": R, "nz": nz, "dz": b["zmax"] / nz,
            "zmax": b["zmax"]}


def input_script(scene: dict, p: dict) -> str:
    """The LAMMPS input for the scene (p = plan(scene)); readable, with comments."""
    s = scene
    R = s["system"]["radius"]
    g = s["system"]["gravity"]
    b = s["base"]
    maps = s["soft"]["maps"]
    meta = s.get("_meta", {})
    L = []
    a = L.append
    a(f"# GRANVIB soft-sphere run, generated by `granvib run --engine soft` from")
    a(f"#   {meta.get('file', '<scene>')}"
      + (f"  --set {' '.join(meta['overrides'])}" if meta.get("overrides") else ""))
    a(f"# N = {s['system']['particles']}, R = {R}, A = {b['amplitude']}, nu = {b['frequency']} "
      f"({b['waveform']}), c = {s['particle']['restitution']}, c_w = "
      f"{s['wall']['restitution']}, c_b = {b['restitution']}; units d = m = g = 1 (lj)")
    if p["tc_wall"] == p["tc"] and p["tc_base"] == p["tc"]:
        a(f"# contact time t_c = {p['tc']:.6g} (all contacts), dt = {p['dt']:.6g} "
          f"(<= {s['soft']['dt_fraction']} t_c: a base period is {p['period_steps']} steps)")
    else:
        a(f"# contact times: pairs {p['tc']:.6g}, wall {p['tc_wall']:.6g}, base "
          f"{p['tc_base']:.6g}; dt = {p['dt']:.6g} (<= {s['soft']['dt_fraction']} of the "
          f"shortest: a base period is {p['period_steps']} steps)")
    if p["level"]:
        a(f"# stiffness level {p['level']}: {p['level_file']}")
    a("")
    a("units           lj")
    a("dimension       3")
    a("atom_style      sphere")
    a("boundary        f f m          # cylinder inside a fixed x-y box; z shrink-wrapped (tall)")
    a("newton          on")
    a("comm_modify     vel yes        # granular pair styles need ghost velocities")
    a("read_data       init.data      # random non-overlapping positions + Maxwell velocities")
    a("")
    a("# smooth spheres: normal linear spring-dashpot only (xmu = 0: no tangential force, no")
    a("# history, no torque), so translational fix nve suffices")
    a(f"pair_style      gran/hooke {p['kn_pp']:.10g} 0.0 {p['gamma_pp']:.10g} 0.0 0.0 0")
    a("pair_coeff      * *")
    a(f"neighbor        {s['soft']['skin']} bin")
    a("neigh_modify    delay 0 every 1 check yes")
    a(f"timestep        {p['dt']:.17g}")
    a("")
    if g > 0:
        a(f"fix             grav all gravity {g} vector 0 0 -1")
    a(f"fix             base all granvib/base {b['amplitude']} {b['frequency']} "
      f"{b['restitution']} {p['kn_base']:.10g} waveform {b['waveform']} z0 0.0")
    a(f"fix             wall all granvib/wall {R} {s['wall']['restitution']} "
      f"{p['kn_wall']:.10g} center 0.0 0.0")
    a("fix             integrate all nve")
    a("")
    a("# transient")
    a(f"thermo          {p['thermo']}")
    a("thermo_style    custom step time atoms ke f_base[2]")
    a("thermo_modify   lost error norm no flush yes")
    if p["neq"] > 0:
        a(f"run             {p['neq']}")
    a("")
    a("# averaging window: the ledger integrates every energy flow from here on")
    a("compute         power all granvib/power")
    a("fix             ledger all granvib/ledger base base wall wall power power")
    a("variable        mvx2 atom mass*vx*vx")
    a("variable        mvy2 atom mass*vy*vy")
    a("variable        mvz2 atom mass*vz*vz")
    a("compute         mv2 all reduce ave v_mvx2 v_mvy2 v_mvz2")
    ns = p["sample_every"]
    led = " ".join(f"f_ledger[{k}]" for k in range(1, len(LEDGER) + 1))
    a(f"fix             series all ave/time {ns} 1 {ns} {led} c_mv2[1] c_mv2[2] c_mv2[3] &")
    a('                file ledger.dat format " %.15g"')
    if maps:
        bb = bins(s)
        a("")
        a(f"# (r, z) maps: {bb['nr']} annuli of dr = {bb['dr']:.6g} to R, {bb['nz']} layers of dz = "
          f"{bb['dz']:.6g} from z = 0 (mean base height) to {bb['zmax']}")
        a(f"# one output per block ({p['blocks']} blocks of {p['nfreq']} steps)")
        chunk = (f"chunk/atom bin/cylinder z 0.0 {bb['dz']:.10g} 0.0 0.0 0.0 {bb['rmax']:.10g} "
                 f"{bb['nr']} bound z 0.0 {bb['zmax']:.10g} discard yes units box")
        nrep = p["nfreq"] // ns
        pe = p["power_every"]
        a("# two identical binnings: the two averages sample at different cadences")
        a(f"compute         binsT all {chunk}")
        a(f"compute         binsP all {chunk}")
        a(f"fix             mapT all ave/chunk {ns} {nrep} {p['nfreq']} binsT v_mvx2 v_mvy2 "
          "v_mvz2 norm all file map_T.dat")
        a(f"fix             mapP all ave/chunk {pe} {p['nfreq'] // pe} {p['nfreq']} binsP "
          "c_power[1] c_power[2] norm none file map_P.dat")
    else:
        a("# no maps asked for ([soft] maps = false): no chunk binning")
    a("")
    a("thermo_style    custom step time atoms ke f_ledger[2] f_ledger[12] f_ledger[13]")
    a("thermo_modify   lost error norm no flush yes   # (thermo_style resets these)")
    a(f"run             {p['navg']}")
    a("")
    return "\n".join(L)


def prepare(scene: dict, out: Path) -> dict:
    """Write init.data and in.granvib into out; returns the plan."""
    out.mkdir(parents=True, exist_ok=True)
    p = plan(scene)
    pos, vel, (zlo, zhi) = initial_state(scene)
    R = scene["system"]["radius"]
    A = scene["base"]["amplitude"]
    box = ((-R - 1.0, R + 1.0), (-R - 1.0, R + 1.0), (-A - 1.0, zhi + 1.0))
    write_data(out / "init.data", scene, pos, vel, box)
    (out / "in.granvib").write_text(input_script(scene, p))
    (out / "scene.toml").write_text(sc.full_scene_text(scene))
    return p


# ------------------------------------------------------------------------------------------
# running
# ------------------------------------------------------------------------------------------
def lmp_binary() -> Path:
    env = os.environ.get("GRANVIB_LMP")
    if env:
        return Path(env)
    from . import build_dir
    return build_dir() / "bin" / "lmp_granvib"


def command(np_: int) -> list[str]:
    lmp = str(lmp_binary())
    base = [lmp, "-in", "in.granvib", "-log", "log.lammps", "-nocite"]
    if np_ > 1:
        return ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np_)] + base
    return base


def run(scene: dict, out: Path, np_: int | None = None, progress: bool = True) -> dict:
    out = Path(out)
    lmp = lmp_binary()
    if not lmp.exists():
        raise SoftError(f"{lmp}: lmp_granvib not built (run tools/build.sh, or set GRANVIB_LMP)")
    p = prepare(scene, out)
    np_ = np_ or scene["soft"]["np"]
    cmd = command(np_)
    (out / "command.txt").write_text(" ".join(shlex.quote(c) for c in cmd) + "\n")
    total = p["neq"] + p["navg"]
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=total, unit="step", desc="lammps", file=sys.stderr,
                       mininterval=1.0, smoothing=0.1)
        except ImportError:
            bar = None
    t0 = time.perf_counter()
    tail: list[str] = []
    with open(out / "screen.txt", "w") as screen:
        proc = subprocess.Popen(cmd, cwd=out, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, bufsize=1, preexec_fn=die_with_parent)
        try:
            last = 0
            for line in proc.stdout:
                screen.write(line)
                tail.append(line)
                if len(tail) > 40:
                    tail.pop(0)
                tok = line.split()
                if bar is not None and tok and tok[0].isdigit() and len(tok) >= 3:
                    try:
                        step = int(tok[0])
                        float(tok[1])
                    except ValueError:
                        continue
                    if step > last:
                        bar.update(step - last)
                        last = step
                        if len(tok) >= 7:
                            bar.set_postfix_str(f"beta {tok[5]}", refresh=False)
            rc = proc.wait()
        except BaseException:      # SIGTERM/SIGINT (see cli.main): stop LAMMPS (mpirun) too
            stop_process(proc, timeout=30)
            raise
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    if rc != 0:
        msg = "".join(line for line in tail if "ERROR" in line) or "".join(tail[-12:])
        raise SoftError(f"lmp_granvib failed (exit {rc}) in {out}; see {out}/log.lammps:\n"
                        + msg.strip())
    summary = collect(scene, out, p, wall, np_)
    return summary


# ------------------------------------------------------------------------------------------
# parsing the outputs
# ------------------------------------------------------------------------------------------
def read_series(path: Path) -> np.ndarray:
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            rows.append([float(x) for x in line.split()])
    return np.array(rows)


def read_chunks(path: Path) -> tuple[list[int], np.ndarray, list[str]]:
    """fix ave/chunk file -> (timesteps, array (blocks, chunks, columns), column names)."""
    names: list[str] = []
    steps, blocks, cur = [], [], None
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                t = line[1:].split()
                if t and t[0] == "Chunk":
                    names = t
                continue
            tok = line.split()
            if not tok:
                continue
            if len(tok) == 3:            # block header: timestep, chunks, total count
                if cur is not None:
                    blocks.append(cur)
                steps.append(int(tok[0]))
                cur = []
                continue
            cur.append([float(x) for x in tok])
    if cur is not None:
        blocks.append(cur)
    return steps, np.array(blocks, dtype=float), names


def block_beta(series: np.ndarray, p: dict) -> tuple[float, float, list[float]]:
    """beta per block from the cumulative ledger at the block boundaries; mean error of blocks."""
    steps = series[:, 0].astype(np.int64)
    i_par, i_perp = 1 + LEDGER.index("E_pp_par"), 1 + LEDGER.index("E_pp_perp")
    bounds = [p["neq"] + k * p["nfreq"] for k in range(p["blocks"] + 1)]
    par, perp = [0.0], [0.0]
    for b in bounds[1:]:
        idx = np.searchsorted(steps, b)
        if idx >= len(steps) or steps[idx] != b:
            return math.nan, math.nan, []
        par.append(series[idx, i_par])
        perp.append(series[idx, i_perp])
    dpar, dperp = np.diff(par), np.diff(perp)
    betas = [-b / a if a != 0 else math.nan for a, b in zip(dpar, dperp)]
    ratio_beta = -(perp[-1]) / par[-1] if par[-1] != 0 else math.nan
    B = len(betas)
    if B < 2:
        return ratio_beta, math.nan, betas
    # ratio estimator error (delta method over blocks)
    x, y = -dperp, dpar
    rb = x.sum() / y.sum()
    resid = x - rb * y
    err = math.sqrt(np.sum(resid ** 2) / (B * (B - 1))) / abs(y.mean())
    return ratio_beta, err, betas


def collect(scene: dict, out: Path, p: dict, wall: float, np_: int) -> dict:
    series = read_series(out / "ledger.dat")
    if series.size == 0:
        raise SoftError(f"{out}/ledger.dat is empty")
    last = series[-1]
    led = {k: float(last[1 + i]) for i, k in enumerate(LEDGER)}
    t = led["time"]
    beta, beta_err, betas = block_beta(series, p)
    Eb = led["E_b"]
    mv2 = series[:, 1 + len(LEDGER):1 + len(LEDGER) + 3].mean(axis=0)
    summary = {
        "engine": "soft",
        "scene": {s: scene[s] for s in sc.SCHEMA},
        "scene_file": scene.get("_meta", {}).get("file"),
        "overrides": scene.get("_meta", {}).get("overrides", []),
        "time": t,
        "t_start": p["neq"] * p["dt"],
        "t_end": (p["neq"] + p["navg"]) * p["dt"],
        "window": p["window"],
        "counts": {"steps_equilibrate": p["neq"], "steps_average": p["navg"],
                   "samples": int(len(series)), "blocks": p["blocks"]},
        "P_b": Eb / t,
        "D_pp": (led["E_pp_par"] + led["E_pp_perp"]) / t,
        "D_pp_par": led["E_pp_par"] / t,
        "D_pp_perp": led["E_pp_perp"] / t,
        "D_pw": led["E_pw"] / t,
        "delta_Phi": led["delta_Phi"],
        "delta_K_par": led["delta_K_par"],
        "delta_K_perp": led["delta_K_perp"],
        "delta_U_elastic": led["delta_U_elastic"],
        "beta": beta,
        "beta_err": beta_err,
        "beta_blocks": betas,
        "beta_wall": -led["E_pw"] / Eb if Eb else math.nan,
        "balance": {"par_residual": led["par_residual"] / abs(Eb) if Eb else math.nan,
                    "perp_residual": led["perp_residual"] / abs(Eb) if Eb else math.nan,
                    "par_residual_abs": led["par_residual"],
                    "perp_residual_abs": led["perp_residual"], "relative_to": "E_b"},
        "base_force_mean": None,
        "T": {"x": float(mv2[0]), "y": float(mv2[1]), "z": float(mv2[2])},
        "ledger_fix": led,
        "soft": {"tc": p["tc"], "tc_wall": p["tc_wall"], "tc_base": p["tc_base"], "dt": p["dt"],
                 "kn_pp": p["kn_pp"], "gamma_pp": p["gamma_pp"],
                 "kn_wall": p["kn_wall"], "kn_base": p["kn_base"], "level": p["level"],
                 "level_file": p["level_file"], "np": np_},
        "performance": {"wall_seconds": wall, "steps": p["neq"] + p["navg"],
                        "steps_per_second": (p["neq"] + p["navg"]) / wall if wall > 0 else None,
                        "atom_steps_per_second":
                            scene["system"]["particles"] * (p["neq"] + p["navg"]) / wall
                            if wall > 0 else None,
                        "np": np_},
    }
    if scene["soft"]["maps"] and (out / "map_T.dat").exists() and (out / "map_P.dat").exists():
        write_maps(scene, out, p)
    res.write_json_atomic(out / "summary.json", summary)
    return summary


def write_maps(scene: dict, out: Path, p: dict) -> None:
    bb = bins(scene)
    _, T, namesT = read_chunks(out / "map_T.dat")
    _, P, namesP = read_chunks(out / "map_P.dat")
    # columns: Chunk Coord1 (z) Coord2 (r) Ncount values...
    nz, nr = bb["nz"], bb["nr"]
    nb = min(len(T), len(P))
    T, P = T[:nb], P[:nb]
    # bin/cylinder coordinates: in this LAMMPS (29Sep2021) Coord1 is the radius and Coord2 the
    # axial position; decide by the number of distinct values when they differ
    c1, c2 = T[0, :, 1], T[0, :, 2]
    if len(np.unique(c1)) == nz and len(np.unique(c2)) == nr and nz != nr:
        zc, rc = c1, c2
    else:
        rc, zc = c1, c2
    cnt_T = T[:, :, 3]                    # mean atoms per sample in the chunk
    mv2 = T[:, :, 4:7]                    # per-atom mean m v_a^2 in the block
    pw = P[:, :, 4:6]                     # mean summed power in the chunk per sample
    r_edges = np.linspace(0.0, bb["rmax"], nr + 1)
    ir = np.clip(np.round(rc / bb["dr"] - 0.5).astype(int), 0, nr - 1)
    vol = math.pi * (r_edges[ir + 1] ** 2 - r_edges[ir] ** 2) * bb["dz"]
    sphere = math.pi / 6.0

    def mean_err(x, axis=0):
        m = x.mean(axis=axis)
        e = x.std(axis=axis, ddof=1) / math.sqrt(x.shape[axis]) if x.shape[axis] > 1 else \
            np.full_like(m, np.nan)
        return m, e

    w = cnt_T.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        Tm = np.where(w[:, None] > 0, (cnt_T[:, :, None] * mv2).sum(axis=0) / w[:, None], np.nan)
        eta_b = cnt_T * sphere / vol
        D_b = pw / vol[None, :, None]
    eta, eta_e = mean_err(eta_b)
    D, D_e = mean_err(D_b)
    _, T_e = mean_err(np.where(cnt_T[:, :, None] > 0, mv2, np.nan))
    cols = {"r": rc, "z": zc, "eta": eta, "T_x": Tm[:, 0], "T_y": Tm[:, 1], "T_z": Tm[:, 2],
            "D_pp_par": D[:, 0], "D_pp_perp": D[:, 1],
            "eta_err": eta_e, "D_pp_par_err": D_e[:, 0], "D_pp_perp_err": D_e[:, 1]}
    order = np.lexsort((zc, rc))
    cols = {k: np.asarray(v)[order] for k, v in cols.items()}
    com = [f"GRANVIB soft engine (LAMMPS): (r, z) maps over t = {p['navg'] * p['dt']:.6g}, "
           f"{p['blocks']} blocks",
           "r, z: bin centres (d; z from the mean base height); eta: packing fraction; "
           "T_a = m <v_a^2> (m g d)",
           "D_pp_par, D_pp_perp: pair-contact power into z / x,y kinetic energy per unit volume "
           "(m g d / (sqrt(d/g) d^3)), attributed half to each atom of a contact",
           "*_err: standard error of the mean over blocks"]
    res.write_profile(out / "profiles_rz.csv", cols, com)
    # reduced profiles: sum over annuli
    zs = np.unique(zc)
    Z = {k: [] for k in res.Z_COLUMNS + ["eta_err", "D_pp_par_err", "D_pp_perp_err"]}
    slab = math.pi * bb["rmax"] ** 2 * bb["dz"]
    for z in zs:
        m = zc == z
        cnt = cnt_T[:, m].sum(axis=1)           # per block
        Z["z"].append(z)
        eb = cnt * sphere / slab
        Z["eta"].append(eb.mean())
        Z["eta_err"].append(eb.std(ddof=1) / math.sqrt(nb) if nb > 1 else math.nan)
        ww = w[m].sum()
        for a, name in enumerate(("T_x", "T_y", "T_z")):
            Z[name].append((w[m] * np.nan_to_num(Tm[m, a])).sum() / ww if ww > 0 else math.nan)
        for a, name in enumerate(("D_pp_par", "D_pp_perp")):
            db = pw[:, m, a].sum(axis=1) / bb["dz"]
            Z[name].append(db.mean())
            Z[name + "_err"].append(db.std(ddof=1) / math.sqrt(nb) if nb > 1 else math.nan)
    com = com[:2] + ["D_pp_par(z), D_pp_perp(z) = 2 pi Int D(r,z) r dr (m g d / (sqrt(d/g) d))",
                     com[3]]
    res.write_profile(out / "profiles_z.csv", {k: np.array(v) for k, v in Z.items()}, com)
