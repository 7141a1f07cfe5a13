"""Single collisions at every shipped stiffness level: restitution within 0.5% of c_b, c_w, c.

No gravity, so that the measured ratio of normal speeds is the contact's restitution alone.
"""
import pytest

from conftest import TC_LEVELS, potential_file, run_lmp, tagged

HEAD = """
include {pot}
units lj
atom_style sphere
atom_modify map array
boundary f f f
region box block -5 5 -5 5 -2 6 units box
create_box 1 box
comm_modify vel yes
"""
TAIL = """
set group all diameter 1.0
set group all density 1.909859317102744
timestep ${{gv_dt}}
fix integ all nve/sphere
variable nrun equal ceil((0.03/{v}+3.0*${{gv_tc}})/${{gv_dt}})
run ${{nrun}}
"""


def base_input(tc, v=2.0):
    return (HEAD.format(pot=potential_file(tc)) + "create_atoms 1 single 0 0 0.52 units box\n"
            + TAIL.format(v=v).replace("run ${nrun}", "")
            + f"velocity all set 0 0 {-v}\n"
            + "fix base all granvib/base 0.0 1.0 ${gv_c_base} ${gv_kn_base}\n"
            + "run ${nrun}\n"
            + 'print "RESULT $(vz[1]:%.15g) $(f_base[1]:%.15g) $(f_base[4]:%.15g)"\n')


def wall_input(tc, v=2.0):
    return (HEAD.format(pot=potential_file(tc)) + "create_atoms 1 single 2.48 0 2 units box\n"
            + TAIL.format(v=v).replace("run ${nrun}", "")
            + f"velocity all set {v} 0 0\n"
            + "fix wall all granvib/wall 3.0 ${gv_c_wall} ${gv_kn_wall}\n"
            + "run ${nrun}\n"
            + 'print "RESULT $(vx[1]:%.15g) $(f_wall[1]:%.15g) $(f_wall[2]:%.15g)"\n')


def pair_input(tc, v=1.0):
    return (HEAD.format(pot=potential_file(tc))
            + "create_atoms 1 single -0.51 0 2 units box\ncreate_atoms 1 single 0.51 0 2 units box\n"
            + "pair_style gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0\npair_coeff * *\n"
            + TAIL.format(v=2 * v).replace("run ${nrun}", "")
            + f"velocity all set {v} 0 0\n"
            + "group right id 2\n"
            + f"velocity right set {-v} 0 0\n"
            + "compute pow all granvib/power\n"
            + "run ${nrun}\n"
            + 'print "RESULT $(vx[1]:%.15g) $(vx[2]:%.15g)"\n')


@pytest.mark.parametrize("tc", TC_LEVELS)
def test_base_rebound(tmp_path, lmp_exists, tc):
    _, out = run_lmp(base_input(tc), tmp_path)
    vz, eb, ncontact = tagged(out, "RESULT")
    e = vz / 2.0
    assert ncontact == 0
    assert abs(e / 0.88 - 1.0) < 0.005, f"c_b measured {e}"
    # energy given by the still base = kinetic energy change
    assert abs(eb - 0.5 * (vz * vz - 4.0)) < 1e-9 * 2.0


@pytest.mark.parametrize("tc", TC_LEVELS)
def test_wall_rebound(tmp_path, lmp_exists, tc):
    _, out = run_lmp(wall_input(tc), tmp_path)
    vx, ew, ncontact = tagged(out, "RESULT")
    e = -vx / 2.0
    assert ncontact == 0
    assert abs(e / 0.68 - 1.0) < 0.005, f"c_w measured {e}"
    assert abs(ew - 0.5 * (vx * vx - 4.0)) < 1e-9 * 2.0


@pytest.mark.parametrize("tc", TC_LEVELS)
def test_pair_rebound(tmp_path, lmp_exists, tc):
    _, out = run_lmp(pair_input(tc), tmp_path)
    v1, v2 = tagged(out, "RESULT")
    e = (v2 - v1) / 2.0
    assert abs(v1 + v2) < 1e-12
    assert abs(e / 0.91 - 1.0) < 0.005, f"c measured {e}"


@pytest.mark.parametrize("gap", [0.0, 0.0013, 0.0031, 0.0047, 0.0066, 0.0089])
def test_restitution_any_contact_phase(tmp_path, lmp_exists, gap):
    """The contact may begin anywhere inside a step: c_w (the most damped) still within 0.5%."""
    text = wall_input("1e-2").replace("single 2.48 0 2", f"single {2.48 + gap} 0 2")
    _, out = run_lmp(text, tmp_path)
    vx = tagged(out, "RESULT")[0]
    assert abs(-vx / 2.0 / 0.68 - 1.0) < 0.005, f"c_w measured {-vx / 2.0}"
    text = base_input("1e-2").replace("single 0 0 0.52", f"single 0 0 {0.52 - gap}")
    _, out = run_lmp(text, tmp_path)
    vz = tagged(out, "RESULT")[0]
    assert abs(vz / 2.0 / 0.88 - 1.0) < 0.005, f"c_b measured {vz / 2.0}"
