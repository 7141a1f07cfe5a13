"""Particle snapshots ([run] snapshot_interval): the hard engine's DIR/snapshots.dump and the
soft engine's `dump custom`, the same columns; the first frames of one scene in both engines
are the one initial state."""
import subprocess
from pathlib import Path
import sys

import numpy as np
import pytest

from granvib import hard, soft
from granvib import scene as sc
from granvib import soft_input

SMALL = """
[system]
particles = 40
radius = 3.0
[run]
equilibrate = 0.1
average = 0.2
sample_interval = 0.02
blocks = 4
snapshot_interval = 0.05
[soft]
tc = 0.02
"""
COLUMNS = "id type x y z vx vy vz radius".split()


def read_dump(path):
    """[(time, step, bounds, columns, rows as an array)] of a LAMMPS text dump."""
    lines = path.read_text().splitlines()
    frames, i, time = [], 0, None
    while i < len(lines):
        if lines[i] == "ITEM: TIME":
            time = float(lines[i + 1])
            i += 2
            continue
        assert lines[i] == "ITEM: TIMESTEP", lines[i]
        step = int(lines[i + 1])
        assert lines[i + 2] == "ITEM: NUMBER OF ATOMS"
        n = int(lines[i + 3])
        assert lines[i + 4].startswith("ITEM: BOX BOUNDS ")
        bounds = lines[i + 4][len("ITEM: BOX BOUNDS "):]
        assert lines[i + 8].startswith("ITEM: ATOMS ")
        cols = lines[i + 8].split()[2:]
        rows = np.array([[float(v) for v in r.split()] for r in lines[i + 9:i + 9 + n]])
        frames.append((time, step, bounds, cols, rows))
        i += 9 + n
        time = None
    return frames


@pytest.fixture
def scene_file(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


def test_soft_input_dumps_the_hard_columns(scene_file):
    scene = sc.load(scene_file)
    p = soft.plan(scene)
    assert p["snapshot_every"] == round(0.05 / p["dt"])
    text = soft_input.input_script(scene, p)
    dump = [l for l in text.splitlines() if l.startswith("dump ")]
    assert dump == [f"dump            snap all custom {p['snapshot_every']} snapshots.dump "
                    + " ".join(COLUMNS)]
    assert "dump_modify     snap time yes sort id format float %.17g" in text
    # before the first run: a frame at step 0
    assert text.index("dump ") < text.index("\nrun ")
    scene["run"]["snapshot_interval"] = 0.0
    off = soft_input.input_script(scene, soft.plan(scene))
    assert "\ndump " not in off and "snapshots.dump" not in off


@pytest.mark.skipif(not hard.binary().exists(), reason="granvib-edmd not built")
def test_hard_dump_frames(scene_file, tmp_path):
    out = tmp_path / "hard"
    r = subprocess.run([sys.executable, "-m", "granvib", "run", str(scene_file), "--engine",
                        "hard", "--out", str(out), "--quiet"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    frames = read_dump(out / "snapshots.dump")
    t_end = sc.averaging_window(sc.load(scene_file))["end"]
    assert len(frames) == int(np.floor(t_end / 0.05 + 1e-9)) + 1
    for k, (t, step, bounds, cols, rows) in enumerate(frames):
        assert step == k and t == pytest.approx(0.05 * k, abs=1e-12)
        assert bounds == "ff ff ff" and cols == COLUMNS
        assert list(rows[:, 0]) == list(range(1, 41))


lmp = soft.lmp_binary()


@pytest.mark.skipif(not lmp.exists() or not hard.binary().exists(),
                    reason=f"{lmp} or granvib-edmd not built (tools/build.sh; CI builds them)")
def test_soft_dump_has_the_hard_columns_and_starts_from_the_same_state(scene_file, tmp_path):
    dumps = {}
    for engine in ("hard", "soft"):
        out = tmp_path / engine
        r = subprocess.run([sys.executable, "-m", "granvib", "run", str(scene_file), "--engine",
                            engine, "--out", str(out), "--quiet"], capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 0, r.stderr + r.stdout
        dumps[engine] = read_dump(out / "snapshots.dump")
    h, s = dumps["hard"], dumps["soft"]
    assert [f[3] for f in s] == [COLUMNS] * len(s) and h[0][3] == COLUMNS
    assert s[0][0] == 0.0 and s[0][1] == 0
    p = soft.plan(sc.load(scene_file))
    steps = [f[1] for f in s]
    assert steps == list(range(0, steps[-1] + 1, p["snapshot_every"]))
    assert steps[-1] == (p["neq"] + p["navg"]) // p["snapshot_every"] * p["snapshot_every"]
    assert [f[0] for f in s] == pytest.approx([k * p["dt"] for k in steps], rel=1e-12, abs=0)
    # one initial state: the same ids, positions and velocities bit for bit
    np.testing.assert_array_equal(s[0][4][:, :8], h[0][4][:, :8])
    np.testing.assert_array_equal(s[0][4][:, 8], 0.5)


@pytest.mark.skipif(not hard.binary().exists(), reason="granvib-edmd not built")
def test_hard_resume_appends_the_missing_frames(tmp_path):
    """granvib-edmd --stop-at, then --resume: the dump of the uninterrupted run, byte for byte;
    a new run in the same folder starts the file afresh."""
    exe = str(hard.binary())
    scene = str(Path(__file__).resolve().parents[2] / "examples" / "scenes" / "small.toml")
    s = ["--set", "run.snapshot_interval=0.7", "--quiet"]
    full, split = tmp_path / "full", tmp_path / "split"
    subprocess.run([exe, scene, *s, "--out", str(full)], check=True, timeout=120)
    subprocess.run([exe, scene, *s, "--out", str(split), "--stop-at", "30.2"], check=True,
                   timeout=120)
    part = read_dump(split / "snapshots.dump")
    assert [f[1] for f in part] == list(range(44))    # t = 0 ... 30.1
    subprocess.run([exe, "--resume", str(split), "--quiet"], check=True, timeout=120)
    want = (full / "snapshots.dump").read_bytes()
    assert (split / "snapshots.dump").read_bytes() == want
    assert [f[1] for f in read_dump(full / "snapshots.dump")] == list(range(len(read_dump(
        full / "snapshots.dump"))))
    subprocess.run([exe, scene, *s, "--out", str(split)], check=True, timeout=120)
    assert (split / "snapshots.dump").read_bytes() == want
