"""Hard -> soft: the hard engine's final state (DIR/final.data) starts a soft run
(`granvib run --engine soft --start-from DIR`): the soft run's first state is the hard state
bit for bit, the base at the hard state's phase, the window from t = 0 unless [run] equilibrate
is given; a hard run of another bed is refused by key."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from granvib import contract, hard, soft
from granvib import scene as sc
from granvib import soft_input
from granvib.soft_params import SoftError
from test_snapshots import read_dump

SMALL = """
[system]
particles = 40
radius = 3.0
[base]
frequency = 1.7
[run]
average = 1.2
sample_interval = 0.02
blocks = 2
[soft]
tc = 0.02
"""


def read_data(path):
    """ids, positions and velocities of a LAMMPS data file (atom_style sphere)."""
    atoms, vel, section = {}, {}, None
    for line in path.read_text().splitlines()[1:]:
        t = line.split("#")[0].split()
        if not t:
            continue
        if t[0] in ("Atoms", "Velocities"):
            section = t[0]
            continue
        if section == "Atoms" and len(t) >= 7:
            atoms[int(t[0])] = [float(v) for v in t[4:7]]
        elif section == "Velocities" and len(t) >= 4:
            vel[int(t[0])] = [float(v) for v in t[1:4]]
    ids = sorted(atoms)
    return np.array(ids), np.array([atoms[i] + vel[i] for i in ids])


def granvib(*args):
    return subprocess.run([sys.executable, "-m", "granvib", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def hard_run(tmp_path_factory):
    if not hard.binary().exists():
        pytest.skip("granvib-edmd not built")
    d = tmp_path_factory.mktemp("start")
    (d / "small.toml").write_text(SMALL)    # (the soft runs' scene: no equilibrate given)
    r = granvib("run", d / "small.toml", "--engine", "hard", "--set", "run.equilibrate=0.3",
                "--out", d / "hard", "--quiet")
    assert r.returncode == 0, r.stderr
    return d


def test_hard_final_state_is_a_data_file_at_the_window_end(hard_run):
    h = hard_run / "hard"
    s = json.loads((h / "summary.json").read_text())
    assert soft_input.data_time(h / "final.data") == s["t_end"]
    ids, st = read_data(h / "final.data")
    assert list(ids) == list(range(1, 41))
    assert np.all(st[:, 2] >= 0.5 - 0.348 - 1e-9)    # above the base's lowest contact height
    assert np.all(np.hypot(st[:, 0], st[:, 1]) <= 3.0 - 0.5 + 1e-9)


def test_start_state_and_input(hard_run):
    scene = sc.load(hard_run / "small.toml")
    st = soft_input.start_state(scene, hard_run / "hard")
    t = json.loads((hard_run / "hard" / "summary.json").read_text())["t_end"]
    assert st["time"] == t
    ph = 1.7 * t - math.floor(1.7 * t)
    assert st["phase"] == (0.0 if min(ph, 1 - ph) < 1e-9 else ph)
    out = hard_run / "prep"
    p = soft.prepare(scene, out, start_from=hard_run / "hard")
    assert scene["run"]["equilibrate"] == 0.0 and p["neq"] == 0
    text = (out / "in.granvib").read_text()
    assert f"z0 0.0 phase {st['phase']:.17g}" in text
    assert "\nrun             " in text and text.count("\nrun ") == 1    # no transient
    # a given equilibrate is honoured
    scene = sc.load(hard_run / "small.toml", ["run.equilibrate=0.6"])
    p = soft.prepare(scene, hard_run / "prep2", start_from=hard_run / "hard")
    assert p["neq"] > 0 and p["window"]["start"] >= 0.6


@pytest.mark.parametrize("override, key", [("system.particles=41", "system.particles"),
                                           ("base.frequency=1.8", "base.frequency"),
                                           ("system.radius=3.5", "system.radius"),
                                           ("wall.restitution=0.5", "wall.restitution")])
def test_another_bed_is_refused_by_key(hard_run, override, key):
    scene = sc.load(hard_run / "small.toml", [override])
    with pytest.raises(SoftError, match=rf"its {key} = .* differs from this scene's"):
        soft_input.start_state(scene, hard_run / "hard")


def test_refusals(hard_run, tmp_path):
    scene = sc.load(hard_run / "small.toml")
    with pytest.raises(SoftError, match="no such run folder"):
        soft_input.start_state(scene, tmp_path / "nowhere")
    with pytest.raises(SoftError, match="no summary.json: not a finished run"):
        soft_input.start_state(scene, tmp_path)
    r = granvib("run", hard_run / "small.toml", "--engine", "hard", "--out", tmp_path / "x",
                "--start-from", hard_run / "hard")
    assert r.returncode == 2 and "needs --engine soft" in r.stderr


lmp = soft.lmp_binary()


@pytest.mark.skipif(not lmp.exists(), reason=f"{lmp} not built (tools/build.sh; CI builds it)")
def test_round_trip_hard_state_is_the_soft_runs_first_state(hard_run):
    out = hard_run / "soft"
    r = granvib("run", hard_run / "small.toml", "--engine", "soft", "--start-from",
                hard_run / "hard", "--set", "run.snapshot_interval=0.05", "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr + r.stdout
    ids, st = read_data(hard_run / "hard" / "final.data")
    first = read_dump(out / "snapshots.dump")[0]
    assert first[1] == 0 and first[0] == 0.0
    np.testing.assert_array_equal(first[4][:, 0], ids)
    np.testing.assert_array_equal(first[4][:, 2:8], st)    # positions and velocities, bit for bit
    s = json.loads((out / "summary.json").read_text())
    assert s["soft"]["start_from"]["time"] == soft_input.data_time(hard_run / "hard" /
                                                                   "final.data")
    assert s["t_start"] == 0.0 and s["scene"]["run"]["equilibrate"] == 0.0
    assert contract.check_run(out) == []
