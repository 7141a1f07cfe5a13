"""Helpers for the GRANVIB LAMMPS tests: run lmp_granvib (serial or mpirun) on an input text.

Environment: GRANVIB_LMP = path of lmp_granvib or of a LAMMPS loading the plugin (set by CTest),
GRANVIB_ROOT = repository root, GRANVIB_LMP_SERIAL = 1 for a LAMMPS built without MPI (runs on
more than one rank are skipped: mpirun would start independent serial copies),
GRANVIB_LMP_PRELUDE = a line put before every input (a "plugin load ..." for LAMMPS versions that
do not load plugins from LAMMPS_PLUGIN_PATH at start-up).
"""
import os
import re
import shutil
import subprocess

import pytest

ROOT = os.environ.get("GRANVIB_ROOT",
                      os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
LMP = os.environ.get("GRANVIB_LMP", os.path.join(ROOT, "build", "bin", "lmp_granvib"))
EXAMPLES = os.path.join(ROOT, "examples", "vibrobed")
POTENTIALS = os.path.join(ROOT, "potentials")
TC_LEVELS = ["1e-2", "3e-3", "1e-3", "3e-4", "1e-4"]


def potential_file(tc):
    return os.path.join(POTENTIALS, f"granvib_c0.91_cw0.68_cb0.88_tc{tc}.inc")


def run_lmp(text, tmpdir, np=1, variables=None, check=True, name="in.test", timeout=600,
            args=(), env=None):
    """Write text to tmpdir/name and run it; returns (returncode, combined output).
    args: more command-line arguments (e.g. -sf omp); env: more environment variables."""
    path = os.path.join(str(tmpdir), name)
    prelude = os.environ.get("GRANVIB_LMP_PRELUDE")
    if prelude:
        text = prelude + "\n" + text
    with open(path, "w") as f:
        f.write(text)
    cmd = [LMP, "-in", path, "-log", "none", "-echo", "screen"] + list(args)
    if np > 1 and os.environ.get("GRANVIB_LMP_SERIAL") == "1":
        pytest.skip("serial LAMMPS build: runs on several ranks need an MPI build")
    if np > 1:
        mpirun = shutil.which("mpirun")
        cmd = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    for k, v in (variables or {}).items():
        cmd += ["-var", k, str(v)]
    full_env = dict(os.environ, **env) if env else None
    p = subprocess.run(cmd, cwd=str(tmpdir), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True, timeout=timeout, env=full_env)
    if check and p.returncode != 0:
        raise AssertionError(f"lmp_granvib failed ({p.returncode}):\n{p.stdout[-4000:]}")
    return p.returncode, p.stdout


def tagged(out, tag):
    """Numbers of the last output line starting with tag (as printed by the print command)."""
    lines = [l for l in out.splitlines() if l.startswith(tag + " ")]
    assert lines, f"no line {tag} in output:\n{out[-3000:]}"
    return [float(x) for x in lines[-1].split()[1:] if re.match(r"^[-+0-9.eEna]", x)]


def small_example_vars(**kw):
    v = {"potdir": POTENTIALS}
    v.update(kw)
    return v


@pytest.fixture
def lmp_exists():
    if not os.path.exists(LMP):
        pytest.skip(f"lmp_granvib not found at {LMP}")
    return LMP
