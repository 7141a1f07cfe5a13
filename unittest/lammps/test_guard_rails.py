"""Guard rails of the GRANVIB LAMMPS styles: an input that would give wrong numbers gets its own
ERROR (or WARNING) message, and the cases that can be right are right (every unit style, a
periodic bed without a wall). Each case asserts its message text; error->all ends the process
(Debian's LAMMPS has no C++ exceptions), so each case is one lmp_granvib run."""
import math
import os
import subprocess
import sys

import pytest

from conftest import LMP, ROOT, potential_file, run_lmp, tagged
from lmp_snippets import BASE, POW, SETUP, SPHERE, WALL

POT = potential_file("1e-2")
# one atom at (0, 0, 2) in a box of +-6, z from -1 to 10, fixed boundaries
ONE = SETUP.format(pot=POT, style="sphere", bnd="f f f") + SPHERE
GRAV = "fix grav all gravity 1.0 vector 0 0 -1\n"
LEDGER = "fix ledger all granvib/ledger base base wall wall power pow\n"
FULL = ONE + GRAV + BASE + WALL + POW + LEDGER

# a small bed: atoms on a lattice inside a cylinder of radius rfill (centres), 0.6 < z < zfill
BED = """
include {pot}
units lj
atom_style sphere
dimension 3
boundary {bnd}
comm_modify vel yes
region box block -{L} {L} -{L} {L} -1.0 30.0 units box
create_box 1 box
lattice sc 0.75
region fill cylinder z 0.0 0.0 {rfill} 0.6 {zfill} units box
create_atoms 1 region fill
set group all diameter 1.0
set group all density 1.909859317102744
velocity all create 1.0 4928 loop geom
pair_style gran/hooke ${{gv_kn_pp}} 0.0 ${{gv_gamma_pp}} 0.0 0.0 0
pair_coeff * *
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
timestep ${{gv_dt}}
fix integ all nve/sphere
fix grav all gravity 1.0 vector 0 0 -1
"""


# a base whose top (z0 + A = 0.9) reaches the lowest lattice layer (z = 1.1) within a few hundred
# steps
BASE_HIGH = "fix base all granvib/base 0.348 1.13 ${gv_c_base} ${gv_kn_base} z0 0.55\n"


def bed(R=5.0, rfill=4.4, zfill=3.0, bnd="p p m", L=None):
    return BED.format(pot=POT, bnd=bnd, L=L if L is not None else R + 1.0, rfill=rfill,
                      zfill=zfill)


def wall(R):
    return f"fix wall all granvib/wall {R} ${{gv_c_wall}} ${{gv_kn_wall}}\n"


LEDGER_PRINT = ('print "LEDGER' + "".join(f" $(f_ledger[{i}]:%.17g)" for i in range(1, 14))
                + '"\n')
T, EB, EW, EPAR, EPERP, DPHI, DKPAR, DKPERP, DEL, RPAR, RPERP, BETA, BETAW = range(13)


def first_error(out):
    errors = [l for l in out.splitlines() if l.startswith("ERROR")]
    assert errors, out[-2500:]
    return errors[0]


def expect_error(tmp_path, text, msg, np=1):
    rc, out = run_lmp(text, tmp_path, np=np, check=False)
    assert rc != 0, out[-2500:]
    err = first_error(out)
    assert msg in err, f"expected {msg!r}, got {err!r}"
    assert "Illegal" not in err


def expect_warning(tmp_path, text, msg):
    rc, out = run_lmp(text, tmp_path, check=False)
    assert rc == 0, out[-2500:]
    warns = [l for l in out.splitlines() if l.startswith("WARNING") and msg in l]
    assert warns, f"no WARNING with {msg!r} in:\n{out[-2500:]}"
    return out


# --------------------------------------------------------------------------------------------
# errors: (id, input, message)
# --------------------------------------------------------------------------------------------
ERRORS = [
    # two bases: the ledger would book the second one as pair work (beta off by 2x, no sign)
    ("two_bases", ONE + GRAV + BASE + "fix base2 all granvib/base 0.348 1.13 0.88 1e5\n" + WALL
     + POW + LEDGER + "run 0\n",
     "Fix granvib/ledger: fix base2 is a second granvib/base besides base; the ledger books the "
     "work of one base"),
    ("two_walls", ONE + GRAV + BASE + WALL + "fix wall2 all granvib/wall 5.5 0.68 1e5\n" + POW
     + LEDGER + "run 0\n",
     "Fix granvib/ledger: fix wall2 is a second granvib/wall besides wall"),
    ("wall_not_in_ledger", bed() + BASE + wall(5.0) + POW
     + "fix ledger all granvib/ledger base base power pow\nrun 0\n",
     "Fix granvib/ledger: fix wall (granvib/wall) acts, but the ledger has no keyword wall"),
    # a wall inside the initial bed (atoms out to rho = 4.4)
    ("wall_inside_bed_R3", bed(R=6.0) + wall(3.0) + "run 0\n",
     "Fix granvib/wall: 48 of 90 atoms in group all lie outside the cylinder R = 3 or overlap it (rho + r - R up to 1.46842, more than a contact overlaps)"),
    ("wall_inside_bed_R4", bed(R=6.0) + wall(4.0) + "run 0\n",
     "16 of 90 atoms in group all lie outside the cylinder R = 4 or overlap it (rho + r - R up to 0.468423, more than a contact overlaps); the wall must enclose the bed: R >= 4.46842"),
    ("wall_larger_than_box", bed(R=5.0, L=5.0) + wall(5.5) + "run 0\n",
     "Fix granvib/wall: the cylinder (x from -5.5 to 5.5) does not fit in the box (x from -5 to 5)"),
    ("wall_center_off_box", ONE + "fix w all granvib/wall 3 0.68 1e5 center 4 0\nrun 0\n",
     "Fix granvib/wall: the cylinder (x from 1 to 7) does not fit in the box (x from -6 to 6)"),
    ("wall_triclinic", SETUP.format(pot=POT, style="sphere", bnd="p p f").replace(
        "region box block -6 6 -6 6 -1 10 units box",
        "region box prism -6 6 -6 6 -1 10 1.0 0 0 units box") + SPHERE + wall(3.0) + "run 0\n",
     "Fix granvib/wall requires an orthogonal simulation box"),
    # 2d
    ("wall_2d", ONE.replace("units lj\n", "units lj\ndimension 2\n").replace(
        "-1 10 units box", "-0.5 0.5 units box").replace("boundary f f f", "boundary f f p")
     .replace("0 0 2 units box", "0 2 0 units box") + wall(5.0),
     "Fix granvib/wall requires a 3d simulation (dimension 2 is not supported)"),
    ("base_2d", ONE.replace("units lj\n", "units lj\ndimension 2\n").replace(
        "-1 10 units box", "-0.5 0.5 units box").replace("boundary f f f", "boundary f f p")
     .replace("0 0 2 units box", "0 2 0 units box") + BASE,
     "Fix granvib/base requires a 3d simulation (dimension 2 is not supported)"),
    ("ledger_2d", ONE.replace("units lj\n", "units lj\ndimension 2\n").replace(
        "-1 10 units box", "-0.5 0.5 units box").replace("boundary f f f", "boundary f f p")
     .replace("0 0 2 units box", "0 2 0 units box") + LEDGER,
     "Fix granvib/ledger requires a 3d simulation (dimension 2 is not supported)"),
    # atoms with the base
    ("atoms_below_base", ONE + "fix b all granvib/base 0.348 1.13 0.88 1e5 z0 3.0\nrun 0\n",
     "Fix granvib/base: 1 of 1 atoms in group all lie below the base or overlap it (z_b = 3 now"),
    ("base_below_fixed_box", ONE + "fix b all granvib/base 0.5 1.13 0.88 1e5 z0 -0.8\nrun 0\n",
     "Fix granvib/base: the base goes down to z0 - A = -1.3, below the fixed ('f') lower z "
     "boundary of the box at -1"),
    ("base_period_unresolved", ONE + "fix b all granvib/base 0.01 1000 0.88 1e5\nrun 0\n",
     "Fix granvib/base timestep 0.0001 resolves the base period 1/nu = 0.001 with only 10 steps "
     "(at least 20 are needed"),
    # keywords given twice
    ("base_keyword_twice", "fix b all granvib/base 0.3 1.1 0.88 1e5 waveform sine waveform "
     "sawtooth\n", "Fix granvib/base keyword waveform is given twice"),
    ("wall_keyword_twice", "fix w all granvib/wall 5 0.68 1e5 center 0 0 center 1 0\n",
     "Fix granvib/wall keyword center is given twice"),
    ("ledger_keyword_twice", BASE + WALL + POW
     + "fix l all granvib/ledger base base wall wall power pow base base\n",
     "Fix granvib/ledger keyword base is given twice"),
    # the ledger's companions and gravity
    ("ledger_power_group", "group one id 1\n" + GRAV + BASE + WALL
     + "compute pow one granvib/power\n" + LEDGER + "run 0\n",
     "Fix granvib/ledger must use the same group as compute pow"),
    ("ledger_no_wall_fixed_box", GRAV + BASE + POW
     + "fix l all granvib/ledger base base power pow\n",
     "Fix granvib/ledger without keyword wall requires periodic x and y boundaries"),
    ("gravity_up", "fix grav all gravity 1.0 vector 0 0 1\n" + BASE + WALL + POW + LEDGER
     + "run 0\n",
     "Fix granvib/ledger: gravity points up (+z, got (0, 0, 1)); the base pushes along +z"),
    ("gravity_varies", "variable g equal 1.0+step*1e-3\n"
     + "fix grav all gravity v_g vector 0 0 -1\n" + BASE + WALL + POW + LEDGER + "run 5\n",
     "Fix granvib/ledger: the vector of fix gravity grav changed during the run (g_z -1 -> "),
    # between runs, while the ledger integrates
    ("delete_atoms", bed() + BASE + wall(5.0) + POW + LEDGER + "run 20\n"
     + "region top block INF INF INF INF 2.0 INF units box\ndelete_atoms region top\nrun 20\n",
     "Fix granvib/ledger: the number of atoms in group all changed from"),
    ("evaporate_during_run", bed() + BASE + wall(5.0) + POW + LEDGER
     + "region top block INF INF INF INF 2.0 INF units box\n"
     + "fix evap all evaporate 10 5 top 4928\nrun 50\n",
     "changed from {n} to {m} during the run (atoms lost, evaporated or deposited?)"),
    ("velocity_between_runs", FULL + "run 10\nvelocity all set 0 0 -1\nrun 10\n",
     "Fix granvib/ledger: the kinetic energy changed between runs"),
    ("displace_between_runs", FULL + "run 10\ndisplace_atoms all move 0 0 0.5 units box\n"
     "run 10\n", "Fix granvib/ledger: the potential energy changed between runs"),
    ("density_between_runs", FULL + "run 10\nset group all density 3.0\nrun 10\n",
     "Fix granvib/ledger: the mass of group all changed from"),
    ("gravity_redefined_between_runs", FULL + "run 10\nfix grav all gravity 2.0 vector 0 0 -1\n"
     "run 10\n", "Fix granvib/ledger: gravity changed while the ledger integrates (sum of g_z "
     "from -1 to -2)"),
    ("base_redefined_between_runs", bed() + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 300\n"
     + BASE_HIGH + "run 10\n",
     "Fix granvib/ledger: the work of fix base is 0, not"),
]


@pytest.mark.parametrize("name,text,msg", ERRORS, ids=[c[0] for c in ERRORS])
def test_error(tmp_path, lmp_exists, name, text, msg):
    if not text.lstrip().startswith(("include", "\ninclude")) and "create_box" not in text:
        text = ONE + text
    if name == "evaporate_during_run":
        # 5 atoms per 10 steps from the region: the count after the first evaporation
        _, out = run_lmp(bed() + "run 0\n", tmp_path)
        n = int([l.split()[1] for l in out.splitlines()
                 if l.startswith("Created ") and l.split()[1].isdigit()][0])
        msg = msg.format(n=n, m=n - 5)
    expect_error(tmp_path, text, msg)


# --------------------------------------------------------------------------------------------
# out-of-range indices through the library interface (extract_fix): a LAMMPS error, not 0.0
# --------------------------------------------------------------------------------------------
def _clean_env():
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    env["PYTHONPATH"] = os.path.join(ROOT, "python")
    env["GRANVIB_LIB"] = os.path.join(os.path.dirname(os.path.dirname(LMP)), "lib",
                                      "libgranvib.so")
    return env


@pytest.mark.parametrize("fix,index,msg", [
    ("ledger", 20, "Fix granvib/ledger global vector index 21 is out of range (1-20)"),
    ("ledger", -1, "Fix granvib/ledger global vector index 0 is out of range (1-20)"),
    ("base", 6, "Fix granvib/base global vector index 7 is out of range (1-6)"),
    ("wall", 4, "Fix granvib/wall global vector index 5 is out of range (1-4)"),
    ("ledger", 19, None),    # the last one is fine
])
def test_extract_fix_index(tmp_path, lmp_exists, fix, index, msg):
    lib = _clean_env()["GRANVIB_LIB"]
    if not os.path.exists(lib):
        pytest.skip(f"needs libgranvib.so of the Debian build (python/granvib loads it), not at "
                    f"{lib}: a plugin or package build has none")
    inp = tmp_path / "in.extract"
    inp.write_text(FULL + "run 10\n")
    code = (
        "import granvib\n"
        "from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR\n"
        "lmp = granvib.lammps(cmdargs=['-log', 'none', '-nocite'])\n"
        f"lmp.file({str(inp)!r})\n"
        f"print('VALUE', lmp.extract_fix({fix!r}, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, {index}))\n")
    p = subprocess.run(["/usr/bin/python3", "-c", code], cwd=str(tmp_path), env=_clean_env(),
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                       timeout=120)
    if msg is None:
        assert p.returncode == 0 and "VALUE " in p.stdout, p.stdout[-2000:]
    else:
        assert p.returncode != 0, p.stdout[-2000:]
        assert msg in first_error(p.stdout)


# --------------------------------------------------------------------------------------------
# restart: a base or wall restored with other values, and the pair's limit_damping flag
# --------------------------------------------------------------------------------------------
RESTART_HEAD = """
include {pot}
units lj
atom_style sphere
boundary p p m
comm_modify vel yes
read_restart {rst}
"""
PAIR = "pair_style gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0\npair_coeff * *\n"
RESTART_TAIL = ("neighbor 0.2 bin\nneigh_modify delay 0 every 1 check yes\n"
                "fix integ all nve/sphere\nfix grav all gravity 1.0 vector 0 0 -1\n")
BASE_RST = BASE_HIGH


@pytest.fixture(scope="module")
def restart_files(tmp_path_factory):
    if not os.path.exists(LMP):
        pytest.skip(f"lmp_granvib not found at {LMP}")
    d = tmp_path_factory.mktemp("rst")
    run_lmp(bed() + BASE_RST + wall(5.0) + POW + LEDGER + "run 300\nwrite_restart plain.rst\n"
            + LEDGER_PRINT, d)
    run_lmp(bed().replace("0.0 0.0 0\n", "0.0 0.0 0 limit_damping\n") + BASE_RST + wall(5.0)
            + POW + LEDGER + "run 300\nwrite_restart limited.rst\n", d, name="in.limited")
    return d


RESTARTS = [
    ("same_values_continue", "plain", PAIR, BASE_RST + wall(5.0) + POW + LEDGER + "run 10\n",
     None),
    ("base_frequency", "plain", PAIR,
     BASE_RST.replace("1.13", "1.2"),
     "Fix granvib/base base: frequency nu 1.2 differs from 1.13 in the restart file"),
    ("base_waveform", "plain", PAIR,
     BASE_RST.replace("z0", "waveform sine z0"),
     "Fix granvib/base base: waveform sine differs from sawtooth in the restart file"),
    ("base_amplitude", "plain", PAIR,
     BASE_RST.replace("0.348", "0.3"),
     "Fix granvib/base base: amplitude A 0.3 differs from 0.348 in the restart file"),
    ("base_kn", "plain", PAIR, BASE_RST.replace("${gv_kn_base}", "2e5"),
     "Fix granvib/base base: kn 200000 differs from"),
    ("wall_radius", "plain", PAIR, BASE_RST + wall(4.9),
     "Fix granvib/wall wall: radius R 4.9 differs from 5 in the restart file"),
    ("wall_center", "plain", PAIR,
     BASE_RST + "fix wall all granvib/wall 5 ${gv_c_wall} ${gv_kn_wall} center 0.1 0\n",
     "Fix granvib/wall wall: center xc 0.1 differs from 0 in the restart file"),
    ("ledger_base_new_id", "plain", PAIR,
     BASE_RST.replace("fix base", "fix b2") + wall(5.0) + POW
     + "fix ledger all granvib/ledger base b2 wall wall power pow\nrun 10\n",
     "Fix granvib/ledger: the work of fix b2 is 0, not"),
    # read_restart leaves limit_damping unset; the restored base sets it from its record
    ("limit_damping_restored", "limited", "", BASE_RST + wall(5.0) + POW + LEDGER + "run 10\n",
     None),
    # a pair_style restated after the restored fixes must keep the flag of the restart file
    ("limit_damping_changed", "limited", "", BASE_RST + wall(5.0) + PAIR + "run 10\n",
     "Fix granvib/base: pair style gran/hooke has limit_damping = 0 but had 1 when the restart "
     "file was written (the fix restored it from there; a pair_style restated after the fix "
     "must keep it)"),
]


@pytest.mark.parametrize("name,rst,pair,cmds,msg", RESTARTS, ids=[c[0] for c in RESTARTS])
def test_restart(tmp_path, restart_files, name, rst, pair, cmds, msg):
    text = (RESTART_HEAD.format(pot=POT, rst=os.path.join(str(restart_files), rst + ".rst"))
            + pair + RESTART_TAIL + cmds)
    if msg is None:
        _, out = run_lmp(text + LEDGER_PRINT, tmp_path)
        led = tagged(out, "LEDGER")
        assert abs(led[RPAR]) < 1e-9 * abs(led[EB]) + 1e-9
        assert abs(led[RPERP]) < 1e-9 * abs(led[EB]) + 1e-9
    else:
        expect_error(tmp_path, text, msg)


PRINT_X = 'print "X $(xcm(all,x):%.17g) $(xcm(all,z):%.17g) $(vcm(all,z):%.17g) $(ke:%.17g)"\n'


@pytest.mark.parametrize("rst,flag", [("plain", ""), ("limited", " limit_damping")])
def test_limit_damping_from_restart_is_deterministic(tmp_path, restart_files, rst, flag):
    """read_restart leaves the flag of gran/hooke unset (2021 to 2026): the restored base sets
    it from its record, so a continuation without pair_style, one restating it after the fixes
    as it was, and one restating it before the fixes give the same trajectory to all digits."""
    head = RESTART_HEAD.format(pot=POT, rst=os.path.join(str(restart_files), rst + ".rst"))
    pair = PAIR.replace(" 0\n", " 0" + flag + "\n", 1)
    body = BASE_RST + wall(5.0) + POW + LEDGER
    runs = {"none": head + RESTART_TAIL + body,
            "after": head + RESTART_TAIL + body + pair,
            "before": head + pair + RESTART_TAIL + body}
    out = {}
    for k, text in runs.items():
        d = tmp_path / k
        d.mkdir()
        _, o = run_lmp(text + "run 300\n" + PRINT_X + LEDGER_PRINT, d)
        out[k] = (tagged(o, "X"), tagged(o, "LEDGER"))
    assert out["none"] == out["after"] == out["before"]
    led = out["none"][1]
    assert abs(led[RPAR]) < 1e-9 * abs(led[EB]) + 1e-9


# --------------------------------------------------------------------------------------------
# warnings
# --------------------------------------------------------------------------------------------
def test_short_window_warns(tmp_path, lmp_exists):
    out = expect_warning(tmp_path, FULL + "run 100\n",
                         "Fix granvib/ledger: its window t = 0.01 is only 0.0113 base periods")
    assert "see the doc page" in out


def test_long_window_does_not_warn(tmp_path, lmp_exists):
    # 20 periods of a fast, small base in 2100 steps
    text = (ONE + GRAV + "fix base all granvib/base 0.001 100 ${gv_c_base} ${gv_kn_base}\n" + WALL
            + POW + LEDGER + "run 2100\n")
    rc, out = run_lmp(text, tmp_path)
    assert "base periods" not in out


# --------------------------------------------------------------------------------------------
# correct results: every unit style, a periodic bed without a wall
# --------------------------------------------------------------------------------------------
FTM2V = {"lj": 1.0, "real": 1.0 / 48.88821291 / 48.88821291, "metal": 1.0 / 1.0364269e-4,
         "si": 1.0, "cgs": 1.0, "electron": 0.937582899, "micro": 1.0, "nano": 1.0}


def _rebound(tmp_path, units, geometry, e=0.68, kn=100.0):
    """One unit-mass sphere of diameter 1 hitting the base (along -z) or the wall (along +x);
    returns (measured restitution, dt/t_c used)."""
    w0 = math.sqrt(kn * FTM2V[units])
    le = math.log(e)
    gam = -2.0 * le * w0 / math.sqrt(math.pi ** 2 + le ** 2)
    omega = math.sqrt(w0 ** 2 - 0.25 * gam ** 2)
    tc = math.pi / omega
    dt = tc / 100.0
    v = 0.05 * w0    # peak overlap ~ v / w0 = 0.05 (a tenth of the radius)
    gap = 0.01
    nrun = math.ceil((gap / v + 3.0 * tc) / dt)
    if geometry == "base":
        where, vel = f"0 0 {0.5 + gap}", f"0 0 {-v}"
        fix = f"fix c all granvib/base 0.0 1.0 {e} {kn}\n"
        out_v, sign = "vz", 1.0
    else:
        where, vel = f"{2.5 - gap} 0 2", f"{v} 0 0"
        fix = f"fix c all granvib/wall 3.0 {e} {kn}\n"
        out_v, sign = "vx", -1.0
    text = (f"units {units}\natom_style sphere\natom_modify map array\nboundary f f f\n"
            "region box block -5 5 -5 5 -2 6 units box\ncreate_box 1 box\n"
            f"create_atoms 1 single {where} units box\n"
            "set group all diameter 1.0\nset group all mass 1.0\n"
            f"timestep {dt!r}\nfix integ all nve/sphere\nvelocity all set {vel} units box\n"
            + fix + f"run {nrun}\n" + f'print "RESULT $({out_v}[1]:%.15g)"\n')
    _, out = run_lmp(text, tmp_path)
    assert "WARNING: Fix granvib" not in out, out[-2000:]
    return sign * tagged(out, "RESULT")[0] / v


@pytest.mark.parametrize("units", list(FTM2V))
@pytest.mark.parametrize("geometry,e", [("base", 0.88), ("wall", 0.68)])
def test_restitution_in_every_unit_style(tmp_path, lmp_exists, units, geometry, e):
    got = _rebound(tmp_path, units, geometry, e=e)
    assert got == pytest.approx(e, rel=5e-3), f"units {units}: restitution {got}, not {e}"


def test_periodic_bed_without_wall(tmp_path, lmp_exists):
    """A bed in a periodic x-y box with no side wall: the ledger runs with E_pw = 0 and closes."""
    text = (bed(R=4.5, rfill=3.9, L=4.5) + BASE + POW
            + "fix ledger all granvib/ledger base base power pow\nrun 3000\n" + LEDGER_PRINT)
    _, out = run_lmp(text, tmp_path)
    led = tagged(out, "LEDGER")
    assert led[EB] > 1.0
    assert led[EW] == 0.0 and led[BETAW] == 0.0
    assert abs(led[RPAR]) < 1e-9 * abs(led[EB]) + 1e-9
    assert abs(led[RPERP]) < 1e-9 * abs(led[EB]) + 1e-9


def test_ledger_closes_in_real_units(tmp_path, lmp_exists):
    """units real: a few unit-mass spheres bouncing on the base in a cylinder with gravity; the
    contacts use ftm2v, so the timestep check accepts dt = t_c/100 and the ledger closes."""
    f = FTM2V["real"]
    kn = 100.0
    tc = math.pi / math.sqrt(kn * f)    # roughly; dt well below t_c/20
    dt = tc / 100.0
    text = (
        "units real\natom_style sphere\nboundary p p m\ncomm_modify vel yes\n"
        "region box block -6 6 -6 6 -1 30 units box\ncreate_box 1 box\n"
        "lattice sc 1.0\nregion fill cylinder z 0 0 3.5 0.6 3.0 units box\n"
        "create_atoms 1 region fill\nset group all diameter 1.0\nset group all mass 1.0\n"
        "velocity all create 300.0 4928 loop geom\n"
        f"pair_style gran/hooke {kn} 0.0 {2.0 * math.sqrt(kn / f) * 0.1:.6g} 0.0 0.0 0\n"
        "pair_coeff * *\nneighbor 0.2 bin\nneigh_modify delay 0 every 1 check yes\n"
        f"timestep {dt!r}\nfix integ all nve/sphere\n"
        "fix grav all gravity 1.0e-4 vector 0 0 -1\n"
        "fix base all granvib/base 0.3 2.0e-4 0.88 100.0\n"
        "fix wall all granvib/wall 5.0 0.68 100.0\ncompute pow all granvib/power\n"
        + LEDGER + "run 3000\n" + LEDGER_PRINT)
    _, out = run_lmp(text, tmp_path)
    led = tagged(out, "LEDGER")
    scale = max(abs(x) for x in led[1:9])
    assert scale > 0.0
    assert abs(led[RPAR]) < 1e-9 * scale
    assert abs(led[RPERP]) < 1e-9 * scale


# --------------------------------------------------------------------------------------------
# the checks that reduce over ranks give the same message on 2 MPI ranks
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["wall_inside_bed_R4", "delete_atoms", "atoms_below_base"])
def test_error_two_ranks(tmp_path, lmp_exists, name):
    text, msg = {c[0]: (c[1], c[2]) for c in ERRORS}[name]
    if "create_box" not in text:
        text = ONE + text
    expect_error(tmp_path, text, msg, np=2)


def test_continued_runs_pass_every_check(tmp_path, lmp_exists):
    """Positive control: a fluidizing bed run in three pieces (with a timestep change) passes
    the start-of-run checks of base, wall and ledger, and the ledger still closes."""
    text = (bed() + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 1500\nrun 1500\n"
            + "timestep $(0.5*v_gv_dt)\nrun 1000\n" + LEDGER_PRINT)
    _, out = run_lmp(text, tmp_path)
    led = tagged(out, "LEDGER")
    assert led[EB] > 0.0
    assert abs(led[RPAR]) < 1e-9 * abs(led[EB]) + 1e-9
    assert abs(led[RPERP]) < 1e-9 * abs(led[EB]) + 1e-9
