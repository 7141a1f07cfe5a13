"""`granvib crosscheck IN.lammps`: a user's LAMMPS script against the hard engine from the state at
the start of its ledger window: the shipped small example and scripts written here (their own
variables, region, create_atoms, pair granular hooke; rough gran/hooke/history; two sizes with
per-type pair_coeff; a base not at phase 0), each refusal with its message, the restitution and
the tangential restitution measured by LAMMPS against the exact relations, the overlap
resolution, and the round trip hard state -> data file -> read_data (LAMMPS) -> the same
positions and velocities."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granvib import hard, physics, repo_root, soft_run
from granvib import crosscheck_contact as ccc
from granvib import crosscheck_script as ccs
from granvib import crosscheck_state as cst

ROOT = repo_root()
LMP = soft_run.lmp_binary()
EDMD = hard.binary()
need_bins = pytest.mark.skipif(not (LMP.exists() and EDMD.exists()),
                               reason="lmp_granvib or granvib-edmd not built")


def granvib(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "granvib", *map(str, args)],
                          capture_output=True, text=True, timeout=900, cwd=cwd)


# a user-style script: its own names, its own fill, pair granular hooke (exact restitution),
# a base clock of 8000 steps per period (nu dt = 1/8000), the ledger after whole periods
TC = 5e-3
C_PP, C_W, C_B = 0.9, 0.7, 0.85


def fresh_script(n_equil_periods=2, n_window_periods=4, extra="", pair=None, nfill=120):
    kn_pp, g_pp = physics.spring_dashpot(C_PP, TC, 0.5)
    kn_w, _ = physics.spring_dashpot(C_W, TC, 1.0)
    kn_b, _ = physics.spring_dashpot(C_B, TC, 1.0)
    pair = pair or (f"pair_style granular\npair_coeff * * hooke {kn_pp!r} {g_pp!r} damping "
                    "mass_velocity tangential linear_nohistory 0.0 0.0")
    return f"""# a shaken column of my own
variable  drum_radius  index 4.0
variable  shake_amp    index 0.3
variable  shake_freq   index 1.25
variable  step_len     index 1.0e-4
variable  warm_steps   equal {8000 * n_equil_periods}
variable  meas_steps   equal {8000 * n_window_periods}

units       lj
atom_style  sphere
boundary    f f m
comm_modify vel yes
region      tank block -5 5 -5 5 -1 40 units box
create_box  1 tank
region      column cylinder z 0 0 3.0 1.3 30 units box
lattice     sc 0.7
create_atoms 1 region column
group       surplus id > {nfill}
delete_atoms group surplus
set         group all diameter 1.0
set         group all density 1.909859317102744
velocity    all create 2.0 87287 loop geom

{pair}
neighbor    0.3 bin
neigh_modify delay 0 every 1 check yes
timestep    ${{step_len}}

fix  move   all nve/sphere
fix  down   all gravity 1.0 vector 0 0 -1
fix  floor  all granvib/base ${{shake_amp}} ${{shake_freq}} {C_B} {kn_b!r} z0 0.5
fix  drum   all granvib/wall ${{drum_radius}} {C_W} {kn_w!r} center 0.2 -0.1
{extra}
thermo 4000
run    ${{warm_steps}}

compute  pp all granvib/power
fix  book all granvib/ledger base floor wall drum power pp
thermo_style custom step ke f_book[2] f_book[12]
run    ${{meas_steps}}
"""


# a rough pair contact: gran/hooke/history with beta_0 = 0.4 at t_c (exact), mu = 0.3
MU, BETA0 = 0.3, 0.4


def rough_pair(beta0=BETA0, mu=MU):
    kn, gn = physics.spring_dashpot(C_PP, TC, 0.5)
    kt, gt = physics.tangential_spring_dashpot(beta0, TC, 0.5)
    return f"pair_style gran/hooke/history {kn!r} {kt!r} {gn!r} {gt!r} {mu} 1\npair_coeff * *"


# two sizes: type 2 of diameter 1.5 and mass 1.5^3 (the same density), its own pair_coeff
# per pair of types (pair granular hooke: restitution 0.9, 0.85, 0.8 at t_c = TC each)
D2, M2 = 1.5, 3.375
C_PAIRS = {(1, 1): 0.9, (1, 2): 0.85, (2, 2): 0.8}


def bidisperse_script(n_equil_periods=2, n_window_periods=4, nfill=120, n_large=30):
    masses = {1: 1.0, 2: M2}
    lines = ["pair_style granular"]
    for (i, j), c in C_PAIRS.items():
        meff = masses[i] * masses[j] / (masses[i] + masses[j])
        kn, g = physics.spring_dashpot(c, TC, meff)
        lines.append(f"pair_coeff {i} {j} hooke {kn!r} {g!r} damping mass_velocity tangential "
                     "linear_nohistory 0.0 0.0")
    s = fresh_script(n_equil_periods, n_window_periods, pair="\n".join(lines), nfill=nfill)
    s = _swap(s, "create_box  1 tank", "create_box  2 tank")
    s = _swap(s, "lattice     sc 0.7", "lattice     sc 0.25")
    s = _swap(s, "velocity    all create", f"set         atom 1*{n_large} type 2\n"
              f"set         type 2 diameter {D2}\nset         type 2 density 1.909859317102744\n"
              "velocity    all create")
    return s


def write(tmp_path, text, name="in.mine"):
    p = tmp_path / name
    p.write_text(text)
    return p


# ------------------------------------------------------------------------------------------
# refusals from reading the script (no LAMMPS run)
# ------------------------------------------------------------------------------------------
FIX_LINE = "fix  drum   all granvib/wall"
REFUSALS = [
    ("addforce", "fix push all addforce 0.1 0 0", "fix addforce: another force"),
    ("viscous", "fix drag all viscous 0.5", "fix viscous: another force"),
    ("spring", "fix tie all spring tether 1.0 0 0 5 0", "fix spring: another force"),
    ("setforce", "fix hold all setforce 0 0 NULL", "fix setforce: another force"),
    ("wall_gran", "fix w2 all wall/gran hooke 1e5 NULL 10 NULL 0 0 zplane 0 NULL",
     "fix wall/gran: another wall"),
    ("wall_gran_region", "region cyl cylinder z 0 0 4 0 40 side in\n"
     "fix w3 all wall/gran/region hooke 1e5 NULL 10 NULL 0 0 region cyl",
     "fix wall/gran/region: another wall"),
    ("wall_region", "region cyl cylinder z 0 0 4 0 40 side in\n"
     "fix w4 all wall/region cyl lj93 1 1 1", "fix wall/region: another wall"),
    ("deform", "fix grow all deform 1 x erate 0.01", "fix deform: a deforming box"),
    ("gravity_variable", "unfix down\nvariable gz equal 1+0.1*sin(time)\n"
     "fix g2 all gravity v_gz vector 0 0 -1",
     "time-dependent gravity"),
    ("bonds", "bond_style harmonic", "bond_style: bonds"),
    ("langevin", "fix heat all langevin 1 1 1 4828", "fix langevin: another force"),
    ("pour", "fix more all pour 10 1 4767 region column", "inserts or removes particles"),
]


@pytest.mark.parametrize("name,line,message", REFUSALS, ids=[r[0] for r in REFUSALS])
def test_refusal_of_a_fix(tmp_path, name, line, message):
    p = write(tmp_path, fresh_script(extra=line))
    r = granvib("crosscheck", p, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr + r.stdout
    assert message in r.stderr, r.stderr
    assert not (tmp_path / "out" / "screen.txt").exists()       # refused before LAMMPS


def _swap(text, old, new):
    assert old in text
    return text.replace(old, new)


SCRIPT_REFUSALS = [
    ("jkr", lambda s: _swap(s, "hooke ", "jkr 1e5 0.3 0.3 0.1 ").replace(
        "damping mass_velocity", "damping mass_velocity"), "a cohesive contact"),
    ("dmt", lambda s: _swap(s, "hooke ", "dmt 1e5 0.3 0.3 0.1 "), "a cohesive contact"),
    ("rolling", lambda s: _swap(s, "linear_nohistory 0.0 0.0",
                                "linear_nohistory 0.0 0.0 rolling sds 1e3 1e2 0.1"),
     "pair granular rolling sds: rolling resistance; the hard engine's rough spheres have no "
     "rolling resistance"),
    ("twisting", lambda s: _swap(s, "linear_nohistory 0.0 0.0",
                                 "linear_nohistory 0.0 0.0 twisting marshall"),
     "pair granular twisting marshall: twisting resistance; the hard engine's rough spheres "
     "have no twisting resistance"),
    ("friction_under_fix_nve", lambda s: _swap(
        _swap(s, s[s.index("pair_style"):s.index("neighbor")], rough_pair() + "\n"),
        "fix  move   all nve/sphere", "fix  move   all nve"),
     "fix nve with tangential friction"),
    ("gran_pair_coeff_per_type", lambda s: _swap(
        s, s[s.index("pair_style"):s.index("neighbor")], rough_pair() + "\npair_coeff 1 1\n"),
     "takes one pair_coeff * * (its coefficients are the pair_style's)"),
    ("base_keyword_unknown", lambda s: _swap(s, "z0 0.5", "z0 0.5 wiggle 2"),
     "keyword wiggle of fix granvib/base: the crosscheck knows waveform, z0, phase and "
     "tangential"),
    ("wall_tangential_short", lambda s: _swap(s, "center 0.2 -0.1", "center 0.2 -0.1 tangential "
                                              "100 1"),
     "keyword tangential of fix granvib/wall needs kt gamma_t mu"),
    ("ellipsoid", lambda s: _swap(s, "atom_style  sphere", "atom_style  ellipsoid"),
     "non-spherical particles"),
    ("bond_atom_style", lambda s: _swap(s, "atom_style  sphere", "atom_style  bond"),
     "bonds"),
    ("change_box_in_window", lambda s: _swap(s, "thermo_style custom",
                                             "change_box all z final -1 50\nthermo_style custom"),
     "change_box inside the ledger's window"),
    ("no_ledger", lambda s: _swap(s, "fix  book all granvib/ledger base floor wall drum power pp",
                                  ""), "no fix granvib/ledger in the script"),
    ("two_ledgers", lambda s: s + "fix  book2 all granvib/ledger base floor wall drum power pp\n"
     "run 100\n", "a second fix granvib/ledger"),
    ("base_keyword", lambda s: _swap(s, f"{C_B} ", f"{C_B} ").replace(
        "fix  floor  all granvib/base ${shake_amp} ${shake_freq}",
        "fix  floor  all granvib/base ${shake_amp} ${shake_freq}", 1) + "", None),
    ("sine_of_unknown_waveform", lambda s: s.replace(
        "fix  floor  all granvib/base", "fix  floor  all granvib/base").replace(
        "\nfix  drum", " waveform square\nfix  drum", 1), "waveform square"),
    ("amplitude_out_of_schema", lambda s: s.replace("index 0.3", "index -0.3", 1),
     "a base or wall the scene schema cannot express"),
    ("loop", lambda s: s + "label again\nnext i\njump SELF again\n", "control flow"),
    ("lj_pair", lambda s: _swap(s, s[s.index("pair_style"):s.index("neighbor")],
                                "pair_style lj/cut 2.5\npair_coeff * * 1 1\n"),
     "pair_style lj/cut: not a granular contact"),
    ("no_window", lambda s: s.replace("variable  meas_steps   equal 32000",
                                      "variable  meas_steps   equal 100"),
     "at least 2 whole base periods"),
    ("run_every", lambda s: s.replace("run    ${meas_steps}",
                                      'run    ${meas_steps} every 100 "print hi"'),
     "run ... every"),
    ("neigh_exclude", lambda s: s.replace(
        "neigh_modify delay 0 every 1 check yes",
        "neigh_modify delay 0 every 1 check yes exclude type 1 1"),
     "neigh_modify exclude"),
    ("ledger_in_include", lambda s: s.replace(
        "fix  book all granvib/ledger base floor wall drum power pp", "include ledger.inc"),
     "the ledger is defined in an included file"),
    ("velocity_in_window", lambda s: _swap(s, "thermo_style custom",
                                           "velocity all scale 1.0\nthermo_style custom"),
     "velocity inside the ledger's window"),
]


@pytest.mark.parametrize("name,edit,message", [r for r in SCRIPT_REFUSALS if r[2]],
                         ids=[r[0] for r in SCRIPT_REFUSALS if r[2]])
def test_refusal_of_a_script(tmp_path, name, edit, message):
    (tmp_path / "ledger.inc").write_text("fix  book all granvib/ledger base floor wall drum power "
                                         "pp\n")
    p = write(tmp_path, edit(fresh_script()))
    r = granvib("crosscheck", p, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr + r.stdout
    assert message in r.stderr, r.stderr
    assert not (tmp_path / "out" / "screen.txt").exists()


def test_the_fresh_script_reads_cleanly():
    """The reader substitutes index and equal variables and ${...} as LAMMPS does."""
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "in.mine"
        p.write_text(fresh_script())
        spec = ccs.analyze(ccs.read_script(p, {"shake_freq": "1.25"}))
    assert spec["base"]["amplitude"] == 0.3 and spec["base"]["frequency"] == 1.25
    assert spec["wall"]["radius"] == 4.0 and spec["dt"] == 1e-4
    assert spec["run_total"] == 32000 and spec["pair"]["exact"]
    e, tc = physics.restitution(spec["pair"]["kn"], spec["pair"]["gamma_n"], 0.5)
    assert abs(e - C_PP) < 1e-12 and abs(tc - TC) < 1e-12


# ------------------------------------------------------------------------------------------
# refusals that need the run (the state at the window's start)
# ------------------------------------------------------------------------------------------
@need_bins
def test_refusal_atoms_outside_the_groups(tmp_path):
    """Atoms that nothing integrates (held in place) may lie outside the GRANVIB groups for
    LAMMPS; the hard engine moves every particle: refused, naming the group and the counts."""
    s = fresh_script(n_equil_periods=1, n_window_periods=2)
    s = s.replace("fix  move   all nve/sphere", "group low id <= 60\nfix  move   low nve/sphere")
    for f in ("fix  down   all", "fix  floor  all", "fix  drum   all", "fix  book all",
              "compute  pp all"):
        s = s.replace(f, f.replace("all", "low"))
    r = granvib("crosscheck", write(tmp_path, s), "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr + r.stdout
    assert "group low of the ledger fix holds 60 of the 120 atoms" in r.stderr, r.stderr


@need_bins
def test_refusal_several_sizes_in_one_type(tmp_path):
    s = fresh_script(n_equil_periods=1, n_window_periods=2)
    s = s.replace("set         group all density", "set         atom 1*10 diameter 0.9\n"
                  "set         group all density")
    r = granvib("crosscheck", write(tmp_path, s), "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr + r.stdout
    assert ("atom type 1: 120 atoms with diameters 0.9 ... 1 and masses 0.729 ... 1: the hard "
            "engine's species are the atom types, each of one diameter and one mass") \
        in r.stderr, r.stderr


def test_species_of_the_atom_types():
    """Types -> species: the d = m = 1 type first, counts, one size per type; refused without a
    unit type."""
    d = {"type": np.array([2, 1, 2, 2, 1.0]), "radius": np.array([0.5, 0.75, 0.5, 0.5, 0.75]),
         "mass": np.array([1.0, 3.375, 1.0, 1.0, 3.375])}
    sp = cst.species_of(d)
    assert [(x["type"], x["count"], x["diameter"], x["mass"]) for x in sp] == [
        (2, 3, 1.0, 1.0), (1, 2, 1.5, 3.375)]
    assert list(cst.radii_of(d, sp)) == [0.5, 0.75, 0.5, 0.5, 0.75]
    d["radius"] = np.array([0.6, 0.75, 0.6, 0.6, 0.75])
    with pytest.raises(ccs.Refusal, match=r"atom types 1 \(d = 1.5, m = 3.375\), 2 \(d = 1.2, "
                       r"m = 1\): the hard engine's units are d = m = 1 of its first species"):
        cst.species_of(d)


def test_the_wall_tangential_keyword_maps_to_beta0():
    """fix granvib/wall ... tangential kt gamma_t mu: beta_0 of a sticking contact over the wall's
    contact time (the inverse of the soft engine's tangential_spring_dashpot with m_eff = m); one
    beta_0 for every species when gamma_t = 0, refused when gamma_t > 0 damps them apart."""
    c, kn = 0.7, 2.0e5
    tc = math.sqrt((math.pi ** 2 + math.log(c) ** 2) / kn)
    kt, gt = physics.tangential_spring_dashpot(0.5, tc, 1.0)
    unit = [{"mass": 1.0}]
    w = ccc.wall_tangential({"tangential": {"kt": kt, "gamma_t": gt, "mu": 0.2}}, c, kn, unit,
                            "fix granvib/wall")
    assert abs(w["tangential_restitution"] - 0.5) < 1e-12 and w["friction"] == 0.2
    kt0, _ = physics.tangential_spring_dashpot(-0.3, tc, 1.0)
    two = [{"mass": 1.0}, {"mass": 3.375}]
    w = ccc.wall_tangential({"tangential": {"kt": kt0, "gamma_t": 0.0, "mu": 0.2}}, c, kn, two,
                            "fix granvib/wall")
    assert abs(w["tangential_restitution"] + 0.3) < 1e-12
    with pytest.raises(ccs.Refusal, match="its sticking tangential restitution differs between "
                       "the species"):
        ccc.wall_tangential({"tangential": {"kt": kt, "gamma_t": gt, "mu": 0.2}}, c, kn, two,
                            "fix granvib/wall")
    assert ccc.wall_tangential({}, c, kn, unit, "w")["source"] == "smooth"


def test_the_script_reader_parses_friction_and_the_tangential_keywords():
    import tempfile
    s = fresh_script(pair=rough_pair())
    s = _swap(s, "center 0.2 -0.1", "center 0.2 -0.1 tangential 1000 5 0.25")
    s = _swap(s, "z0 0.5", "z0 0.5 tangential 2000 0 0.5")
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "in.mine"
        p.write_text(s)
        spec = ccs.analyze(ccs.read_script(p))
    e = spec["pair"]["entries"][0]
    kt, gt = physics.tangential_spring_dashpot(BETA0, TC, 0.5)
    assert (e["kt"], e["gamma_t"], e["mu"]) == (kt, gt, MU) and e["tangential_exact"]
    assert spec["wall"]["tangential"] == {"kt": 1000.0, "gamma_t": 5.0, "mu": 0.25}
    assert spec["base"]["tangential"] == {"kt": 2000.0, "gamma_t": 0.0, "mu": 0.5}
    # LAMMPS' defaults: kt NULL = 2/7 kn, gamma_t NULL = gamma_n / 2, dampflag 0: no damping
    pr = ccs.parse_pair(ccs.Command("x", 1, "pair_style gran/hooke/history 7e4 NULL 50 NULL "
                                    "0.5 1".split(), ""), [ccs.Command("x", 2, ["pair_coeff", "*",
                                                                                "*"], "")])
    assert pr["entries"][0]["kt"] == 2e4 and pr["entries"][0]["gamma_t"] == 25.0
    pr = ccs.parse_pair(ccs.Command("x", 1, "pair_style gran/hooke 7e4 NULL 50 NULL 0.5 "
                                    "0".split(), ""), [ccs.Command("x", 2, ["pair_coeff", "*",
                                                                            "*"], "")])
    assert pr["entries"][0]["kt"] == 0.0 and pr["entries"][0]["gamma_t"] == 0.0
    for pat, t, hit in (("*", 3, True), ("2*", 1, False), ("*2", 2, True), ("1*3", 4, False),
                        ("2", 2, True)):
        assert ccs.type_matches(pat, t) is hit, (pat, t)


def test_pair_contact_exact_and_measured_tangential_restitution():
    """gran/hooke/history: beta_0 from the sticking relation, exactly the one the soft engine
    inverts; the same contact measured by LAMMPS in oblique sticking collisions at tan psi =
    mu / 2 gives it within the attractive tail's slip (doc/rough.md: +4 % at small angles);
    pair granular per type pair, m_eff = m_i m_j / (m_i + m_j)."""
    spec = {"pair": ccs.parse_pair(ccs.Command("x", 1, rough_pair().split("\n")[0].split(), ""),
                                   [ccs.Command("x", 2, ["pair_coeff", "*", "*"], "")]),
            "dt": 1e-4}
    spec["pair"]["lines"] = rough_pair().split("\n")
    pos = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.2]])
    c = ccc.pair_contact(spec, pos, np.zeros((2, 3)), 1.0)
    assert c["tangential_source"] == "exact" and abs(c["tangential_restitution"] - BETA0) < 1e-12
    assert c["friction"] == MU and abs(c["restitution"] - C_PP) < 1e-12
    m = ccc.measure_cases(spec["pair"]["lines"], 1e-4, [
        {"ta": 1, "tb": 1, "da": 1.0, "db": 1.0, "ma": 1.0, "mb": 1.0, "vn": v, "ut": 0.5 * MU * v}
        for v in (0.3, 1.0, 3.0)], 1)
    for e, b in zip(m["e"], m["beta"]):
        assert abs(e - C_PP) < 5e-3 and 0.39 < b < 0.43, (e, b)
    # the same contact with limit_damping: not exact, measured (its spread reported)
    spec["pair"]["entries"][0].update(normal_exact=False, tangential_exact=False)
    c = ccc.pair_contact(spec, pos, np.array([[0, 0, 0.5], [0, 0, -0.5]]), 1.0)
    assert c["source"] == "measured" and c["tangential_source"] == "measured"
    assert 0.39 < c["tangential_restitution"] < 0.43 and c["tangential_spread"] >= 0
    assert len(c["tangential_per_speed"]["beta"]) >= 2


@need_bins
def test_a_base_phase_is_mapped(tmp_path):
    """The ledger defined a quarter period early: the base at phase 3/4 (its bottom); the hard
    run starts there ([base] phase = 0.75) from the state, every atom above the base."""
    s = fresh_script(n_equil_periods=1, n_window_periods=2).replace(
        "variable  warm_steps   equal 8000", "variable  warm_steps   equal 6000")
    r = granvib("crosscheck", write(tmp_path, s), "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(tmp_path / "out")
    assert abs(cc["window"]["base_phase"] + 0.25) < 1e-9
    assert abs(cc["hard"]["scene"]["base"]["phase"] - 0.75) < 1e-9
    assert "base phase there -2.50e-01 periods" in r.stdout
    assert cc["verdict"]["verdict"] == "agree", r.stdout


# ------------------------------------------------------------------------------------------
# pieces
# ------------------------------------------------------------------------------------------
def test_overlap_resolution_moves_little_and_leaves_none():
    rng = np.random.default_rng(3)
    spec = {"wall": {"radius": 3.0, "center": (0.0, 0.0)}, "base": {"z0": 0.0}}
    g = np.array([[x, y, z] for x in np.arange(-2, 2.1, 0.98) for y in np.arange(-2, 2.1, 0.98)
                  for z in np.arange(0.49, 3, 0.98) if x * x + y * y < 2.4 ** 2])
    pos = g + rng.normal(0, 0.003, g.shape)
    before = cst.overlaps(pos, spec, None)
    assert before["pair_max"] > 0.01 and before["base"] > 0
    r = cst.resolve(pos, spec, None)
    after = cst.overlaps(r["positions"], spec, None)
    assert after["pair_max"] <= 0 and after["base"] == 0 and after["wall"] == 0
    assert r["moved_max"] < 0.1 and r["moved_rms"] < 0.06


def test_measured_restitution_of_hooke_is_the_exact_one():
    """LAMMPS' isolated collisions of a linear contact give the spring-dashpot restitution
    (the measurement the Hertz and other models use)."""
    kn, g = physics.spring_dashpot(0.8, 1e-2, 0.5)
    m = ccc.measure([f"pair_style gran/hooke {kn!r} NULL {g!r} NULL 0.0 0", "pair_coeff * *"],
                    1e-4, [0.2, 1.0, 5.0])
    for e, tc in zip(m["e"], m["tc"]):
        assert abs(e - 0.8) < 5e-3 and abs(tc - 1e-2) < 3e-4


def test_measured_restitution_of_hertz_depends_on_speed():
    m = ccc.measure(["pair_style gran/hertz/history 4.0e5 NULL 400 NULL 0.0 0", "pair_coeff * *"],
                    1e-4, [0.3, 1.0, 3.0])
    e = m["e"]
    assert 0.85 < e[2] < e[1] < e[0] < 0.95         # softer impacts dissipate less
    assert m["tc"][0] > m["tc"][2]                  # and last longer


@need_bins
def test_round_trip_hard_state_to_data_file_to_lammps(tmp_path):
    """state -> crosscheck_state.write_data -> LAMMPS read_data -> write_dump: the same doubles;
    and granvib-edmd --from-data starts from that state (its snapshot at t = 0)."""
    rng = np.random.default_rng(5)
    pos = np.array([[x, y, z] for x in (-1.5, 0.0, 1.5) for y in (-1.5, 0.0, 1.5)
                    for z in (0.7, 2.2)]) + rng.normal(0, 0.1, (18, 3))
    vel = rng.normal(0, 1, (18, 3))
    data = tmp_path / "s.data"
    cst.write_data(data, pos, vel, {"x": (-3, 3), "y": (-3, 3), "z": (-1.5, 5)}, "test")
    ids, p2, v2 = cst.read_data(data)
    assert np.array_equal(p2, pos) and np.array_equal(v2, vel)
    (tmp_path / "in.rt").write_text(
        "units lj\natom_style sphere\nboundary f f f\nread_data s.data\n"
        "write_dump all custom back.dump id x y z vx vy vz radius mass modify sort id "
        "format float %.17g\n")
    r = subprocess.run([str(LMP), "-in", "in.rt", "-log", "none", "-nocite"], cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
    from granvib.crosscheck_capture import read_dump
    d = read_dump(tmp_path / "back.dump")
    assert np.array_equal(np.stack([d["x"], d["y"], d["z"]], 1), pos)
    assert np.array_equal(np.stack([d["vx"], d["vy"], d["vz"]], 1), vel)
    assert np.allclose(d["mass"], 1.0, rtol=0, atol=1e-15) and np.all(d["radius"] == 0.5)
    scene = tmp_path / "s.toml"
    scene.write_text("[system]\nparticles = 18\nradius = 3.0\n[run]\nequilibrate = 0.0\n"
                     "average = 1.0\nblocks = 2\nsnapshot_interval = 0.5\n")
    r = subprocess.run([str(EDMD), str(scene), "--from-data", str(data), "--out",
                        str(tmp_path / "h"), "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = (tmp_path / "h" / "snapshots.dump").read_text().splitlines()
    k = lines.index(next(l for l in lines if l.startswith("ITEM: ATOMS")))
    first = np.array([[float(x) for x in l.split()] for l in lines[k + 1:k + 19]])
    first = first[np.argsort(first[:, 0])]
    assert np.array_equal(first[:, 2:8], np.hstack([pos, vel]))


@need_bins
def test_from_data_refuses_overlaps_and_sizes(tmp_path):
    pos = np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]])
    cst.write_data(tmp_path / "o.data", pos, np.zeros((2, 3)),
                   {"x": (-3, 3), "y": (-3, 3), "z": (-1, 3)}, "test")
    scene = tmp_path / "s.toml"
    scene.write_text("[system]\nparticles = 2\nradius = 3.0\n")
    r = subprocess.run([str(EDMD), str(scene), "--from-data", str(tmp_path / "o.data"),
                        "--out", str(tmp_path / "h")], capture_output=True, text=True)
    assert r.returncode == 2 and "atoms 1 and 2 overlap (centre distance 0.5 < 1)" in r.stderr
    r = subprocess.run([str(EDMD), str(scene), "--from-data", str(tmp_path / "o.data"),
                        "--set", "system.particles=3", "--out", str(tmp_path / "h")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "2 atoms; the scene's [system] particles = 3" in r.stderr


# ------------------------------------------------------------------------------------------
# whole crosschecks
# ------------------------------------------------------------------------------------------
def _check_result(out, soft_keys=("beta", "P_b", "T", "D_pp_par", "D_pw")):
    cc = json.loads((out / "crosscheck.json").read_text())
    for side in ("soft", "hard"):
        for k in soft_keys:
            assert cc[side].get(k) is not None, (side, k)
    assert cc["soft"]["engine"] == "soft" and cc["hard"]["engine"] == "hard"
    assert abs(cc["soft"]["time"] - cc["hard"]["time"]) < 1e-3
    return cc


@need_bins
def test_crosscheck_of_the_small_example(tmp_path):
    out = tmp_path / "small"
    r = granvib("crosscheck", ROOT / "examples" / "vibrobed" / "in.vibrobed_small",
                "--var", "nsteps", "200000", "--var", "potdir", ROOT / "potentials",
                "--out", out, "--seeds", "2")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(out)
    assert cc["window"]["compared_periods"] == 20 and cc["window"]["start_step"] == 0
    assert cc["contact"]["source"] == "exact" and abs(cc["contact"]["restitution"] - 0.91) < 1e-12
    assert cc["hard_seeds"] and cc["hard_seeds"][0]["identical"]
    # the soft ledger closes (the LAMMPS ledger's residual) and the hard run started from the
    # captured state: the lattice's atoms, N = 200
    assert abs(cc["soft"]["balance"]["par_residual"]) < 1e-9
    assert cc["hard"]["scene"]["system"]["particles"] == 200
    assert "verdict:" in r.stdout and "z profiles" in r.stdout
    # both summaries' base force: N m g within the errors of a short transient window
    assert "beta" in cc["verdict"]["rows"]
    # gran/hooke: compute granvib/power puts half of each contact's power at each atom, as the
    # hard run's attribution "particles": the D profiles compare bin by bin (0.6 here; binned
    # at the contact point instead, 1.7 - 1.9)
    for q in ("eta", "T_x", "T_z"):
        assert cc["profile_chi2"][q] < 2.0, (q, cc["profile_chi2"])
    for q in ("D_pp_par", "D_pp_perp"):
        assert cc["profile_chi2"][q] < 1.2, (q, cc["profile_chi2"])


@need_bins
def test_crosscheck_of_a_fresh_script_agrees(tmp_path):
    p = write(tmp_path, fresh_script(n_equil_periods=2, n_window_periods=8))
    r = granvib("crosscheck", p, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(tmp_path / "out")
    assert cc["window"]["start_step"] == 16000 and abs(cc["window"]["base_phase"]) < 1e-9
    assert cc["contact"]["source"] == "exact" and abs(cc["contact"]["restitution"] - C_PP) < 1e-12
    assert cc["overlap_resolution"]["moved_max"] < 0.05
    assert cc["verdict"]["verdict"] == "agree", r.stdout
    for key in ("beta", "T.x", "T.z", "P_b"):
        assert abs(cc["verdict"]["rows"][key]["sigma"]) < 3.0, (key, r.stdout)
    for q in ("eta", "T_x", "T_z"):     # the z profiles bin by bin (D: per-atom attribution)
        assert cc["profile_chi2"][q] < 3.0, (q, cc["profile_chi2"], r.stdout)


@need_bins
def test_crosscheck_of_a_rough_script_agrees(tmp_path):
    """gran/hooke/history with friction (mu = 0.3, beta_0 = 0.4 exact at t_c = 5e-3): the hard
    engine's rough spheres ([particle] friction, tangential_restitution, inertia 0.4; no TC model)
    from the same state with the spins, within the errors in beta, T_x, T_z, T_rot, P_b."""
    p = write(tmp_path, fresh_script(n_equil_periods=2, n_window_periods=8, pair=rough_pair()))
    r = granvib("crosscheck", p, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(tmp_path / "out")
    c = cc["contact"]
    assert c["tangential_source"] == "exact" and abs(c["tangential_restitution"] - BETA0) < 1e-12
    part = cc["hard"]["scene"]["particle"]
    assert part["friction"] == MU and abs(part["tangential_restitution"] - BETA0) < 1e-12
    assert part["inertia"] == 0.4 and cc["hard_tc"] == 0.0
    assert "friction mu = 0.3, beta_0 = 0.4 (exact)" in r.stdout
    rows = cc["verdict"]["rows"]
    assert cc["verdict"]["verdict"] == "agree", r.stdout
    assert rows["T.rot"]["soft"] > 0.02 and rows["T.rot"]["hard"] > 0.02      # spinning
    for key in ("beta", "T.x", "T.z", "T.rot", "P_b", "D_pp_rot"):
        assert abs(rows[key]["sigma"]) < 3.0, (key, r.stdout)
    # the spins at the window's start are the hard run's (its data file's Velocities)
    data = (tmp_path / "out" / "hard" / "start.data").read_text().split("Velocities")[1]
    assert any(float(l.split()[6]) != 0.0 for l in data.strip().splitlines())


def _keyword_tangential():
    from granvib import soft_input
    return LMP.exists() and soft_input.tangential_keyword()


@need_bins
@pytest.mark.skipif(not _keyword_tangential(), reason="this build's fix granvib/wall and "
                    "granvib/base have no keyword tangential")
def test_crosscheck_of_a_rough_wall_and_base(tmp_path):
    """fix granvib/wall and granvib/base with keyword tangential (beta_0 0.3 and 0.5 at the
    reference sphere's contact time): the hard [wall] and [base] friction and beta_0, the TC
    model at 1e-4; the rough script with them agrees (10 + 40 periods: beta -2.1, T_rot -3.0
    sigma at the edge: LAMMPS' sticking wall and base contacts slip a little at their end; 8
    periods here)."""
    kn_w, _ = physics.spring_dashpot(C_W, TC, 1.0)
    ktw, gtw = physics.tangential_spring_dashpot(0.3, TC, 1.0)
    ktb, gtb = physics.tangential_spring_dashpot(0.5, TC, 1.0)
    s = fresh_script(n_equil_periods=2, n_window_periods=8, pair=rough_pair())
    s = _swap(s, "center 0.2 -0.1", f"center 0.2 -0.1 tangential {ktw!r} {gtw!r} 0.25")
    s = _swap(s, "z0 0.5", f"z0 0.5 tangential {ktb!r} {gtb!r} 0.4")
    r = granvib("crosscheck", write(tmp_path, s), "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(tmp_path / "out")
    sc_ = cc["hard"]["scene"]
    assert sc_["wall"]["friction"] == 0.25 and abs(sc_["wall"]["tangential_restitution"] - 0.3) \
        < 1e-12
    assert sc_["base"]["friction"] == 0.4 and abs(sc_["base"]["tangential_restitution"] - 0.5) \
        < 1e-12
    assert cc["hard_tc"] == 1e-4
    assert cc["verdict"]["verdict"] == "agree", r.stdout


@need_bins
def test_crosscheck_of_a_bidisperse_script_agrees(tmp_path):
    """Two atom types of diameters 1 and 1.5 (m = d^3), pair granular per type pair: the hard
    engine's [[species]] and [[species_pair]] (restitution exact per pair at its m_eff), the TC
    model (--hard-tc), the z profile's eta from each atom's volume."""
    p = write(tmp_path, bidisperse_script(n_window_periods=8))
    r = granvib("crosscheck", p, "--out", tmp_path / "out", "--hard-tc", "2e-4")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(tmp_path / "out")
    sc_ = cc["hard"]["scene"]
    assert [(x["name"], x["count"], x["diameter"], x["mass"]) for x in sc_["species"]] == [
        ("type1", 90, 1.0, 1.0), ("type2", 30, D2, M2)]
    pairs = {(x["a"], x["b"]): x["restitution"] for x in sc_["species_pair"]}
    assert abs(pairs[("type1", "type2")] - 0.85) < 1e-12
    assert abs(pairs[("type2", "type2")] - 0.8) < 1e-12
    assert abs(sc_["particle"]["restitution"] - 0.9) < 1e-12
    assert cc["hard_tc"] == 2e-4 and sc_["hard"]["tc"] == 2e-4
    assert cc["verdict"]["verdict"] == "agree", r.stdout
    for key in ("beta", "T.x", "T.z", "P_b"):
        assert abs(cc["verdict"]["rows"][key]["sigma"]) < 3.0, (key, r.stdout)
    assert cc["profile_chi2"]["eta"] < 3.0, r.stdout
    # each species' temperatures (the heavy spheres hotter: no equipartition), soft per type
    rows = cc["verdict"]["rows"]
    for name in ("type1", "type2"):
        for a in ("x", "z"):
            assert abs(rows[f"species.{name}.T.{a}"]["sigma"]) < 3.0, (name, a, r.stdout)
    assert rows["species.type2.T.z"]["soft"] > 1.3 * rows["species.type1.T.z"]["soft"]
    assert "type2 T.z" in r.stdout
    # the data file: types as species, their diameters and densities
    rows = (tmp_path / "out" / "hard" / "start.data").read_text().split("Atoms # sphere")[1]
    rows = rows.split("Velocities")[0].split()
    assert "2 atom types" in (tmp_path / "out" / "hard" / "start.data").read_text()
    assert sum(1 for i in range(1, len(rows), 7) if rows[i] == "2" and rows[i + 1] == "1.5") == 30


@need_bins
def test_crosscheck_of_a_hertz_script_measures_the_restitution(tmp_path):
    p = write(tmp_path, fresh_script(n_equil_periods=1, n_window_periods=2, pair=(
        "pair_style gran/hertz/history 4.0e5 NULL 400 NULL 0.0 0\npair_coeff * *")))
    r = granvib("crosscheck", p, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = json.loads((tmp_path / "out" / "crosscheck.json").read_text())
    c = cc["contact"]
    assert c["source"] == "measured" and len(c["per_speed"]["speeds"]) >= 3
    assert 0.85 < c["restitution"] < 0.95 and c["spread"] > 0.005
    assert "measured, spread" in r.stdout


@need_bins
def test_crosscheck_of_a_rough_hertz_script_measures_beta0(tmp_path):
    """gran/hertz/history with friction: no exact relation; e and beta_0 measured by LAMMPS in
    oblique sticking collisions at the bed's impact speeds, reported with their spread."""
    p = write(tmp_path, fresh_script(n_equil_periods=1, n_window_periods=2, pair=(
        "pair_style gran/hertz/history 4.0e5 NULL 400 NULL 0.3 1\npair_coeff * *")))
    r = granvib("crosscheck", p, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    c = json.loads((tmp_path / "out" / "crosscheck.json").read_text())["contact"]
    assert c["source"] == "measured" and c["tangential_source"] == "measured"
    assert 0.5 < c["tangential_restitution"] < 1.0 and c["tangential_spread"] > 0.005
    assert len(c["tangential_per_speed"]["beta"]) == len(c["per_speed"]["speeds"]) >= 3
    assert "friction mu = 0.3, beta_0 = " in r.stdout and "(measured, spread" in r.stdout


@need_bins
def test_crosscheck_of_a_periodic_box(tmp_path):
    """No side wall, x and y periodic: the hard engine's [system] geometry = "periodic" with the
    script's box."""
    s = fresh_script(n_equil_periods=2, n_window_periods=8, nfill=100)
    a = 0.7 ** (-1.0 / 3.0)          # the lattice spacing: the box holds whole cells
    lx, ly = 6 * a, 5 * a
    s = s.replace("boundary    f f m", "boundary    p p m")
    s = s.replace("region      tank block -5 5 -5 5 -1 40 units box",
                  f"region      tank block {-3 * a!r} {3 * a!r} {-2.5 * a!r} {2.5 * a!r} -1 40 "
                  "units box")
    s = s.replace("region      column cylinder z 0 0 3.0 1.3 30 units box",
                  "region      column block INF INF INF INF 1.3 30 units box")
    s = "\n".join(l for l in s.splitlines() if "granvib/wall" not in l)
    s = s.replace("base floor wall drum power pp", "base floor power pp")
    r = granvib("crosscheck", write(tmp_path, s), "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(tmp_path / "out", soft_keys=("beta", "P_b", "T", "D_pp_par"))
    sy = cc["hard"]["scene"]["system"]
    assert sy["geometry"] == "periodic" and sy["particles"] == 100
    assert abs(sy["box_x"] - lx) < 1e-12 and abs(sy["box_y"] - ly) < 1e-12
    assert cc["soft"]["beta_wall"] is None and cc["soft"]["D_pw"] == 0.0
    assert cc["overlap_resolution"]["moved_max"] < 0.05
    assert cc["hard"]["T"]["z"] < 10.0           # a driven bed, not an exploded lattice
    assert cc["verdict"]["verdict"] == "agree", r.stdout


@need_bins
@pytest.mark.validation
@pytest.mark.parametrize("edit", ["cylinder", "hooke_gran"])
def test_long_crosscheck_agrees(tmp_path, edit):
    """40 base periods after 10 of warming up (validation label): the fresh script with pair
    granular hooke and with pair gran/hooke agree on beta, T_x, T_z, P_b within 3 sigma, and
    their profiles bin by bin."""
    pair = None
    if edit == "hooke_gran":
        kn, g = physics.spring_dashpot(C_PP, TC, 0.5)
        pair = f"pair_style gran/hooke {kn!r} NULL {g!r} NULL 0.0 0\npair_coeff * *"
    p = write(tmp_path, fresh_script(n_equil_periods=10, n_window_periods=40, pair=pair,
                                     nfill=300))
    r = granvib("crosscheck", p, "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(tmp_path / "out")
    assert cc["verdict"]["verdict"] == "agree", r.stdout
    # D profiles bin by bin only where compute granvib/power splits each contact half and half
    for q in ("eta", "T_x", "T_z") + (("D_pp_par", "D_pp_perp") if pair else ()):
        assert cc["profile_chi2"][q] < 2.5, (q, r.stdout)


@need_bins
@pytest.mark.validation
@pytest.mark.parametrize("kind", ["rough", "bidisperse"])
def test_long_rough_and_bidisperse_crosschecks_agree(tmp_path, kind):
    """40 base periods after 10 (validation label): the rough gran/hooke/history script and the
    bidisperse one agree on beta, T_x, T_z (T_rot: rough), P_b, D_pw within 3 sigma."""
    if kind == "rough":
        s = fresh_script(n_equil_periods=10, n_window_periods=40, pair=rough_pair())
    else:
        s = bidisperse_script(n_equil_periods=10, n_window_periods=40)
    r = granvib("crosscheck", write(tmp_path, s), "--out", tmp_path / "out")
    assert r.returncode == 0, r.stderr + r.stdout
    cc = _check_result(tmp_path / "out")
    assert cc["verdict"]["verdict"] == "agree", r.stdout
    keys = ("beta", "T.x", "T.z", "P_b", "D_pw") + (("T.rot",) if kind == "rough" else ())
    for key in keys:
        assert abs(cc["verdict"]["rows"][key]["sigma"]) < 3.0, (key, r.stdout)
