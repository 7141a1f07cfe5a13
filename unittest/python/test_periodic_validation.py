"""Validation tier (ctest -L validation; pytest -m validation): a bed periodic in x and y
(`[system] geometry = "periodic"`) run by both engines from the same initial state, described by
the output contract: the same keys, columns and bins; the temperatures and the dissipation
profiles agree within the errors of three seeds each; without a wall the perpendicular channel has
no sink but the pairs, so beta -> 0 in both (within errors) and beta_wall is undefined in both.
About a minute on one core."""
import math

import numpy as np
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


SEEDS = (1, 2, 3)
SOFT = ["soft.tc=0.003"]    # stiff: the rates' finite-t_c bias ~ -2 %


def mean_err(values, errors):
    """The seeds' mean; its error the larger of the seed-to-seed spread and the runs' own block
    errors combined (in this bed a run's 8 blocks of 12.4 time units underestimate its error:
    T_x 27.89 +- 0.24, 27.46 +- 0.22, 28.06 +- 0.34, 27.12 +- 0.56 over four hard seeds)."""
    v = np.asarray(values, float)
    k = len(v)
    own = math.sqrt(np.nansum(np.square(errors))) / k
    return float(v.mean()), max(float(v.std(ddof=1)) / math.sqrt(k), own)


@pytest.mark.skipif(not hard.binary().exists() or not soft.lmp_binary().exists(),
                    reason="granvib-edmd or lmp_granvib not built (tools/build.sh; CI builds them)")
def test_periodic_bed_hard_against_soft(tmp_path):
    scene = tmp_path / "periodic.toml"
    scene.write_text(SCENE)
    runs = {"hard": [], "soft": []}
    for engine in runs:
        for seed in SEEDS:
            d = tmp_path / f"{engine}{seed}"
            run = granvib_run(scene, engine, d, [f"run.seed={seed}"] +
                              (SOFT if engine == "soft" else []))
            runs[engine].append(res.load_run(d))
            assert run["steady"]["verdict"] == "steady", run["steady"]
            assert run["D_pw"] == 0.0 and run["beta_wall"] is None
            assert abs(run["balance"]["par_residual"]) < 1e-9
            assert abs(run["balance"]["perp_residual"]) < 1e-9
    assert contract.differences(runs["hard"][0]["dir"], runs["soft"][0]["dir"]) == []
    S = {e: [r["summary"] for r in rs] for e, rs in runs.items()}
    # no wall: the pairs only move energy between the directions, beta -> 0
    for e in S:
        b, eb = mean_err([s["beta"] for s in S[e]], [s["beta_err"] for s in S[e]])
        assert abs(b) < 3 * eb, (e, b, eb)
    for a in ("x", "z"):
        (th, eh), (ts, es) = (mean_err([s["T"][a] for s in S[e]], [s["T_err"][a] for s in S[e]])
                              for e in ("hard", "soft"))
        assert abs(th - ts) < 3 * math.hypot(eh, es), (a, th, eh, ts, es)
    # the z profiles, bin by bin, against the errors of the seeds' means
    for q in ("D_pp_par", "D_pp_perp", "T_x", "T_z"):
        prof = {}
        for e, rs in runs.items():
            ys = np.array([r["z"][q] for r in rs])
            es = np.array([r["z"][q + "_err"] for r in rs])
            prof[e] = {"z": rs[0]["z"]["z"], "eta": rs[0]["z"]["eta"], q: np.nanmean(ys, axis=0),
                       q + "_err": np.array([mean_err(ys[:, k], es[:, k])[1]
                                             for k in range(ys.shape[1])])}
        d = compare.profile_diff(prof["hard"], prof["soft"], q)
        assert d["nbins"] >= 20 and d["chi2"] < 2.0 and d["within2"] > 0.85, (q, d)
