"""The soft model's tangential spring-dashpot (granvib.physics.tangential_spring_dashpot)
against LAMMPS itself: an isolated sticking collision (mu large) gives back beta_0
(tools/tangential_restitution.py; doc/rough.md)."""
import importlib.util
import math
from pathlib import Path

import pytest

from granvib import physics, soft

TOOL = Path(__file__).resolve().parents[2] / "tools" / "tangential_restitution.py"


def tool():
    spec = importlib.util.spec_from_file_location("tangential_restitution", TOOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_relation_inverts_and_meets_the_normal_one():
    # planted: gamma_t without the factor q / (1 + q): this test and the LAMMPS ones fail
    for b0 in (1.0, 0.91, 0.4, 0.05, 0.0, -0.5, -0.95):
        kt, gt = physics.tangential_spring_dashpot(b0, 1e-3, 0.5, 0.4)
        assert physics.tangential_restitution(kt, gt, 0.5, 0.4, 1e-3) == pytest.approx(b0,
                                                                                     abs=1e-12)
    kn, gn = physics.spring_dashpot(0.91, 1e-3, 0.5)
    kt, gt = physics.tangential_spring_dashpot(0.91, 1e-3, 0.5, 0.4)
    assert kt / kn == pytest.approx(0.4 / 1.4) and gt / gn == pytest.approx(0.4 / 1.4)
    with pytest.raises(ValueError, match="tangential restitution must be in"):
        physics.tangential_spring_dashpot(-1.0, 1e-3, 0.5)
    assert physics.walton_beta(0.1, 0.4, 0.25, 0.91) == 0.4
    assert physics.walton_beta(3.0, 0.4, 0.25, 0.91) == pytest.approx(-1 + 0.25 * 1.91 * 3.5 / 3)


@pytest.mark.parametrize("kind, beta0, dt_fraction", [
    ("pair", 0.91, 0.02),          # beta_0 = c: the engine's default timestep
    ("pair", 0.4, 0.005),          # strong tangential damping needs the shorter step
    ("granular", 0.4, 0.005),
    ("bidisperse", 0.4, 0.005),    # d = 1, 2 and m = 1, 8: m_eff = 8/9 in the relation
    ("pair", -0.5, 0.005),         # undamped branch (its spring force ends with the contact)
])
def test_a_sticking_collision_in_lammps_gives_beta0(kind, beta0, dt_fraction):
    # planted: k_t from m_eff instead of the tangential mass m_eff q / (1 + q): beta -0.40 to
    # -0.92 instead of beta_0 (every case fails)
    if not soft.lmp_binary().exists():
        pytest.skip(f"{soft.lmp_binary()} not built")
    rows = tool().collide(kind, [5.0, 20.0], 1e-3, 0.91, beta0, 1e3, dt_fraction)
    for r in rows:
        assert r["beta_eff"] == pytest.approx(beta0, rel=0.01, abs=0.005), r
        assert r["e_eff"] == pytest.approx(0.91, rel=0.01)


def test_a_sliding_collision_follows_coulomb():
    # beyond Walton's transition the contact slides throughout: beta = -1 + mu (1+c)(1+1/q)/tan
    if not soft.lmp_binary().exists():
        pytest.skip(f"{soft.lmp_binary()} not built")
    r = tool().collide("pair", [75.0], 1e-3, 0.91, 0.4, 0.25, 0.02)[0]
    want = physics.walton_beta(math.tan(math.radians(75.0)), 0.4, 0.25, 0.91)
    assert r["beta_eff"] == pytest.approx(want, abs=0.005)
