"""fix granvib/base kinematics: sawtooth and sine z_b(t), v_b(t), z0 and phase keywords."""
import math

import pytest

from conftest import potential_file, run_lmp, tagged

INPUT = """
include {pot}
units lj
atom_style sphere
boundary f f f
region box block -5 5 -5 5 -2 10 units box
create_box 1 box
create_atoms 1 single 0 0 8 units box
set group all diameter 1.0
set group all density 1.909859317102744
timestep ${{gv_dt}}
fix integ all nve/sphere
fix base all granvib/base 0.348 1.25 0.88 ${{gv_kn_base}} {opts}
run {n}
print "MOTION $(f_base[2]:%.15g) $(f_base[3]:%.15g) $(f_base[4]:%.15g)"
"""


def motion(tmp_path, opts, n):
    _, out = run_lmp(INPUT.format(pot=potential_file("1e-2"), opts=opts, n=n), tmp_path)
    return tagged(out, "MOTION")


@pytest.mark.parametrize("n,z,v", [(1000, 0.174, 1.74), (3000, 0.174, -1.74), (7000, -0.174, 1.74), (6000, -0.348, 1.74)])
def test_sawtooth(tmp_path, lmp_exists, n, z, v):
    # nu = 1.25, dt = 1e-4: period 8000 steps; speed 4 A nu = 1.74
    zb, vb, nc = motion(tmp_path, "", n)
    assert zb == pytest.approx(z, abs=1e-12) and vb == pytest.approx(v, rel=1e-12) and nc == 0


def test_sine_z0_phase(tmp_path, lmp_exists):
    zb, vb, _ = motion(tmp_path, "waveform sine z0 0.5 phase 0.25", 1000)
    s = 0.25 + 1.25 * 0.1
    assert zb == pytest.approx(0.5 + 0.348 * math.sin(2 * math.pi * s), abs=1e-12)
    assert vb == pytest.approx(2 * math.pi * 1.25 * 0.348 * math.cos(2 * math.pi * s), abs=1e-12)
