"""Every bad input gets its own ERROR message (error->all exits: matched in the output)."""
import pytest

from conftest import potential_file, run_lmp

from lmp_snippets import BASE as OK_BASE, POW as OK_POW, SETUP, SPHERE, WALL as OK_WALL

CASES = [
    # fix granvib/base
    ("base_missing", "fix b all granvib/base 0.3 1.1 0.88\n",
     "Fix granvib/base requires 4 arguments (A nu c_b kn), got 3"),
    ("base_unknown_kw", "fix b all granvib/base 0.3 1.1 0.88 1e5 foo 1\n",
     "Unknown fix granvib/base keyword 'foo'"),
    ("base_extra_number", "fix b all granvib/base 0.3 1.1 0.88 1e5 7\n",
     "Unknown fix granvib/base keyword '7'"),
    ("wall_extra_number", "fix w all granvib/wall 5 0.68 1e5 2\n",
     "Unknown fix granvib/wall keyword '2'"),
    ("ledger_kw_no_value", OK_BASE + OK_WALL + OK_POW
     + "fix l all granvib/ledger base base wall wall power\n",
     "Fix granvib/ledger keyword power needs a value"),
    ("base_kw_no_value", "fix b all granvib/base 0.3 1.1 0.88 1e5 z0\n",
     "Fix granvib/base keyword z0 needs a value"),
    ("base_nonnumeric", "fix b all granvib/base 0.3 abc 0.88 1e5\n",
     "Fix granvib/base frequency must be a number, got 'abc'"),
    ("base_amplitude", "fix b all granvib/base -0.3 1.1 0.88 1e5\n",
     "Fix granvib/base amplitude must be >= 0, got -0.3"),
    ("base_frequency", "fix b all granvib/base 0.3 0 0.88 1e5\n",
     "Fix granvib/base frequency must be > 0, got 0"),
    ("base_kn", "fix b all granvib/base 0.3 1.1 0.88 0\n", "Fix granvib/base kn must be > 0, got 0"),
    ("base_cb_high", "fix b all granvib/base 0.3 1.1 1.2 1e5\n",
     "Fix granvib/base restitution c_b must be in (0,1], got 1.2"),
    ("base_cb_zero", "fix b all granvib/base 0.3 1.1 0 1e5\n",
     "Fix granvib/base restitution c_b must be in (0,1], got 0"),
    ("base_waveform", "fix b all granvib/base 0.3 1.1 0.88 1e5 waveform square\n",
     "Fix granvib/base waveform must be sawtooth or sine, got 'square'"),
    ("base_phase", "fix b all granvib/base 0.3 1.1 0.88 1e5 phase 1.5\n",
     "Fix granvib/base phase must be in [0,1) periods, got 1.5"),
    ("base_dt_error", OK_BASE + "timestep $(v_gv_tc/3)\nrun 0\n",
     "exceeds t_c/5 = 0.002 (contact time t_c = 0.01"),
    # fix granvib/wall
    ("wall_missing", "fix w all granvib/wall 5.0 0.68\n",
     "Fix granvib/wall requires 3 arguments (R c_w kn), got 2"),
    ("wall_radius", "fix w all granvib/wall -1 0.68 1e5\n",
     "Fix granvib/wall radius R must be > 0, got -1"),
    ("wall_cw", "fix w all granvib/wall 5 1.01 1e5\n",
     "Fix granvib/wall restitution c_w must be in (0,1], got 1.01"),
    ("wall_kn", "fix w all granvib/wall 5 0.68 -3\n", "Fix granvib/wall kn must be > 0, got -3"),
    ("wall_nonnumeric", "fix w all granvib/wall 5 0.68 stiff\n",
     "Fix granvib/wall kn must be a number, got 'stiff'"),
    ("wall_center", "fix w all granvib/wall 5 0.68 1e5 center 1\n",
     "Fix granvib/wall keyword center needs 2 values (xc yc)"),
    ("wall_unknown_kw", "fix w all granvib/wall 5 0.68 1e5 axis z\n",
     "Unknown fix granvib/wall keyword 'axis'"),
    ("wall_small_R", "fix w all granvib/wall 0.4 0.68 1e5\nrun 0\n",
     "Fix granvib/wall radius R = 0.4 is not larger than the particle radius 0.5"),
    ("wall_dt_error", OK_WALL + "timestep $(v_gv_tc/4)\nrun 0\n",
     "Fix granvib/wall timestep 0.0025 exceeds t_c/5"),
    # keyword tangential of fix granvib/base and granvib/wall
    ("base_tang_missing", "fix b all granvib/base 0.3 1.1 0.88 1e5 tangential 1e4 1.0\n",
     "Fix granvib/base keyword tangential needs 3 values (kt gamma_t mu), got 2"),
    ("wall_tang_missing", "fix w all granvib/wall 5 0.68 1e5 tangential\n",
     "Fix granvib/wall keyword tangential needs 3 values (kt gamma_t mu), got 0"),
    ("base_tang_twice", "fix b all granvib/base 0.3 1.1 0.88 1e5 tangential 1e4 1 0.5 "
     "tangential 1e4 1 0.5\n", "Fix granvib/base keyword tangential is given twice"),
    ("wall_tang_twice", "fix w all granvib/wall 5 0.68 1e5 tangential 1e4 1 0.5 "
     "tangential 1e4 1 0.5\n", "Fix granvib/wall keyword tangential is given twice"),
    ("wall_tang_kt", "fix w all granvib/wall 5 0.68 1e5 tangential -1 1 0.5\n",
     "Fix granvib/wall tangential kt must be >= 0, got -1"),
    ("base_tang_kt", "fix b all granvib/base 0.3 1.1 0.88 1e5 tangential -2 1 0.5\n",
     "Fix granvib/base tangential kt must be >= 0, got -2"),
    ("wall_tang_gamma", "fix w all granvib/wall 5 0.68 1e5 tangential 1e4 -1 0.5\n",
     "Fix granvib/wall tangential gamma_t must be >= 0, got -1"),
    ("base_tang_mu", "fix b all granvib/base 0.3 1.1 0.88 1e5 tangential 1e4 1 -0.5\n",
     "Fix granvib/base tangential mu must be >= 0, got -0.5"),
    ("wall_tang_zero", "fix w all granvib/wall 5 0.68 1e5 tangential 0 0 0.5\n",
     "Fix granvib/wall tangential kt and gamma_t are both 0 (no tangential force)"),
    ("base_tang_nonnumeric", "fix b all granvib/base 0.3 1.1 0.88 1e5 tangential 1e4 1 rough\n",
     "Fix granvib/base tangential mu must be a number, got 'rough'"),
    ("wall_tang_nonnumeric", "fix w all granvib/wall 5 0.68 1e5 tangential stiff 1 0.5\n",
     "Fix granvib/wall tangential kt must be a number, got 'stiff'"),
    ("wall_tang_center_after", "fix w all granvib/wall 5 0.68 1e5 tangential 1e4 1 0.5 center\n",
     "Fix granvib/wall keyword center needs 2 values (xc yc)"),
    ("base_tang_nve", "unfix integ\nfix integ all nve\n"
     "fix b all granvib/base 0.348 1.13 ${gv_c_base} ${gv_kn_base} tangential 1e4 1 0.5\nrun 0\n",
     "Fix granvib/base tangential exerts torques, and fix integ (style nve) integrates 1 atoms of "
     "group all; the spin is integrated by fix nve/sphere (or nve/sphere/omp) only"),
    ("wall_tang_nve", "unfix integ\nfix integ all nve\n"
     "fix w all granvib/wall 5.0 ${gv_c_wall} ${gv_kn_wall} tangential 1e4 1 0.5\nrun 0\n",
     "Fix granvib/wall tangential exerts torques, and fix integ (style nve) integrates 1 atoms of "
     "group all"),
    ("base_tang_dt", "fix b all granvib/base 0.348 1.13 ${gv_c_base} ${gv_kn_base} tangential "
     "1e8 1 0.5\nrun 0\n",
     "Fix granvib/base timestep 0.0001 exceeds t_t/5 = "),
    ("wall_tang_damping", "fix w all granvib/wall 5.0 ${gv_c_wall} ${gv_kn_wall} tangential "
     "1e4 5000 0.5\nrun 0\n",
     "Fix granvib/wall tangential damping gamma_t = 5000 is too strong for timestep 0.0001"),
    ("ledger_tang_unintegrated", "unfix integ\ncreate_atoms 1 single 1 0 2 units box\n"
     "set group all diameter 1.0\nset group all density 1.909859317102744\n"
     "group one id 1\nfix integ one nve/sphere\n"
     "fix base all granvib/base 0.348 1.13 ${gv_c_base} ${gv_kn_base} tangential 1e4 1 0.5\n"
     + OK_WALL + OK_POW + "fix l all granvib/ledger base base wall wall power pow\nrun 0\n",
     "Fix granvib/ledger: fix base (granvib/base tangential) exerts contact torques, and 1 atoms "
     "of group all are not integrated by fix nve/sphere"),
    # compute granvib/power
    ("power_args", "compute p all granvib/power extra\n",
     "Compute granvib/power takes no arguments, got 1"),
    ("power_pair_hybrid",
     "pair_style hybrid gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0\n"
     "pair_coeff * * gran/hooke\n" + OK_POW + "run 0\n",
     "Compute granvib/power does not support pair_style hybrid"),
    ("power_pair_style",
     "pair_style lj/cut 2.5\npair_coeff * * 1.0 1.0\n" + OK_POW + "run 0\n",
     "Compute granvib/power does not support pair_style lj/cut (supported: gran/hooke, "
     "gran/hooke/history, gran/hertz/history, granular"),
    ("power_dt_error", OK_POW + "timestep $(v_gv_tc/2)\nrun 0\n",
     "Compute granvib/power timestep 0.005 exceeds t_c/5"),
    # fix granvib/ledger
    ("ledger_missing_base", OK_WALL + OK_POW + "fix l all granvib/ledger wall wall power pow\n",
     "Fix granvib/ledger requires keyword base BASE-ID"),
    ("ledger_no_such_base", OK_WALL + OK_POW
     + "fix l all granvib/ledger base nope wall wall power pow\n",
     "Fix granvib/ledger: base fix ID nope does not exist"),
    ("ledger_wrong_style", OK_BASE + OK_WALL + OK_POW
     + "fix l all granvib/ledger base wall wall wall power pow\n",
     "Fix granvib/ledger: fix wall is of style granvib/wall, not granvib/base"),
    ("ledger_wrong_compute", OK_BASE + OK_WALL + "compute k all ke\n"
     + "fix l all granvib/ledger base base wall wall power k\n",
     "Fix granvib/ledger: compute k is of style ke, not granvib/power"),
    ("ledger_no_such_power", OK_BASE + OK_WALL
     + "fix l all granvib/ledger base base wall wall power nope\n",
     "Fix granvib/ledger: power compute ID nope does not exist"),
    ("ledger_unknown_kw", OK_BASE + OK_WALL + OK_POW
     + "fix l all granvib/ledger base base wall wall power pow gravity g\n",
     "Unknown fix granvib/ledger keyword 'gravity'"),
    ("ledger_order", OK_BASE + OK_WALL + OK_POW
     + "fix l all granvib/ledger base base wall wall power pow\n"
     + "fix grav all gravity 1.0 vector 0 0 -1\nrun 0\n",
     "Fix granvib/ledger must be defined after fix gravity grav"),
]


@pytest.mark.parametrize("name,cmd,msg", CASES, ids=[c[0] for c in CASES])
def test_error_message(tmp_path, lmp_exists, name, cmd, msg):
    text = SETUP.format(pot=potential_file("1e-2"), style="sphere", bnd="f f f") + SPHERE + cmd
    rc, out = run_lmp(text, tmp_path, check=False)
    assert rc != 0, out[-2000:]
    errors = [l for l in out.splitlines() if l.startswith("ERROR")]
    assert errors, out[-2000:]
    assert msg in errors[0], f"expected '{msg}', got '{errors[0]}'"
    assert "Illegal" not in errors[0]


@pytest.mark.parametrize("cmd,msg", [
    ("fix b all granvib/base 0.3 1.1 0.88 1e5\n",
     "Fix granvib/base requires atom attributes radius and rmass (atom_style sphere)"),
    ("fix w all granvib/wall 5 0.68 1e5\n",
     "Fix granvib/wall requires atom attributes radius and rmass (atom_style sphere)"),
    ("compute p all granvib/power\n",
     "Compute granvib/power requires atom attributes radius and rmass (atom_style sphere)"),
])
def test_error_no_radius(tmp_path, lmp_exists, cmd, msg):
    text = SETUP.format(pot=potential_file("1e-2"), style="atomic", bnd="f f f") + "mass 1 1.0\n" + cmd
    rc, out = run_lmp(text, tmp_path, check=False)
    assert rc != 0 and msg in out, out[-2000:]


def test_error_tangential_without_spin(tmp_path, lmp_exists):
    """atom_style body has radius and rmass but no omega: the tangential contact's torques have
    no spin to act on."""
    text = (SETUP.format(pot=potential_file("1e-2"), style="body nparticle 1 2", bnd="f f f")
            + "fix integ all nve\ntimestep ${gv_dt}\n"
            + "fix b all granvib/base 0.348 1.13 ${gv_c_base} ${gv_kn_base} tangential 1e4 1 0.5\n"
            + "run 0\n")
    rc, out = run_lmp(text, tmp_path, check=False)
    if "Unrecognized body style" in out or "Unrecognized atom style" in out:
        pytest.skip("this LAMMPS has no BODY package (atom_style body)")
    assert rc != 0
    assert ("Fix granvib/base tangential requires atom attributes omega and torque "
            "(atom_style sphere)") in out, out[-1500:]


def test_error_periodic_z(tmp_path, lmp_exists):
    text = SETUP.format(pot=potential_file("1e-2"), style="sphere", bnd="f f p") + SPHERE + OK_BASE
    rc, out = run_lmp(text, tmp_path, check=False)
    assert rc != 0 and "Fix granvib/base requires a non-periodic z boundary" in out


@pytest.mark.parametrize("div,style", [(10, "base"), (10, "wall")])
def test_timestep_warning(tmp_path, lmp_exists, div, style):
    cmd = {"base": OK_BASE, "wall": OK_WALL}[style]
    text = (SETUP.format(pot=potential_file("1e-2"), style="sphere", bnd="f f f") + SPHERE + cmd
            + f"timestep $(v_gv_tc/{div})\nrun 0\n")
    rc, out = run_lmp(text, tmp_path)
    assert f"WARNING: Fix granvib/{style} timestep 0.001 exceeds t_c/20" in out


@pytest.mark.parametrize("style,cmd", [("base", OK_BASE), ("wall", OK_WALL)])
def test_error_zero_radius(tmp_path, lmp_exists, style, cmd):
    text = (SETUP.format(pot=potential_file("1e-2"), style="sphere", bnd="f f f")
            + "set group all diameter 0.0\nset group all density 1.0\n"
            + "fix integ all nve\ntimestep ${gv_dt}\n" + cmd + "run 0\n")
    rc, out = run_lmp(text, tmp_path, check=False)
    assert rc != 0
    assert f"Fix granvib/{style}: atoms in group all have radius 0 (set diameter)" in out, out[-1500:]
