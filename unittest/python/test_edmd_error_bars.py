"""Validation tier: the hard engine's block-average error bars are honest. Eight seeds of the
headline scene (examples/scenes/headline.toml, the paper's N = 2100, v_b = 1.57 system, 100 + 400
time units, about 30 s on one core): the scatter of beta (and beta_wall) between seeds must match
the block error of one run. With blocks that were not whole base periods (before f110214) the
block errors were 3 - 5x the scatter (the energy flows are locked to the base phase and the
blocks aliased it); with whole-period blocks (third session): sd 0.00028 against a median block
error of 0.00037 for beta, 0.00033 against 0.00026 for beta_wall."""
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
        runs = list(ex.map(one, range(1, 9)))
    for key, err in (("beta", "beta_err"), ("beta_wall", "beta_wall_err")):
        sd = statistics.stdev(r[key] for r in runs)
        e = statistics.median(r[err] for r in runs)
        assert 0.4 < sd / e < 2.5, (key, sd, e)
    mean = statistics.mean(r["beta"] for r in runs)
    assert abs(mean - 0.1530) < 0.002, mean      # doc/edmd.md, the validation headline value
