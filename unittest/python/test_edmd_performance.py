"""summary.json's performance block covers the whole run, also across periodic checkpoints.

Regression: after a periodic checkpoint the engine reported the events and wall time of the last
stretch only, but the collisions of the whole run (collisions > events, collisions/s 5x too
high in a 20-minute sweep point)."""
import json
import subprocess

import pytest

from granvib import build_dir

EXE = build_dir() / "bin" / "granvib-edmd"
SCENE = ("[system]\nparticles = 200\nradius = 4.0\n[run]\nequilibrate = 5.0\naverage = 20.0\n"
         "checkpoint_interval = {ci}\n[hard]\ntc = 1e-4\n")


@pytest.mark.skipif(not EXE.exists(), reason="granvib-edmd not built")
def test_performance_counts_the_whole_run_across_checkpoints(tmp_path):
    runs = {}
    for name, ci in (("plain", 0.0), ("ckpt", 1e-4)):    # 1e-4 s: a checkpoint at every poll
        d = tmp_path / name
        d.mkdir()
        (d / "scene.toml").write_text(SCENE.format(ci=ci))
        subprocess.run([str(EXE), str(d / "scene.toml"), "--out", str(d), "--quiet"], check=True,
                       timeout=300)
        runs[name] = json.loads((d / "summary.json").read_text())
    a, b = runs["plain"]["performance"], runs["ckpt"]["performance"]
    assert (tmp_path / "ckpt" / "checkpoint.bin").exists()
    # the same trajectory, so the same totals; events include the collisions
    assert a["events"] == b["events"] and a["collisions"] == b["collisions"]
    assert b["events"] >= b["collisions"] > 0
    c = runs["ckpt"]["counts"]
    assert b["collisions"] >= c["pp"] + c["wall"] + c["base"]
    assert b["wall_seconds"] > 0
