"""The soft engine's inputs: the initial state (the hard engine's, from the scene's seed) as
init.data, and the readable LAMMPS input in.granvib."""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
from pathlib import Path

from . import contract
from . import scene as sc
from .soft_params import SoftError


_KEYWORD_CACHE: dict = {}


def tangential_keyword(lmp: Path | None = None) -> bool:
    """Whether this LAMMPS build's fix granvib/wall and fix granvib/base accept the
    `tangential kt gamma_t mu` keyword (a rough wall or base needs it): a one-atom input with
    each, run for no steps; cached per binary and modification time."""
    if lmp is None:
        from .soft_run import lmp_binary
        lmp = lmp_binary()
    lmp = Path(lmp)
    try:
        key = (str(lmp.resolve()), lmp.stat().st_mtime_ns)
    except OSError:
        return False
    if key in _KEYWORD_CACHE:
        return _KEYWORD_CACHE[key]
    script = "\n".join([
        "units lj", "atom_style sphere", "boundary f f m", "region box block -3 3 -3 3 -1 3",
        "create_box 1 box", "create_atoms 1 single 0 0 1", "comm_modify vel yes",
        "pair_style gran/hooke 1 0 0 0 0 0",
        "pair_coeff * *", "fix base all granvib/base 0.01 1 0.9 1000 tangential 500 1 0.5",
        "fix wall all granvib/wall 2 0.9 1000 tangential 500 1 0.5",
        "fix integrate all nve/sphere", "run 0", ""])
    import tempfile
    with tempfile.TemporaryDirectory(prefix="granvib-kw-") as d:
        (Path(d) / "in.kw").write_text(script)
        try:
            p = subprocess.run([str(lmp), "-in", "in.kw", "-log", "none", "-nocite"], cwd=d,
                               capture_output=True, text=True, timeout=120)
            ok = p.returncode == 0 and "ERROR" not in p.stdout + p.stderr
        except (OSError, subprocess.TimeoutExpired):
            ok = False
    _KEYWORD_CACHE[key] = ok
    return ok


def ledger_columns() -> list[str]:
    """fix granvib/ledger's global vector by name (from its enum in fix_granvib_ledger.h)."""
    return contract.ledger_columns()


# ------------------------------------------------------------------------------------------
# the initial state
# ------------------------------------------------------------------------------------------
def initial_data(scene_file: Path, out: Path) -> Path:
    """init.data in out: the scene's initial state (positions and velocities from its seed) as
    the hard engine generates it (`granvib-edmd SCENE --initial-data FILE`, a LAMMPS data file,
    atom_style sphere, z from the mean base height, with a Velocities section)."""
    from . import hard
    exe = hard.binary()
    if not exe.exists():
        raise SoftError(f"{exe}: granvib-edmd not built; the soft engine takes its initial state "
                        "from it (run tools/build.sh, or set GRANVIB_EDMD)")
    path = out / "init.data"
    cmd = [str(exe), str(scene_file), "--initial-data", str(path)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if p.returncode != 0 or not path.exists():
        msg = (p.stderr.strip() or p.stdout.strip())[-2000:]
        raise SoftError(f"granvib-edmd --initial-data failed (exit {p.returncode}) for "
                        f"{scene_file}" + (f":\n{msg}" if msg else ""))
    return path


# the keys a hard state must share with the soft run it starts (the bed and its driving)
START_KEYS = ("system.particles", "system.geometry", "system.radius", "system.box_x",
              "system.box_y", "system.gravity", "base.waveform", "base.amplitude",
              "base.frequency", "base.restitution", "particle.restitution", "wall.restitution")


def data_time(path: Path) -> float:
    """The time in a GRANVIB data file's comment line (`t = T`)."""
    with open(path) as f:
        title = f.readline()
    m = re.search(r"\bt = ([-+0-9.eE]+|inf|nan)", title)
    if not m:
        raise SoftError(f"{path}: no `t = ...` in its first line: not a data file of "
                        "granvib-edmd")
    return float(m.group(1))


def start_state(scene: dict, hard_dir: Path) -> dict:
    """The state a soft run starts from with --start-from HARD_DIR: the finished hard run's
    final.data, its time t and the base's phase frac(nu t) there (in periods; within 1e-9 of a
    whole period: 0). The hard run's bed and driving must be the scene's (START_KEYS)."""
    hard_dir = Path(hard_dir)
    summ = hard_dir / "summary.json"
    data = hard_dir / "final.data"
    if not hard_dir.is_dir():
        raise SoftError(f"--start-from {hard_dir}: no such run folder")
    if not summ.exists():
        raise SoftError(f"--start-from {hard_dir}: no summary.json: not a finished run")
    s = json.loads(summ.read_text())
    if s.get("engine") != "hard":
        raise SoftError(f"--start-from {hard_dir}: a run of the {s.get('engine')} engine; a soft "
                        "run starts from a hard engine's final state")
    if not data.exists():
        raise SoftError(f"--start-from {hard_dir}: no final.data (the hard engine's final state; "
                        "written by granvib-edmd at the end of a run)")
    hs = s.get("scene", {})
    periodic = contract.geometry(scene) == "periodic"
    for key in START_KEYS:
        sec, name = key.split(".")
        if (name == "radius" and periodic) or (name in ("box_x", "box_y") and not periodic) \
                or (sec == "wall" and periodic):
            continue
        mine = scene[sec][name]
        theirs = hs.get(sec, {}).get(name, sc.SCHEMA[sec][name].default)
        if mine != theirs:
            raise SoftError(f"--start-from {hard_dir}: its {key} = {theirs!r} differs from this "
                            f"scene's {mine!r} (a soft run starts from a hard state of the same "
                            "bed and driving)")
    t = data_time(data)
    nu = scene["base"]["frequency"]
    phase = nu * t - math.floor(nu * t)
    if phase < 1e-9 or phase > 1.0 - 1e-9:
        phase = 0.0
    return {"dir": str(hard_dir.resolve()), "data": str(data.resolve()), "time": t,
            "phase": phase}


def read_data_box(path: Path) -> tuple[dict, float, float]:
    """The data file's box ({'x': (lo, hi), 'y': ..., 'z': ...}) and the lowest and highest
    atom centre z."""
    box = {}
    zs = []
    section = None
    with open(path) as f:
        for line in f:
            t = line.split("#")[0].split()
            if not t:
                continue
            if len(t) == 4 and t[2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
                box[t[2][0]] = (float(t[0]), float(t[1]))
                continue
            if t[0] in ("Atoms", "Velocities", "Masses"):
                section = t[0]
                continue
            if section == "Atoms" and len(t) >= 7:
                zs.append(float(t[6]))
    if set(box) != {"x", "y", "z"} or not zs:
        raise SoftError(f"{path}: not a LAMMPS data file with a box and an Atoms section")
    return box, min(zs), max(zs)


def set_data_box(path: Path, box: dict) -> None:
    """Rewrite the box lines of a data file (the positions are kept)."""
    lines = path.read_text().splitlines(keepends=True)
    out = []
    for line in lines:
        t = line.split("#")[0].split()
        if len(t) == 4 and t[2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            a = t[2][0]
            lo, hi = box[a]
            out.append(f"{lo!r} {hi!r} {a}lo {a}hi\n")
        else:
            out.append(line)
    path.write_text("".join(out))


def simulation_box(scene: dict, data_box: dict, zmin: float, zmax: float) -> dict:
    """The LAMMPS box: a cylinder inside a fixed x-y box of +-(R + 1); a periodic box of exactly
    box_x by box_y from the data file's low corner; z from below the base's lowest position to
    above the highest centre (shrink-wrapped during the run)."""
    A = scene["base"]["amplitude"]
    z = (min(-A - 1.0, zmin - 1.0), zmax + 1.0)
    if contract.geometry(scene) == "periodic":
        x0, y0 = data_box["x"][0], data_box["y"][0]
        return {"x": (x0, x0 + scene["system"]["box_x"]), "y": (y0, y0 + scene["system"]["box_y"]),
                "z": z}
    R = scene["system"]["radius"]
    return {"x": (-R - 1.0, R + 1.0), "y": (-R - 1.0, R + 1.0), "z": z}


# ------------------------------------------------------------------------------------------
# the input script
# ------------------------------------------------------------------------------------------
def input_script(scene: dict, p: dict, box: dict | None = None) -> str:
    """The LAMMPS input for the scene (p = soft_plan.plan(scene); box = the simulation box, whose
    low x, y corner is the origin of the periodic box's x bins); readable, with comments."""
    s = scene
    periodic = contract.geometry(s) == "periodic"
    R = s["system"]["radius"]
    g = s["system"]["gravity"]
    b = s["base"]
    maps = s["soft"]["maps"]
    meta = s.get("_meta", {})
    L = []
    a = L.append
    a("# GRANVIB soft-sphere run, generated by `granvib run --engine soft` from")
    a(f"#   {meta.get('file', '<scene>')}"
      + (f"  --set {' '.join(meta['overrides'])}" if meta.get("overrides") else ""))
    where = (f"periodic box {s['system']['box_x']} x {s['system']['box_y']}" if periodic
             else f"R = {R}")
    a(f"# N = {s['system']['particles']}, {where}, A = {b['amplitude']}, nu = {b['frequency']} "
      f"({b['waveform']}), c = {s['particle']['restitution']}"
      + ("" if periodic else f", c_w = {s['wall']['restitution']}")
      + f", c_b = {b['restitution']}; units d = m = g = 1 (lj)")
    if (p["tc_wall"] == p["tc"] or periodic) and p["tc_base"] == p["tc"]:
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
    if periodic:
        a("boundary        p p m          # periodic in x and y, no side wall; z shrink-wrapped")
    else:
        a("boundary        f f m          # cylinder inside a fixed x-y box; z shrink-wrapped (tall)")
    a("newton          on")
    a("comm_modify     vel yes        # granular pair styles need ghost velocities")
    st = p.get("start_from")
    if st:
        a(f"read_data       init.data      # the hard engine's state at t = {st['time']:.17g}:")
        a(f"#   {st['data']}")
    else:
        a("read_data       init.data      # the scene's initial state (granvib-edmd --initial-data)")
    a("")
    ext = p.get("extended")
    if ext:
        L += pair_lines(ext)
    else:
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
    bt = _tangential_words(ext, "base")
    a(f"fix             base all granvib/base {b['amplitude']} {b['frequency']} "
      f"{b['restitution']} {p['kn_base']:.10g} waveform {b['waveform']} z0 0.0" + bt
      + (f" phase {st['phase']:.17g}   # the base's phase at the hard state's time" if st else ""))
    if not periodic:
        a(f"fix             wall all granvib/wall {R} {s['wall']['restitution']} "
          f"{p['kn_wall']:.10g} center 0.0 0.0" + _tangential_words(ext, "wall"))
    if ext and ext["rough"]:
        a("fix             integrate all nve/sphere   # spins: rough contacts exert torques")
    elif ext and ext["style"] == "granular":
        a("fix             integrate all nve/sphere   # pair granular registers contact torques")
    else:
        a("fix             integrate all nve")
    if ext and ext["groups"]:
        for k, e in enumerate(ext["species"], 1):
            a(f"group           sp_{e['name']} type {k}    # species {e['name']}: d = "
              f"{e['diameter']:g}, m = {e['mass']:g}")
    a("")
    if p.get("snapshot_every"):
        a(f"# snapshots every {p['snapshot_every']} steps (t = {p['snapshot_every'] * p['dt']:.6g},"
          " [run] snapshot_interval) from step 0: the hard engine's columns (OVITO, read_dump)")
        a(f"dump            snap all custom {p['snapshot_every']} snapshots.dump id type x y z "
          "vx vy vz radius" + (" omegax omegay omegaz" if ext and ext["rough"] else ""))
        a('dump_modify     snap time yes sort id format float %.17g')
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
    a("fix             ledger all granvib/ledger base base "
      + ("" if periodic else "wall wall ") + "power power")
    a("variable        mvx2 atom mass*vx*vx")
    a("variable        mvy2 atom mass*vy*vy")
    a("variable        mvz2 atom mass*vz*vz")
    a("variable        mvz atom mass*vz")
    a("compute         mv2 all reduce ave v_mvx2 v_mvy2 v_mvz2")
    a("compute         pz all reduce sum v_mvz     # total z momentum: the base force's impulse")
    ns = p["sample_every"]
    led = " ".join(f"f_ledger[{k}]" for k in range(1, len(ledger_columns()) + 1))
    more = ""
    if ext:
        a("# spin: I |omega|^2 / 3 per atom (erotate/sphere/atom is I omega^2 / 2, I = 0.4 m r^2)")
        a("compute         erot all erotate/sphere/atom")
        a("variable        trot atom 2.0*c_erot/3.0")
        a("compute         trot all reduce ave v_trot")
        more = " c_trot"
        for k, e in enumerate(ext["species"], 1):
            if not ext["groups"]:
                break
            g = f"sp_{e['name']}"
            a(f"compute         mv2_{k} {g} reduce ave v_mvx2 v_mvy2 v_mvz2 v_trot")
            more += f" c_mv2_{k}[1] c_mv2_{k}[2] c_mv2_{k}[3] c_mv2_{k}[4]"
    a(f"fix             series all ave/time {ns} 1 {ns} {led} c_mv2[1] c_mv2[2] c_mv2[3] c_pz"
      f"{more} &")
    a('                file ledger.dat format " %.17g"')
    if maps:
        bb = contract.bins(s)
        lat = bb["lateral"]
        # bound at half a bin below the last edge: LAMMPS then makes exactly n bins of the width
        ztop = (bb["nz"] - 0.5) * bb["dz"]
        a("")
        if periodic:
            x0 = (box or {"x": (0.0, 0.0)})["x"][0]
            a(f"# (x, z) maps: {bb['nr']} slabs of dx = {bb['dr']:.6g} from the box's low edge "
              f"x = {x0:.10g} (the last truncated at box_x = {bb['L']:.6g}), {bb['nz']} layers of "
              f"dz = {bb['dz']:.6g} from z = 0 (mean base height)")
            chunk = (f"chunk/atom bin/2d x {x0:.17g} {bb['dr']:.17g} z 0.0 {bb['dz']:.17g} "
                     f"bound x {x0:.17g} {x0 + (bb['nr'] - 0.5) * bb['dr']:.17g} "
                     f"bound z 0.0 {ztop:.17g} discard yes units box")
        else:
            a(f"# (r, z) maps: {bb['nr']} annuli of dr = {bb['dr']:.6g} (the last truncated at "
              f"R = {bb['L']:.6g}), {bb['nz']} layers of dz = {bb['dz']:.6g} from z = 0 (mean "
              "base height)")
            chunk = (f"chunk/atom bin/cylinder z 0.0 {bb['dz']:.17g} 0.0 0.0 0.0 "
                     f"{bb['nr'] * bb['dr']:.17g} {bb['nr']} bound z 0.0 {ztop:.17g} discard "
                     "yes units box")
        a(f"# one output per block ({p['blocks']} blocks of {p['nfreq']} steps); {lat} bins "
          "slowest, z fastest")
        nrep = p["nfreq"] // ns
        pe = p["power_every"]
        a("# two identical binnings: the two averages sample at different cadences")
        a(f"compute         binsT all {chunk}")
        a(f"compute         binsP all {chunk}")
        if ext:
            a("compute         rad all property/atom radius")
            a("variable        vol atom 4.0*PI/3.0*c_rad^3   # each atom's own volume")
            a(f"fix             mapT all ave/chunk {ns} {nrep} {p['nfreq']} binsT v_mvx2 v_mvy2 "
              "v_mvz2 v_trot v_vol norm all file map_T.dat format \" %.17g\"")
        else:
            a(f"fix             mapT all ave/chunk {ns} {nrep} {p['nfreq']} binsT v_mvx2 v_mvy2 "
              "v_mvz2 norm all file map_T.dat format \" %.17g\"")
        a(f"fix             mapP all ave/chunk {pe} {p['nfreq'] // pe} {p['nfreq']} binsP "
          "c_power[1] c_power[2] norm none file map_P.dat format \" %.17g\"")
        if ext and ext["groups"]:
            a(f"# one z profile per species (its atoms only): {bb['nz']} layers of dz = "
              f"{bb['dz']:.6g}")
            for k, e in enumerate(ext["species"], 1):
                g = f"sp_{e['name']}"
                a(f"compute         binsS_{k} {g} chunk/atom bin/1d z 0.0 {bb['dz']:.17g} bound z "
                  f"0.0 {ztop:.17g} discard yes units box")
                a(f"fix             mapS_{k} {g} ave/chunk {ns} {nrep} {p['nfreq']} binsS_{k} "
                  f"v_mvx2 v_mvy2 v_mvz2 v_trot norm all file map_S_{k}.dat format \" %.17g\"")
    else:
        a("# no maps asked for ([soft] maps = false): no chunk binning")
    a("")
    a("thermo_style    custom step time atoms ke f_ledger[2] f_ledger[12] f_ledger[13]")
    a("thermo_modify   lost error norm no flush yes   # (thermo_style resets these)")
    a(f"run             {p['navg']}")
    a("")
    return "\n".join(L)


def pair_lines(ext: dict) -> list[str]:
    """The pair style of a rough or polydisperse bed: gran/hooke/history for one species with
    one contact (global k_n, k_t, gamma_n, gamma_t, mu), pair granular with one pair_coeff per
    pair of types otherwise (hooke k_n gamma_n, damping mass_velocity: the force
    k_n delta - m_eff gamma_n v_n, as gran/hooke; tangential linear_history k_t x_gamma_t mu,
    x_gamma_t = gamma_t / gamma_n, or linear_nohistory 0 0 for a smooth pair)."""
    L = []
    rows = ext["pairs"]
    if ext["style"] == "gran/hooke/history":
        r = rows[0]
        L.append("# rough spheres: normal spring-dashpot (t_c, c) and the history tangential "
                 "spring-dashpot")
        L.append(f"# (k_t, gamma_t) of granvib.physics.tangential_spring_dashpot for beta_0 = "
                 f"{r['beta0']:g}, capped at mu |F_n|, mu = {r['mu']:g} (doc/rough.md)")
        L.append(f"pair_style      gran/hooke/history {r['kn']:.10g} {r['kt']:.10g} "
                 f"{r['gamma_n']:.10g} {r['gamma_t']:.10g} {r['mu']:.10g} 1")
        L.append("pair_coeff      * *")
        return L
    L.append("# one pair_coeff per pair of species: the contact time t_c and the pair's "
             "restitution held fixed")
    L.append("# (k_n = m_eff (pi^2 / t_c^2 + gamma_n^2 / 4), m_eff = m_i m_j / (m_i + m_j)); a "
             "rough pair's")
    L.append("# tangential spring-dashpot from its beta_0 (granvib.physics, doc/rough.md)")
    L.append("pair_style      granular")
    for r in rows:
        if r["rough"]:
            xg = r["gamma_t"] / r["gamma_n"] if r["gamma_n"] > 0 else 0.0
            tang = f"tangential linear_history {r['kt']:.10g} {xg:.10g} {r['mu']:.10g}"
        else:
            tang = "tangential linear_nohistory 0.0 0.0"
        L.append(f"pair_coeff      {r['i']} {r['j']} hooke {r['kn']:.10g} {r['gamma_n']:.10g} "
                 f"damping mass_velocity {tang}   # c = {r['c']:g}, m_eff = {r['meff']:.6g}"
                 + (f", mu = {r['mu']:g}, beta_0 = {r['beta0']:g}" if r["rough"] else ""))
    return L


def _tangential_words(ext: dict | None, what: str) -> str:
    t = (ext or {}).get(what)
    if not t:
        return ""
    return f" tangential {t['kt']:.10g} {t['gamma_t']:.10g} {t['mu']:.10g}"


def extended_model(scene: dict, p: dict, lmp: Path | None = None) -> dict | None:
    """The rough and polydisperse part of the input (None for one smooth species: the smooth
    input): the species (one atom type each), the pair style and its per-pair coefficients
    (soft_params.pair_table), the wall's and base's `tangential` words. Refuses what this
    LAMMPS build or the soft model cannot do, each with its own message."""
    from . import soft_params as spm
    if not spm.needs_extended_model(scene):
        return None
    spm.check_extended(scene)
    rows = spm.pair_table(scene, p["tc"])
    species = spm.species_list(scene)
    mono = len(species) == 1 and not scene.get("species_pair")
    style = "gran/hooke/history" if mono and rows[0]["rough"] else "granular"
    if style == "granular":
        for r in rows:
            if r["rough"] and r["gamma_n"] == 0.0 and r["gamma_t"] > 0.0:
                raise SoftError(f"{r['where']}: restitution 1 with tangential restitution "
                                f"{r['beta0']:g}: pair granular damps the tangential contact in "
                                "proportion to the normal damping, which is 0 for c = 1; give "
                                "this pair a restitution below 1, or tangential_restitution "
                                "<= 0 or 1")
    ext = {"species": species, "groups": bool(scene.get("species")), "pairs": rows,
           "style": style, "rough": any(r["rough"] for r in rows)}
    periodic = contract.geometry(scene) == "periodic"
    for what, tc in (("wall", p["tc_wall"]), ("base", p["tc_base"])):
        if what == "wall" and periodic:
            continue
        t = spm.boundary_tangential(scene, what, tc)
        if t is not None:
            if not tangential_keyword(lmp):
                raise SoftError(f"{what}.friction = {t['mu']:g}, {what}.tangential_restitution "
                                f"= {t['beta0']:g}: a rough {what} needs fix granvib/{what}'s "
                                "`tangential kt gamma_t mu` keyword, which this LAMMPS build "
                                f"({lmp or 'lmp_granvib'}) does not accept; rebuild GRANVIB "
                                f"with it, or make the {what} smooth ({what}.friction = 0)")
            ext[what] = t
            ext["rough"] = True
    return ext


def data_species(path: Path) -> dict[int, tuple[int, float, float]]:
    """Per atom id of a data file (atom_style sphere): (type, diameter, density)."""
    out = {}
    section = None
    with open(path) as f:
        for line in f:
            t = line.split("#")[0].split()
            if not t:
                continue
            if t[0] in ("Atoms", "Velocities", "Masses"):
                section = t[0]
                continue
            if section == "Atoms" and len(t) >= 7:
                out[int(t[0])] = (int(t[1]), float(t[2]), float(t[3]))
    return out


def check_data_species(scene: dict, path: Path) -> None:
    """The data file's types, diameters and masses (density pi d^3 / 6) are the scene's
    [[species]]: one type per species, its count, diameter and mass."""
    from . import soft_params as spm
    sp = spm.species_list(scene)
    atoms = data_species(path)
    for k, e in enumerate(sp, 1):
        mine = [a for a in atoms.values() if a[0] == k]
        if len(mine) != e["count"]:
            raise SoftError(f"{path}: {len(mine)} atoms of type {k}; the scene's species "
                            f"{e['name'] or '(one kind)'} has {e['count']} (the initial state "
                            "must come from a granvib-edmd that writes the species as types)")
        for (_, d, rho) in mine:
            m = rho * math.pi * d ** 3 / 6.0
            if abs(d - e["diameter"]) > 1e-9 * e["diameter"] or \
                    abs(m - e["mass"]) > 1e-9 * e["mass"]:
                raise SoftError(f"{path}: an atom of type {k} with diameter {d:g} and mass "
                                f"{m:g}; the species {e['name']} has {e['diameter']:g} and "
                                f"{e['mass']:g}")
    extra = {a[0] for a in atoms.values()} - set(range(1, len(sp) + 1))
    if extra:
        raise SoftError(f"{path}: atom types {sorted(extra)} beyond the scene's {len(sp)} "
                        "species")


def _data_types(path: Path, n: int) -> None:
    """The data file's `N atom types` line set to n (the species' count)."""
    lines = path.read_text().splitlines(keepends=True)
    for k, line in enumerate(lines):
        t = line.split()
        if len(t) == 3 and t[1:] == ["atom", "types"]:
            lines[k] = f"{n} atom types\n"
            break
    path.write_text("".join(lines))


def prepare(scene: dict, out: Path, p: dict) -> dict:
    """Write scene.toml, init.data and in.granvib into out; returns the simulation box. With
    p["start_from"] (start_state) init.data is that hard run's final.data."""
    out.mkdir(parents=True, exist_ok=True)
    scene_file = out / "scene.toml"
    scene_file.write_text(sc.full_scene_text(scene))
    if p.get("start_from"):
        data = out / "init.data"
        shutil.copyfile(p["start_from"]["data"], data)
    else:
        data = initial_data(scene_file, out)
    if p.get("extended"):
        check_data_species(scene, data)
        _data_types(data, len(p["extended"]["species"]))
    data_box, zmin, zmax = read_data_box(data)
    box = simulation_box(scene, data_box, zmin, zmax)
    set_data_box(data, box)
    (out / "in.granvib").write_text(input_script(scene, p, box))
    return box
