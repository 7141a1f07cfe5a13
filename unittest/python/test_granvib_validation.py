"""Validation tier (ctest -L validation; pytest -m validation): the soft engine against the hard
engine through `granvib`, on the small scene (N = 200, R = 5, the headline driving). About a
minute on one core."""
import math

import pytest
from _granvib_run import granvib_run

from granvib import hard, repo_root, soft
from granvib import results as res

pytestmark = pytest.mark.validation

SCENE = repo_root() / "examples" / "scenes" / "small.toml"
SETS = ["run.equilibrate=20", "run.average=40"]


def run(engine, out, extra=()):
    return granvib_run(SCENE, engine, out, SETS + list(extra))


@pytest.mark.skipif(not hard.binary().exists() or not soft.lmp_binary().exists(),
                    reason="granvib-edmd or lmp_granvib not built (tools/build.sh; CI builds them)")
def test_soft_beta_agrees_with_hard_beta(tmp_path):
    hs = [tmp_path / f"hard{k}" for k in range(3)]
    for k, d in enumerate(hs):
        run("hard", d, [f"run.seed={7 + k}"])
    m = res.merge(hs, tmp_path / "hard")
    s = run("soft", tmp_path / "soft", ["soft.tc=0.01", "soft.maps=false"])
    sigma = math.hypot(m["beta_err"], s["beta_err"])
    assert abs(s["beta"] - m["beta"]) < max(3 * sigma, 0.03 * m["beta"]), (s["beta"], m["beta"],
                                                                           sigma)
    # the soft ledger closes; both engines are near a steady state
    assert abs(s["balance"]["par_residual"]) < 1e-6 and abs(s["balance"]["perp_residual"]) < 1e-6
    assert abs(s["beta_wall"] - s["beta"]) < 0.1 * s["beta"]
