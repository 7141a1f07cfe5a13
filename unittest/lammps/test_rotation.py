"""The ledger's rotational channel (f_ledger[14] Delta K_rot, [15] E_pp_rot, [16] its residual)
with tangential friction, rolling and twisting: the spin energy of an isolated colliding pair
against an independent computation from the angular velocities, closure in the vibrated bed for
every granular pair style with friction, restart continuation, and the integrator it needs."""
import os

import pytest

from conftest import POTENTIALS, potential_file, run_lmp, tagged
from test_pair_styles import KH, PAIRS, SMALL, TWO_SPHERES, trapz_file

T, EB, EW, EPAR, EPERP, DPHI, DKPAR, DKPERP, DEL, RPAR, RPERP, BETA, BETAW = range(13)
DKROT, EROT, RROT = 13, 14, 15
LEDGER = "print \"LEDGER " + " ".join(f"$(f_ledger[{i}]:%.17g)" for i in range(1, 17)) + "\"\n"

# the frictional laws of each style (rolling and twisting with pair style granular)
FRICTION = {
    "gran_hooke_history": PAIRS["hooke_history_friction"],
    "gran_hertz_history": PAIRS["hertz_friction"],
    "granular_hooke_linear_history_rolling_twisting":
        "pair_style granular\npair_coeff * * hooke ${gv_kn_pp} ${gv_gamma_pp} damping "
        "mass_velocity tangential linear_history $(2.0/7.0*v_gv_kn_pp) 0.5 0.5 "
        "rolling sds 1.0e3 5.0 0.1 twisting marshall\n",
    "granular_hertz_material_mindlin_rolling_twisting":
        "pair_style granular\npair_coeff * * hertz/material 1.0e6 0.5 0.3 tangential mindlin NULL "
        "1.0 0.4 damping tsuji rolling sds 1.0e3 5.0 0.1 twisting marshall\n",
    "granular_hertz_linear_history_rolling_twisting": PAIRS["granular_hertz_rolling_twisting"],
}

# two spinning spheres collide obliquely in a box periodic in x and y; a still base far below
# (the ledger needs one) never touches them; no gravity
ISOLATED = TWO_SPHERES.replace("BOUNDARY", "p p f") + """fix base all granvib/base 0.0 1.0 ${{gv_c_base}} ${{gv_kn_base}} z0 -3.5
compute pow all granvib/power
thermo_modify norm no
write_dump all custom w0.txt id omegax omegay omegaz modify sort id format float %.17g
fix ledger all granvib/ledger base base power pow
fix pw all ave/time 1 1 1 c_pow[1] c_pow[2] c_pow[3] file pw.txt format " %.17g"
run 3000
write_dump all custom w1.txt id omegax omegay omegaz modify sort id format float %.17g
"""


def spin_energy(path):
    """sum 1/2 I |omega|^2 of the two solid spheres (d = 1, m = 1: I = 2/5 m r^2 = 0.1) from
    the angular velocities of a dump file."""
    lines = open(path).read().split("ITEM: ATOMS")[1].split("\n")[1:]
    w = [float(x) for l in lines if l.strip() for x in l.split()[1:]]
    assert len(w) == 6
    return 0.5 * 0.1 * sum(x * x for x in w)


@pytest.mark.parametrize("style", sorted(FRICTION))
def test_isolated_pair_spin_energy(tmp_path, lmp_exists, style):
    """The ledger's Delta K_rot and E_pp_rot equal the change of sum 1/2 I omega^2 computed here
    from the angular velocities before and after (the spheres are apart at both ends, so the
    end-point terms vanish), and the trapezoidal sum of compute granvib/power's P_rot."""
    text = ISOLATED.format(pot=potential_file("1e-2"), pair=FRICTION[style]) + LEDGER
    _, out = run_lmp(text, tmp_path)
    k0 = spin_energy(os.path.join(str(tmp_path), "w0.txt"))
    k1 = spin_energy(os.path.join(str(tmp_path), "w1.txt"))
    dk = k1 - k0
    led = tagged(out, "LEDGER")
    (_, _, wrot), rows = trapz_file(os.path.join(str(tmp_path), "pw.txt"), 1e-4)
    assert rows[0][3] == 0.0 and rows[-1][3] == 0.0, "the spheres must be apart at both ends"
    assert abs(dk) > 1e-2 * k0, "friction must change the spin energy"
    assert led[DKROT] == pytest.approx(dk, rel=1e-12, abs=1e-14)
    assert led[EROT] == pytest.approx(dk, rel=1e-10, abs=1e-13)
    assert wrot == pytest.approx(dk, rel=1e-10, abs=1e-13)
    assert abs(led[RROT]) < 1e-12 * k0
    assert abs(led[RPAR]) < 1e-12 * k0 and abs(led[RPERP]) < 1e-12 * k0


def bed_text(pair, extra=""):
    text = open(SMALL).read()
    lines = text.splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith("pair_style"))
    lines[i:i + 2] = pair.strip().splitlines()
    return "\n".join(lines) + "\n" + LEDGER + extra


@pytest.mark.parametrize("style", sorted(FRICTION))
def test_bed_ledger_closes_with_spin(tmp_path, lmp_exists, style):
    """The vibrated bed with friction: the three residuals are round-off (< 1e-10 of E_b), the
    spin channel is not negligible, and E_pp_rot is the trapezoidal sum of compute granvib/power's
    P_rot."""
    v = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": 3000, "nthermo": 3000}
    text = bed_text(FRICTION[style]).replace(
        "run             ${nsteps}",
        'fix pw all ave/time 1 1 1 c_pow[1] c_pow[2] c_pow[3] file pw.txt format " %.17g"\n'
        "run             ${nsteps}")
    _, out = run_lmp(text, tmp_path, variables=v)
    led = tagged(out, "LEDGER")
    eb = abs(led[EB])
    assert eb > 10.0
    for i in (RPAR, RPERP, RROT):
        assert abs(led[i]) < 1e-10 * eb, f"residual ledger[{i + 1}] = {led[i]}, E_b = {eb}"
    assert abs(led[EROT]) > 1e-3 * eb and abs(led[DKROT]) > 1e-3 * eb
    (wpar, wperp, wrot), _ = trapz_file(os.path.join(str(tmp_path), "pw.txt"), 1e-4)
    assert wrot == pytest.approx(led[EROT], abs=1e-10 * eb)
    assert wpar == pytest.approx(led[EPAR], abs=1e-10 * eb)
    assert wperp == pytest.approx(led[EPERP], abs=1e-10 * eb)


def test_bed_frictionless_spin_channel_zero(tmp_path, lmp_exists):
    v = {"potdir": POTENTIALS, "nequil": 500, "nsteps": 500}
    _, out = run_lmp(bed_text(PAIRS["hertz_smooth"]), tmp_path, variables=v)
    led = tagged(out, "LEDGER")
    assert led[DKROT] == 0.0 and led[EROT] == 0.0 and led[RROT] == 0.0


RESTART = """
include {pot}
units lj
atom_style sphere
boundary p p m
comm_modify vel yes
read_restart {rst}
{pair}
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
fix integ all nve/sphere
fix grav all gravity 1.0 vector 0 0 -1
fix base all granvib/base 0.348 1.13 ${{gv_c_base}} ${{gv_kn_base}}
fix wall all granvib/wall 5.0 ${{gv_c_wall}} ${{gv_kn_wall}}
compute pow all granvib/power
fix ledger all granvib/ledger base base wall wall power pow
thermo_modify norm no
run 300
"""


@pytest.mark.parametrize("np", [1, 2])
def test_restart_continues_spin_channel(tmp_path, lmp_exists, np):
    """A ledger written to a restart file and continued in a new process: the spin columns go
    on as in an uninterrupted run (round-off: read_restart re-sorts the atoms), still closed."""
    pair = FRICTION["gran_hertz_history"]
    v = {"potdir": POTENTIALS, "nequil": 1500, "nsteps": 1000}
    _, out = run_lmp(bed_text(pair, "run 300\n" + LEDGER), tmp_path, np=np, variables=v)
    ref = tagged(out, "LEDGER")
    run_lmp(bed_text(pair, "write_restart granvib.rst\n"), tmp_path, np=np, variables=v)
    _, out = run_lmp(RESTART.format(pot=potential_file("1e-2"), rst="granvib.rst", pair=pair)
                     + LEDGER, tmp_path, np=np, name="in.restart")
    got = tagged(out, "LEDGER")
    assert "no rotational state" not in out
    eb = abs(ref[EB])
    assert abs(ref[EROT]) > 1e-3 * eb
    for i in (DKROT, EROT):
        assert got[i] == pytest.approx(ref[i], abs=1e-7 * eb), f"ledger[{i + 1}]"
    for led in (ref, got):
        for i in (RPAR, RPERP, RROT):
            assert abs(led[i]) < 1e-10 * eb


def test_spin_changed_between_runs_is_an_error(tmp_path, lmp_exists):
    v = {"potdir": POTENTIALS, "nequil": 500, "nsteps": 200}
    text = bed_text(FRICTION["gran_hertz_history"], "set atom 7 omega 1.0 0.0 0.0\nrun 10\n")
    rc, out = run_lmp(text, tmp_path, variables=v, check=False)
    assert rc != 0
    assert "the rotational kinetic energy changed between runs" in out


@pytest.mark.parametrize("integ,msg", [
    ("fix integ all nve",
     "exerts contact torques, and fix integ (style nve) integrates atoms of group all"),
    ("group low id <= 100\nfix integ low nve/sphere",
     "exerts contact torques, and 100 atoms of group all are not integrated by fix nve/sphere"),
])
def test_torques_need_nve_sphere(tmp_path, lmp_exists, integ, msg):
    v = {"potdir": POTENTIALS, "nequil": 0, "nsteps": 10}
    text = bed_text(FRICTION["gran_hertz_history"]).replace("fix             integ all nve/sphere",
                                                          integ)
    rc, out = run_lmp(text, tmp_path, variables=v, check=False)
    assert rc != 0
    assert "pair_style gran/hertz/history " + msg in out


def test_frictionless_hooke_accepts_fix_nve(tmp_path, lmp_exists):
    """Without contact torques the spin does not enter: any velocity-Verlet integrator."""
    v = {"potdir": POTENTIALS, "nequil": 0, "nsteps": 200}
    text = (open(SMALL).read() + LEDGER).replace("fix             integ all nve/sphere",
                                                 "fix integ all nve")
    _, out = run_lmp(text, tmp_path, variables=v)
    led = tagged(out, "LEDGER")
    assert abs(led[RPAR]) < 1e-10 * abs(led[EB]) + 1e-12
