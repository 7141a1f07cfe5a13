"""Shared by the validation tests: one `granvib run` (either engine) through Debian's python3,
its summary.json read back."""
import subprocess
import sys

from granvib import results as res


def granvib_run(scene, engine, out, sets=(), timeout=1800):
    cmd = [sys.executable, "-m", "granvib", "run", str(scene), "--engine", engine, "--out",
           str(out), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr + r.stdout
    return res.read_summary(out)
