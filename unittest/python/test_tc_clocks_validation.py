"""Validation tier: the TC model's clocks at strong driving, against the soft-sphere engine
(which has no TC model). N = 700 in the headline cylinder, v_b = 7.86 (nu = 5.65), equilibrate
50, average 100, one run each (about 80 s). With one shared clock per particle, a particle
sliding along the wall (a wall hit every ~tc) has elastic pair collisions, and beta comes out
11 % high (0.773 against the soft engine's 0.69 - 0.70, doc/edmd.md "TC model"); with the default
clocks ("pairs": a pair collision looks at the partners' pair clocks only) the engines agree
within their errors."""
import math

import pytest
from _granvib_run import granvib_run

from granvib import hard, repo_root, soft

pytestmark = pytest.mark.validation

SCENE = repo_root() / "examples" / "scenes" / "headline.toml"
SETS = ["system.particles=700", "base.frequency=5.65", "run.equilibrate=50", "run.average=100",
        "hard.tc=1e-3", "bins.attribution=particles"]


def run(engine, out, extra=()):
    return granvib_run(SCENE, engine, out, SETS + list(extra))


@pytest.mark.skipif(not hard.binary().exists() or not soft.lmp_binary().exists(),
                    reason="granvib-edmd or lmp_granvib not built (tools/build.sh; CI builds them)")
def test_per_kind_tc_clocks_agree_with_soft_at_strong_driving(tmp_path):
    s = run("soft", tmp_path / "soft", ["soft.tc=0.01", "soft.maps=false"])
    pk = run("hard", tmp_path / "per-kind")
    sh = run("hard", tmp_path / "shared", ['hard.tc_clocks="shared"'])
    assert pk["counts"]["tc_elastic_pp"] < sh["counts"]["tc_elastic_pp"] / 3
    sig = math.hypot(pk["beta_err"], s["beta_err"])
    assert abs(pk["beta"] - s["beta"]) < max(3 * sig, 0.03 * s["beta"]), (pk["beta"], s["beta"])
    assert sh["beta"] - s["beta"] > 0.06 * s["beta"], (sh["beta"], s["beta"])
    # the pair dissipation is what the shared clock removed
    assert abs(pk["D_pp"] / s["D_pp"] - 1) < 0.1 and sh["D_pp"] / s["D_pp"] < 0.85
