"""Validation tier: the hard engine's block-average error bars are honest. Sixteen seeds of the
headline scene (examples/scenes/headline.toml, the paper's N = 2100, v_b = 1.57 system, 100 + 400
time units, about 30 s on two cores): the scatter of beta (and beta_wall) between seeds must be
comparable with the block error of one run. Blocks that are not whole base periods would give
block errors 3 - 5x the scatter (the energy flows are locked to the base phase and such blocks
alias it). With whole-period blocks the ratio sd / block error is 0.44 for beta
and 0.61 for beta_wall (per-kind TC clocks; 0.75 / 1.28 over 8 seeds with the shared clock): the
block errors are conservative by up to 2x, because each block carries its own stored-energy
change, which cancels over the window (adjacent blocks are anticorrelated)."""
import json
import statistics
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

from granvib import hard, repo_root

pytestmark = pytest.mark.validation
SCENE = repo_root() / "examples" / "scenes" / "headline.toml"


@pytest.mark.skipif(not hard.binary().exists(), reason="granvib-edmd not built")
def test_seed_scatter_matches_block_errors(tmp_path):
    def one(seed):
        out = tmp_path / f"s{seed}"
        subprocess.run([str(hard.binary()), str(SCENE), "--set", f"run.seed={seed}", "--out",
                        str(out), "--quiet"], check=True, timeout=600)
        return json.loads((out / "summary.json").read_text())

    with ThreadPoolExecutor(2) as ex:
        runs = list(ex.map(one, range(1, 17)))
    for key, err in (("beta", "beta_err"), ("beta_wall", "beta_wall_err")):
        sd = statistics.stdev(r[key] for r in runs)
        e = statistics.median(r[err] for r in runs)
        assert 0.3 < sd / e < 1.6, (key, sd, e)
    mean = statistics.mean(r["beta"] for r in runs)
    assert abs(mean - 0.1534) < 0.001, mean      # 16 seeds: 0.15338
