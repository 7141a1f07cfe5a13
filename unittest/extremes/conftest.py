"""Helpers for the extremes/faults/bad-input tests: paths of the two engines and of the
`granvib` command, a runner that fails on any crash (signal, sanitizer report, traceback) or hang.

Environment (set by CTest, defaults for a plain `pytest unittest/extremes`):
  GRANVIB_ROOT  repository root          GRANVIB_BUILD  build folder (default ROOT/build)
"""
import os
import re
import shutil
import signal
import subprocess
import sys

import pytest

ROOT = os.environ.get("GRANVIB_ROOT",
                      os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
BUILD = os.environ.get("GRANVIB_BUILD", os.path.join(ROOT, "build"))
EDMD = os.environ.get("GRANVIB_EDMD_BIN", os.path.join(BUILD, "bin", "granvib-edmd"))
LMP = os.environ.get("GRANVIB_LMP", os.path.join(BUILD, "bin", "lmp_granvib"))
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
SCENES = os.path.join(ROOT, "examples", "scenes")
POTENTIALS = os.path.join(ROOT, "potentials")

CRASH_MARKS = ("Segmentation fault", "core dumped", "AddressSanitizer", "runtime error:",
               "terminate called", "Traceback (most recent call last)", "Aborted",
               "signal 11")


def clean_env(extra=None):
    """os.environ without the OMPI_/PMIX_ variables an in-process LAMMPS (MPI singleton) leaves
    behind (they break a child mpirun), plus PYTHONPATH for the granvib module."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    env["PYTHONPATH"] = os.path.join(ROOT, "python") + (
        os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["GRANVIB_BUILD"] = BUILD
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.update(extra or {})
    return env


def run(cmd, timeout=60, cwd=None, env=None, stdin=subprocess.DEVNULL):
    """Run cmd; returns CompletedProcess with .out = stdout + stderr. A timeout is a hang: the
    process group is killed and the test fails; a negative return code (signal) also fails."""
    p = subprocess.Popen(cmd, cwd=cwd, env=env or clean_env(), stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, stdin=stdin, text=True,
                         errors="replace", start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        pytest.fail(f"hang: {' '.join(map(str, cmd))} still running after {timeout} s\n"
                    f"{out[-2000:]}")
    p.out = out
    assert p.returncode >= 0, f"killed by signal {-p.returncode}: {cmd}\n{out[-3000:]}"
    for m in CRASH_MARKS:
        assert m not in out, f"crash marker {m!r} in output of {cmd}:\n{out[-3000:]}"
    return p


def need(path):
    if not os.path.exists(path):
        pytest.skip(f"{path} not built (tools/build.sh)")
    return path


def tagged(out, tag):
    lines = [l for l in out.splitlines() if l.startswith(tag + " ")]
    assert lines, f"no line {tag} in output:\n{out[-3000:]}"
    return [float(x) for x in lines[-1].split()[1:] if re.match(r"^[-+0-9.eEna]", x)]


def mpirun():
    return shutil.which("mpirun")
