"""Numerical safety: inputs whose pair contacts are not resolved (too soft, too stiff for the
timestep, coefficients meant for another unit style, atoms overlapping from the start, a timestep
that makes elastic contacts gain energy) get a specific WARNING (or ERROR) naming the cause: the
timestep against the pair contact time (compute granvib/power), the largest pair overlap and the
sign of the pair work (fix granvib/ledger). Each case asserts its message; a safe bed gets none."""
import pytest

from conftest import run_lmp
from test_guard_rails import BASE_HIGH, LEDGER, LEDGER_PRINT, POT, POW, bed, wall

# two atoms in a box with gravity and a still base (no base work): the pair contacts alone
TWO = """
include {pot}
units lj
atom_style sphere
atom_modify map array
boundary f f m
comm_modify vel yes
region box block -6 6 -6 6 -1 10 units box
create_box 1 box
create_atoms 1 single 0 0 {z1} units box
create_atoms 1 single {x2} 0 {z2} units box
set group all diameter 1.0
set group all density 1.909859317102744
{pair}
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
timestep {dt}
fix integ all nve/sphere
fix grav all gravity 1.0 vector 0 0 -1
fix base all granvib/base 0.0 1.13 ${{gv_c_base}} ${{gv_kn_base}}
fix wall all granvib/wall 5.0 ${{gv_c_wall}} ${{gv_kn_wall}}
compute pow all granvib/power
fix ledger all granvib/ledger base base wall wall power pow
"""
HOOKE = "pair_style gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0\npair_coeff * *\n"


def two(pair=HOOKE, z1=0.6, x2=0.0, z2=3.0, dt="${gv_dt}"):
    return TWO.format(pot=POT, pair=pair, z1=z1, x2=x2, z2=z2, dt=dt)


def pair_bed(pair, dt="${gv_dt}"):
    """The small bed of the guard-rail tests on another pair style (and timestep)."""
    text = bed().replace(
        "pair_style gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0\npair_coeff * *\n", pair)
    return text.replace("timestep ${gv_dt}", f"timestep {dt}")


OVERLAP = "Fix granvib/ledger: atoms "
WORK = "Fix granvib/ledger: the pair contacts did positive work "
TC5 = "Compute granvib/power timestep "
# a stiff pair: kn 10^4 times the shipped one (t_c / 100 = dt)
STIFF = "$(1e4*v_gv_kn_pp)"

# a window whose pair work is negative while its last run's is positive: a damped pair (type
# 1) collides in the first run and dissipates about 99; an elastic, too stiff pair (type 2,
# the Hertz contact of granular_dt_positive_work below) collides in the second and gains 31
TWO_RUNS = f"""
include {POT}
units lj
atom_style sphere
atom_modify map array
boundary f f m
comm_modify vel yes
region box block -6 6 -6 6 -1 10 units box
create_box 2 box
create_atoms 1 single -0.51 -2 2 units box
create_atoms 1 single 0.51 -2 2 units box
create_atoms 2 single -0.55 2 2 units box
create_atoms 2 single 0.55 2 2 units box
set group all diameter 1.0
set group all density 1.909859317102744
pair_style granular
pair_coeff 1 1 hooke ${{gv_kn_pp}} $(20*v_gv_gamma_pp) damping mass_velocity tangential &
  linear_nohistory 0.0 0.0
pair_coeff 2 2 hertz $(3000*v_gv_kn_pp) 0.0 damping mass_velocity tangential &
  linear_nohistory 0.0 0.0
pair_coeff 1 2 hooke ${{gv_kn_pp}} 0.0 damping mass_velocity tangential linear_nohistory 0.0 0.0
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
timestep 0.001
fix integ all nve/sphere
fix grav all gravity 0.0 vector 0 0 -1
fix base all granvib/base 0.0 1.13 ${{gv_c_base}} ${{gv_kn_base}}
fix wall all granvib/wall 5.0 ${{gv_c_wall}} ${{gv_kn_wall}}
compute pow all granvib/power
fix ledger all granvib/ledger base base wall wall power pow
velocity all set 0 0 0
set atom 1 vx 10.0
set atom 2 vx -10.0
set atom 3 vx 1.0
set atom 4 vx -1.0
run 20
run 400
"""

# (id, input, kind, message): kind "warning" (the run ends normally) or "error"
CASES = [
    # atoms overlapping from the start: half a diameter
    ("overlap_at_start", two(z1=2.0, x2=0.5, z2=2.0) + "run 10\n", "warning",
     "Fix granvib/ledger: atoms 1 and 2 overlap by 0.5 of their contact distance r_i + r_j at "
     "step 0 (more than 0.05)"),
    # a bed written in reduced numbers under units real: the lattice spacing 0.75 is in
    # Angstrom, the atoms overlap by a quarter diameter
    ("real_units_bed", bed().replace("units lj", "units real") + BASE_HIGH + wall(5.0) + POW
     + LEDGER + "run 200\n", "warning",
     "overlap by 0.25 of their contact distance r_i + r_j at step 0 (more than 0.05): the pair "
     "contacts are not resolved (pair stiffness too low for the load or the speeds, coefficients "
     "meant for another unit style than units real"),
    # a pair spring 1000 times too soft for the bed's weight: the bed sinks into itself
    ("pair_too_soft", bed().replace("gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp}",
                                    "gran/hooke $(v_gv_kn_pp/1000) 0.0 $(v_gv_gamma_pp/30)")
     + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 800\n", "warning",
     "(more than 0.05): the pair contacts are not resolved"),
    # the same on pair granular (no contact-time check there: the overlap says it)
    ("granular_too_soft", pair_bed("pair_style granular\npair_coeff * * hooke $(v_gv_kn_pp/1000) "
                                   "$(v_gv_gamma_pp/30) damping mass_velocity tangential "
                                   "linear_nohistory 0.0 0.0\n")
     + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 800\n", "warning",
     "(more than 0.05): the pair contacts are not resolved"),
    # gran/hooke with tangential friction too stiff for dt (checked like the normal-only one)
    ("hooke_friction_stiff", pair_bed(f"pair_style gran/hooke {STIFF} NULL ${{gv_gamma_pp}} "
                                      "$(0.5*v_gv_gamma_pp) 0.5 1\npair_coeff * *\n")
     + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 0\n", "error",
     TC5 + "0.0001 exceeds t_c/5 = 1.999099496965004e-05 (pair contact time t_c = "
     "9.995497484825019e-05 for kn = 493924945.26758397"),
    ("hooke_history_stiff", pair_bed(f"pair_style gran/hooke/history {STIFF} NULL "
                                     "${gv_gamma_pp} $(0.5*v_gv_gamma_pp) 0.5 1\npair_coeff * *\n")
     + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 0\n", "error",
     "of pair_style gran/hooke/history, in units lj)"),
    ("hooke_history_dt_warning", pair_bed("pair_style gran/hooke/history $(100*v_gv_kn_pp) NULL "
                                          "${gv_gamma_pp} $(0.5*v_gv_gamma_pp) 0.5 1\n"
                                          "pair_coeff * *\n")
     + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 0\n", "warning",
     TC5 + "0.0001 exceeds t_c/20 = 4.99777"),
    ("hooke_friction_overdamped", pair_bed("pair_style gran/hooke ${gv_kn_pp} NULL "
                                           "$(100*v_gv_gamma_pp) 0.0 0.5 1\npair_coeff * *\n")
     + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 0\n", "error",
     "Compute granvib/power: pair contact is overdamped (kn = 49392.4945267584, gamma_n = "
     "1886.2135894248302, m_eff = 0.49999999999999994 of pair_style gran/hooke, in units lj)"),
    # Hertz: the contact time at the impact speed (the base's peak speed here)
    ("hertz_stiff", pair_bed("pair_style gran/hertz/history $(1e6*v_gv_kn_pp) 0.0 "
                             "${gv_gamma_pp} 0.0 0.0 0\npair_coeff * *\n")
     + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 0\n", "error",
     "(pair_style gran/hertz/history: contact time t_c = "),
    ("hertz_dt_warning", pair_bed("pair_style gran/hertz/history $(1e4*v_gv_kn_pp) NULL "
                                  "${gv_gamma_pp} $(0.5*v_gv_gamma_pp) 0.5 1\npair_coeff * *\n")
     + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 0\n", "warning",
     "exceeds t_c/20 = 4.4"),
    # the shipped lj coefficients under units metal: ftm2v = 9648, the pair damping rate
    # ftm2v gamma_n overdamps the spring
    ("lj_numbers_in_metal", bed().replace("units lj", "units metal") + BASE_HIGH + wall(5.0)
     + POW + LEDGER + "run 0\n", "error",
     "Compute granvib/power: pair contact is overdamped (kn = 49392.4945267584, gamma_n = "
     "18.8621358942483, m_eff = 0.49999999999999994 of pair_style gran/hooke, in units metal)"),
    # elastic Hertz contacts on pair granular (not checked against dt) at a timestep near
    # their contact time: the collisions are not resolved and the contacts gain energy
    ("granular_dt_positive_work",
     two(pair="pair_style granular\npair_coeff * * hertz $(3000*v_gv_kn_pp) 0.0 damping "
              "mass_velocity tangential linear_nohistory 0.0 0.0\n",
         z1=2.0, x2=1.05, z2=2.0, dt="0.001").replace("fix grav all gravity 1.0",
                                                      "fix grav all gravity 0.0")
     + "velocity all set 0 0 0\nset atom 1 vx 1.0\nset atom 2 vx -1.0\nrun 400\n",
     "warning", WORK),
    ("positive_work_last_run", TWO_RUNS, "warning",
     WORK + "30.6597 over the last run (base and wall work 0)"),
]


@pytest.mark.parametrize("name,text,kind,msg", CASES, ids=[c[0] for c in CASES])
def test_unsafe_numerics(tmp_path, lmp_exists, name, text, kind, msg):
    rc, out = run_lmp(text, tmp_path, check=False)
    lines = out.splitlines()
    if kind == "error":
        assert rc != 0, out[-2500:]
        errors = [l for l in lines if l.startswith("ERROR")]
        assert errors and msg in errors[0], f"expected {msg!r}, got {errors[:1]!r}"
    else:
        assert rc == 0, out[-2500:]
        warns = [l for l in lines if l.startswith("WARNING") and msg in l]
        assert len(warns) == 1, f"expected one WARNING with {msg!r} in:\n{out[-2500:]}"


def test_safe_bed_has_no_numerics_warning(tmp_path, lmp_exists):
    """Positive control: the shipped coefficients on a driven bed give none of these warnings,
    over a window long enough for the overlap check to run many times."""
    text = bed() + BASE_HIGH + wall(5.0) + POW + LEDGER + "run 3000\n" + LEDGER_PRINT
    _, out = run_lmp(text, tmp_path)
    bad = [l for l in out.splitlines()
           if l.startswith("WARNING") and (OVERLAP in l or WORK in l or TC5 in l)]
    assert not bad, bad
