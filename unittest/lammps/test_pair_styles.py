"""compute granvib/power and the ledger on every granular pair style, with tangential friction,
rolling and twisting: powers against the kinetic-energy changes of an isolated colliding pair
(translational by direction and rotational), ledger closure, per-atom sums, 1 vs 2 ranks."""
import os

import pytest

from conftest import EXAMPLES, POTENTIALS, potential_file, run_lmp, tagged

SMALL = os.path.join(EXAMPLES, "in.vibrobed_small")
T, EB, EW, EPAR, EPERP, DPHI, DKPAR, DKPERP, DEL, RPAR, RPERP, BETA, BETAW = range(13)

# stiffness of the Hertz laws: about the gran/hooke contact time of the shipped file at the
# overlaps of these tests
KH = "$(10*v_gv_kn_pp)"
PAIRS = {
    "hooke_friction":
        "pair_style gran/hooke ${gv_kn_pp} NULL ${gv_gamma_pp} $(0.5*v_gv_gamma_pp) 0.5 1\n"
        "pair_coeff * *\n",
    "hooke_history_friction":
        "pair_style gran/hooke/history ${gv_kn_pp} NULL ${gv_gamma_pp} $(0.5*v_gv_gamma_pp) 0.5 1\n"
        "pair_coeff * *\n",
    "hertz_smooth":
        f"pair_style gran/hertz/history {KH} 0.0 ${{gv_gamma_pp}} 0.0 0.0 0\npair_coeff * *\n",
    "hertz_friction":
        f"pair_style gran/hertz/history {KH} NULL ${{gv_gamma_pp}} $(0.5*v_gv_gamma_pp) 0.5 1\n"
        "pair_coeff * *\n",
    "granular_hooke":
        "pair_style granular\npair_coeff * * hooke ${gv_kn_pp} ${gv_gamma_pp} damping mass_velocity "
        "tangential linear_history $(2.0/7.0*v_gv_kn_pp) 0.5 0.5\n",
    "granular_hertz_rolling_twisting":
        f"pair_style granular\npair_coeff * * hertz {KH} ${{gv_gamma_pp}} damping mass_velocity "
        "tangential linear_history 1.0e4 0.5 0.5 rolling sds 1.0e3 5.0 0.1 twisting marshall\n",
    "granular_hertz_material":
        "pair_style granular\npair_coeff * * hertz/material 1.0e6 0.5 0.3 tangential mindlin NULL "
        "1.0 0.4 damping tsuji\n",
}

# two spinning spheres about to collide obliquely (format keys pot, pair; BOUNDARY replaced by
# the boundary of the test's box)
TWO_SPHERES = """
include {pot}
units lj
atom_style sphere
atom_modify map array
boundary BOUNDARY
comm_modify vel yes
region box block -4 4 -4 4 -4 4 units box
create_box 1 box
create_atoms 1 single 0 0 0 units box
create_atoms 1 single 0.35 0.25 1.1 units box
set group all diameter 1.0
set group all density 1.909859317102744
{pair}
velocity all set 0 0 0
set atom 1 vx 0.2 vy 0.0 vz 1.0
set atom 2 vx -0.4 vy -0.3 vz -1.0
set atom 1 omega 0.0 3.0 1.0
set atom 2 omega 1.0 -2.0 -2.0
timestep ${{gv_dt}}
fix integ all nve/sphere
"""

PAIR_TEXT = TWO_SPHERES.replace("BOUNDARY", "f f f") + """compute pow all granvib/power
compute erot all erotate/sphere
variable kz equal 0.5*(mass[1]*vz[1]^2+mass[2]*vz[2]^2)
variable kxy equal 0.5*(mass[1]*(vx[1]^2+vy[1]^2)+mass[2]*(vx[2]^2+vy[2]^2))
thermo_style custom step c_erot
thermo 1000
thermo_modify norm no
run 0
print "K0 $(v_kz:%.17g) $(v_kxy:%.17g) $(c_erot:%.17g)"
fix pw all ave/time 1 1 1 c_pow[1] c_pow[2] c_pow[3] file pw.txt format " %.17g"
run 3000
print "K1 $(v_kz:%.17g) $(v_kxy:%.17g) $(c_erot:%.17g)"
"""


def trapz_file(path, dt):
    rows = [[float(x) for x in l.split()] for l in open(path) if not l.startswith("#")]
    steps = [int(r[0]) for r in rows]
    assert steps == list(range(steps[0], steps[0] + len(steps))), "one row per step"
    out = []
    for c in (1, 2, 3):
        p = [r[c] for r in rows]
        out.append(dt * (sum(p) - 0.5 * (p[0] + p[-1])))
    return out, rows


@pytest.mark.parametrize("style", sorted(PAIRS))
def test_isolated_pair_powers_match_kinetic_energy(tmp_path, lmp_exists, style):
    """An oblique collision of two spinning spheres: the time integrals of P_par, P_perp and
    P_rot equal the changes of K_z, K_xy and K_rot (velocity Verlet, no force before or after)."""
    text = PAIR_TEXT.format(pot=potential_file("1e-2"), pair=PAIRS[style])
    _, out = run_lmp(text, tmp_path)
    k0, k1 = tagged(out, "K0"), tagged(out, "K1")
    dk = [b - a for a, b in zip(k0, k1)]
    (wpar, wperp, wrot), rows = trapz_file(os.path.join(str(tmp_path), "pw.txt"), 1e-4)
    assert rows[0][1:] == [0.0, 0.0, 0.0] and rows[-1][1:] == [0.0, 0.0, 0.0], \
        "the spheres must be apart at both ends"
    assert max(abs(r[1]) for r in rows) > 1.0, "they must have collided"
    scale = sum(k0)
    assert wpar == pytest.approx(dk[0], abs=1e-10 * scale)
    assert wperp == pytest.approx(dk[1], abs=1e-10 * scale)
    assert wrot == pytest.approx(dk[2], abs=1e-10 * scale)
    assert sum(dk) < -1e-3 * scale, "the contact must dissipate"
    friction = style != "hertz_smooth"
    if friction:
        assert abs(dk[2]) > 1e-3 * scale, "friction must change the spin energy"
    else:
        assert dk[2] == 0.0 and all(r[3] == 0.0 for r in rows)


def small_text(pair):
    text = open(SMALL).read()
    lines = text.splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith("pair_style"))
    assert lines[i + 1].startswith("pair_coeff")
    lines[i:i + 2] = pair.strip().splitlines()
    extra = ("compute sp all reduce sum c_pow[1] c_pow[2] c_pow[3]\n"
             "thermo_style custom step c_pow[1] c_pow[2] c_pow[3] c_sp[1] c_sp[2] c_sp[3]\n"
             "run 0\n"
             'print "POW $(c_pow[1]:%.15g) $(c_pow[2]:%.15g) $(c_pow[3]:%.15g) '
             '$(c_sp[1]:%.15g) $(c_sp[2]:%.15g) $(c_sp[3]:%.15g)"\n')
    return "\n".join(lines) + "\n" + extra


@pytest.mark.parametrize("style", ["hertz_friction", "granular_hertz_rolling_twisting"])
def test_bed_ledger_closes_and_peratom_sums(tmp_path, lmp_exists, style):
    """The vibrated bed with a frictional Hertz law: the ledger closes to round-off, and the
    per-atom powers sum to the global ones."""
    v = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": 4000}
    _, out = run_lmp(small_text(PAIRS[style]), tmp_path, variables=v)
    led = tagged(out, "LEDGER")
    assert led[EB] > 10.0
    for r in (led[RPAR], led[RPERP]):
        assert abs(r) < 1e-9 * abs(led[EB]) + 1e-9
    assert led[EPAR] < 0.0
    g = tagged(out, "POW")
    assert abs(g[0]) + abs(g[1]) > 0.0
    for a, b in zip(g[:3], g[3:]):
        assert b == pytest.approx(a, rel=1e-10, abs=1e-12)


@pytest.mark.parametrize("style", ["hooke_history_friction", "granular_hertz_rolling_twisting"])
def test_bed_one_vs_two_ranks(tmp_path, lmp_exists, style):
    v = {"potdir": POTENTIALS, "nequil": 1000, "nsteps": 500}
    _, a = run_lmp(small_text(PAIRS[style]), tmp_path, variables=v)
    _, b = run_lmp(small_text(PAIRS[style]), tmp_path, np=2, variables=v)
    la, lb = tagged(a, "LEDGER"), tagged(b, "LEDGER")
    scale = max(abs(x) for x in la[1:9])
    for i in range(1, 9):
        assert abs(la[i] - lb[i]) <= 1e-7 * scale, f"ledger[{i + 1}] 1 rank {la[i]} 2 ranks {lb[i]}"
    for r in (lb[RPAR], lb[RPERP]):
        assert abs(r) < 1e-9 * abs(lb[EB]) + 1e-9
    pa, pb = tagged(a, "POW"), tagged(b, "POW")
    for x, y in zip(pa, pb):
        assert y == pytest.approx(x, rel=1e-6, abs=1e-9)
    for x, y in zip(pb[:3], pb[3:]):
        assert y == pytest.approx(x, rel=1e-10, abs=1e-12)


def test_unsupported_pair_style_named(tmp_path, lmp_exists):
    text = (f"include {potential_file('1e-2')}\nunits lj\natom_style sphere\nboundary f f f\n"
            "region box block -2 2 -2 2 -2 2 units box\ncreate_box 1 box\n"
            "create_atoms 1 single 0 0 0 units box\ncomm_modify vel yes\n"
            "pair_style hybrid gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0\n"
            "pair_coeff * * gran/hooke\nfix integ all nve/sphere\n"
            "compute pow all granvib/power\nthermo_style custom step c_pow[1]\nrun 0\n")
    rc, out = run_lmp(text, tmp_path, check=False)
    assert rc != 0
    assert "Compute granvib/power does not support pair_style hybrid" in out
