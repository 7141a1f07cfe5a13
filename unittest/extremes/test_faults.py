"""Faults: killed runs resume to the same result; an interrupted sweep resumes without
rerunning finished points and without corrupt partial outputs.

- hard engine: SIGTERM and SIGINT mid-run (the engine checkpoints and exits 130), and SIGKILL
  after a periodic checkpoint; `--resume DIR` then gives the same summary.json (all but the
  performance block) and the same profile CSVs as an uninterrupted run, bit for bit.
- `granvib sweep` with the real hard engine: Ctrl-C (SIGINT to the process group), SIGTERM to
  the sweep process, and SIGKILL of the group midway, then the same command again; the
  interrupted point's result equals an uninterrupted run of it.
- LAMMPS write_restart / read_restart continuation of the ledger is already covered by
  unittest/lammps/test_ledger.py::test_restart_continuation (1 and 2 ranks): not repeated.
"""
import json
import os
import signal
import subprocess
import time

import pytest

from conftest import EDMD, PY, ROOT, SCENES, clean_env, need, run

SMALL = os.path.join(SCENES, "small.toml")
# about 1.5e6 events per second of wall time: ~2e6 events per 400 time units, so this is 5 s
# or more, long enough to be hit after the first progress line (1 s)
LONG = ["--set", "run.equilibrate=5", "--set", "run.average=2000"]


def _summary(d):
    s = json.load(open(os.path.join(d, "summary.json")))
    s.pop("performance", None)
    s["scene"]["run"].pop("checkpoint_interval", None)    # wall-clock setting, not physics
    return s


def _same_result(a, b):
    assert _summary(a) == _summary(b), "resumed summary differs from the uninterrupted run"
    for f in ("profiles_rz.csv", "profiles_z.csv"):
        assert open(os.path.join(a, f)).read() == open(os.path.join(b, f)).read(), f


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    need(EDMD)
    d = str(tmp_path_factory.mktemp("ref") / "full")
    p = run([EDMD, SMALL, "--quiet", "--out", d] + LONG, timeout=300)
    assert p.returncode == 0, p.out
    return d


def _start(out, extra=()):
    return subprocess.Popen([EDMD, SMALL, "--out", out] + LONG + list(extra),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=clean_env())


def _wait_progress(p, n=1):
    """Read progress lines (at most one a second) until the n-th: the run is under way."""
    seen = 0
    lines = []
    while seen < n:
        line = p.stdout.readline()
        if not line:
            break
        lines.append(line)
        if line.startswith("t = "):
            seen += 1
    return lines


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_hard_signal_then_resume_is_identical(tmp_path, reference, sig):
    out = str(tmp_path / "run")
    p = _start(out)
    _wait_progress(p)
    p.send_signal(sig)
    rest, _ = p.communicate(timeout=60)
    if p.returncode == 0:
        pytest.skip("run finished before the signal (machine too fast for this scene)")
    assert p.returncode == 130, rest
    assert f"interrupted (signal {int(sig)})" in rest, rest
    assert os.path.exists(os.path.join(out, "checkpoint.bin"))
    assert not os.path.exists(os.path.join(out, "summary.json"))    # no partial result
    r = run([EDMD, "--resume", out, "--quiet"], timeout=300)
    assert r.returncode == 0, r.out
    _same_result(reference, out)


def test_hard_sigkill_after_checkpoint_then_resume_is_identical(tmp_path, reference):
    out = str(tmp_path / "run")
    p = _start(out, ["--set", "run.checkpoint_interval=0.3"])
    ck = os.path.join(out, "checkpoint.bin")
    t0 = time.time()
    while not os.path.exists(ck) and p.poll() is None and time.time() - t0 < 60:
        time.sleep(0.02)
    time.sleep(0.45)    # probably between two checkpoints, maybe while writing one
    p.kill()
    p.communicate(timeout=30)
    if p.returncode == 0:
        pytest.skip("run finished before SIGKILL")
    assert p.returncode == -signal.SIGKILL
    assert os.path.exists(ck) and not os.path.exists(os.path.join(out, "summary.json"))
    r = run([EDMD, "--resume", out, "--quiet"], timeout=300)
    assert r.returncode == 0, r.out
    _same_result(reference, out)


def test_hard_repeated_interrupts(tmp_path, reference):
    """Interrupted three times (resume, interrupt again...): still the same result."""
    out = str(tmp_path / "run")
    p = _start(out)
    _wait_progress(p)
    p.send_signal(signal.SIGTERM)
    p.communicate(timeout=60)
    for _ in range(2):
        if p.returncode == 0:
            break
        p = subprocess.Popen([EDMD, "--resume", out], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, env=clean_env())
        _wait_progress(p)
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=60)
    if p.returncode != 0:
        r = run([EDMD, "--resume", out, "--quiet"], timeout=300)
        assert r.returncode == 0, r.out
    _same_result(reference, out)


# ------------------------------------------------------------------------------------------
# granvib sweep
# ------------------------------------------------------------------------------------------
def _sweep_file(tmp_path, out, average=1000.0):
    f = tmp_path / "faults.toml"
    f.write_text(f"""[sweep]
name = "faults"
scene = "{SMALL}"
engine = "hard"
out = "{out}"
jobs = 1
[set]
"run.equilibrate" = 5.0
"run.average" = {average}
[vary]
"run.seed" = [1, 2, 3, 4]
""")
    return f


def _sweep(f, **kw):
    env = clean_env({"GRANVIB_EDMD": EDMD})
    return subprocess.Popen([PY, "-m", "granvib", "sweep", str(f), "--quiet"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, **kw)


def _wait_first_point(out, p, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout and p.poll() is None:
        if os.path.exists(os.path.join(out, "p000_seed-1", "summary.json")):
            return True
        time.sleep(0.05)
    return False


def _descendants_alive(pid_pattern):
    r = subprocess.run(["pgrep", "-f", "--", pid_pattern], capture_output=True, text=True)
    return [l for l in r.stdout.split() if l]


def _check_resumed(out, done_before):
    names = [f"p00{i}_seed-{i + 1}" for i in range(4)]
    for n in names:
        s = json.load(open(os.path.join(out, n, "summary.json")))    # valid JSON everywhere
        assert s["engine"] == "hard" and s["scene"]["run"]["seed"] == int(n[-1])
    for n, (mtime, text) in done_before.items():
        path = os.path.join(out, n, "summary.json")
        assert os.stat(path).st_mtime_ns == mtime, f"{n} was run again"
        assert open(path).read() == text
    assert not [f for f in os.listdir(out) if f.endswith(".partial")]
    rows = [l for l in open(os.path.join(out, "data.csv")) if not l.startswith("#")]
    assert len(rows) == 5, rows


def _finished(out):
    d = {}
    for n in os.listdir(out):
        path = os.path.join(out, n, "summary.json")
        if not n.endswith(".partial") and os.path.exists(path):
            d[n] = (os.stat(path).st_mtime_ns, open(path).read())
    return d


def _kill_leftovers(out):
    for pid in _descendants_alive(f"--out {out}/"):
        try:
            os.kill(int(pid), signal.SIGKILL)
        except (ProcessLookupError, ValueError):
            pass


def _reference_point(tmp_path, seed, average):
    """The same point run uninterrupted by `granvib run` (what the sweep runs for it)."""
    d = tmp_path / f"ref_seed{seed}"
    p = run([PY, "-m", "granvib", "run", SMALL, "--engine", "hard", "--out", str(d), "--quiet",
             "--set", "run.equilibrate=5.0", "--set", f"run.average={average}", "--set",
             f"run.seed={seed}"], timeout=300, env=clean_env({"GRANVIB_EDMD": EDMD}))
    assert p.returncode == 0, p.out
    return str(d)


@pytest.mark.parametrize("how", ["SIGINT-group", "SIGTERM-parent", "SIGKILL-group"])
def test_sweep_interrupted_resumes_without_rerunning(tmp_path, how):
    """Interrupted after its first point, then run again: finished points are not rerun, no
    .partial folder is left, every summary is valid, and the interrupted point (continued from
    its checkpoint or rerun) gives the same result as an uninterrupted run of it."""
    need(EDMD)
    out = str(tmp_path / "out")
    f = _sweep_file(tmp_path, out)
    p = _sweep(f)
    if not _wait_first_point(out, p):
        p.kill()
        pytest.fail("first point never finished:\n" + p.communicate()[0])
    time.sleep(0.5)
    if how == "SIGTERM-parent":
        p.send_signal(signal.SIGTERM)    # `kill PID`: the sweep stops its points itself
    else:
        os.killpg(p.pid, signal.SIGINT if how.startswith("SIGINT") else signal.SIGKILL)
    text, _ = p.communicate(timeout=60)
    assert "Traceback" not in text, text
    time.sleep(0.5)
    if how == "SIGKILL-group":
        # a SIGKILL cannot be forwarded: the points run in sessions of their own and stop
        # through their parent-death signal (test_sweep_sigkill_leaves_no_orphans); clean up
        # whatever is left as a user would
        _kill_leftovers(out)
    else:
        assert not _descendants_alive(f"--out {out}/"), "point runs survived the interrupt"
    before = _finished(out)
    interrupted = [n[:-8] for n in os.listdir(out) if n.endswith(".partial")]
    assert before and len(before) < 4, before
    assert interrupted, os.listdir(out)    # the point that was running when interrupted
    p = _sweep(f)
    text, _ = p.communicate(timeout=600)
    assert p.returncode == 0, text
    assert f"({len(before)} done)" in text, text
    _check_resumed(out, before)
    for n in interrupted:
        ref = _reference_point(tmp_path, int(n[-1]), 1000.0)
        _same_result(ref, os.path.join(out, n))


def test_sweep_sigkill_leaves_no_orphans(tmp_path):
    need(EDMD)
    out = str(tmp_path / "out")
    f = _sweep_file(tmp_path, out, average=4000.0)
    p = _sweep(f)
    try:
        if not _wait_first_point(out, p):
            pytest.fail("first point never finished")
        time.sleep(0.5)
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate(timeout=60)
        time.sleep(0.3)
        alive = _descendants_alive(f"--out {out}/")
        assert not alive, f"orphaned point processes still running: {alive}"
    finally:
        _kill_leftovers(out)
