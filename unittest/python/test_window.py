"""Both engines average over the same whole-period window: the hard engine's summary.json
against granvib.scene.averaging_window (the soft engine's plan), which asks granvib-scene for
Scene::window, the rule the engine runs."""
import json
import subprocess

import pytest

from granvib import build_dir
from granvib import scene as sc

EXE = build_dir() / "bin" / "granvib-edmd"


@pytest.mark.skipif(not EXE.exists(), reason="granvib-edmd not built")
@pytest.mark.parametrize("eq, avg, nu, blocks", [
    (2.0, 4.0, 1.13, 10), (1.5, 6.0, 2.26, 4), (0.0, 3.0, 0.565, 10), (3.0, 4.5, 11.3, 7)])
def test_hard_engine_window_matches_python_rule(tmp_path, eq, avg, nu, blocks):
    raw = {"system": {"particles": 60, "radius": 3.0},
           "base": {"frequency": nu},
           "run": {"equilibrate": eq, "average": avg, "blocks": blocks},
           "hard": {"tc": 1e-4}}
    (tmp_path / "s.toml").write_text(sc.to_toml(raw))
    subprocess.run([str(EXE), str(tmp_path / "s.toml"), "--out", str(tmp_path), "--quiet"],
                   check=True, timeout=300)
    s = json.loads((tmp_path / "summary.json").read_text())
    w = sc.averaging_window(sc.validate(raw))
    assert s["t_start"] == pytest.approx(w["start"], rel=1e-12, abs=1e-12)
    assert s["t_end"] == pytest.approx(w["end"], rel=1e-12)
    assert s["window"]["blocks"] == w["blocks"]
    assert s["window"]["periods_per_block"] == w["periods_per_block"]
    assert s["time"] == pytest.approx(w["end"] - w["start"], rel=1e-12)
