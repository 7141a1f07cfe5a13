"""Validation tier (ctest -L validation; pytest -m validation): a bed periodic in x and y
(`[system] geometry = "periodic"`) run by both engines from the same initial state, described by
the output contract: the same keys, columns and bins; the temperatures and the dissipation
profiles agree within the combined errors; without a wall the perpendicular channel has no sink
but the pairs, so beta -> 0 in both (within errors) and beta_wall is undefined in both. About
half a minute on one core."""
import math

import pytest
from _granvib_run import granvib_run

from granvib import compare, contract, hard, soft
from granvib import results as res

pytestmark = pytest.mark.validation

SCENE = """
[system]
geometry = "periodic"
box_x = 10.0
box_y = 10.0
particles = 300
[base]
amplitude = 0.348
frequency = 4.52
[run]
equilibrate = 100
average = 100
blocks = 8
[bins]
dr = 1.0
dz = 0.5
zmax = 20
attribution = "particles"
"""


@pytest.mark.skipif(not hard.binary().exists() or not soft.lmp_binary().exists(),
                    reason="granvib-edmd or lmp_granvib not built (tools/build.sh; CI builds them)")
def test_periodic_bed_hard_against_soft(tmp_path):
    scene = tmp_path / "periodic.toml"
    scene.write_text(SCENE)
    h = granvib_run(scene, "hard", tmp_path / "hard", [])
    s = granvib_run(scene, "soft", tmp_path / "soft", [])
    assert contract.differences(tmp_path / "hard", tmp_path / "soft") == []
    for run in (h, s):
        assert run["steady"]["verdict"] == "steady", run["steady"]
        assert run["D_pw"] == 0.0 and run["beta_wall"] is None
        assert abs(run["beta"]) < 3 * run["beta_err"], (run["beta"], run["beta_err"])
        assert abs(run["balance"]["par_residual"]) < 1e-9
        assert abs(run["balance"]["perp_residual"]) < 1e-9
    for a in ("x", "z"):
        sigma = math.hypot(h["T_err"][a], s["T_err"][a])
        assert abs(h["T"][a] - s["T"][a]) < 3 * sigma, (a, h["T"][a], s["T"][a], sigma)
    ha, sa = res.load_run(tmp_path / "hard"), res.load_run(tmp_path / "soft")
    for q in ("D_pp_par", "D_pp_perp", "T_x", "T_z"):
        d = compare.profile_diff(ha["z"], sa["z"], q)
        assert d["nbins"] >= 20 and d["chi2"] < 2.0 and d["within2"] > 0.85, (q, d)
