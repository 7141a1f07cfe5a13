"""The README's commands run as written: the first-run block is executed line by line from the
repository root (its build/ paths mapped to this build folder), and every repository path the
README names (tools/..., build/bin/..., doc/..., examples/...) exists."""
import os
import re
import shlex
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
BUILD = Path(os.environ.get("GRANVIB_BUILD", ROOT / "build"))


def first_run_block() -> list[str]:
    m = re.search(r"A first run of each:\n```sh\n(.*?)```", README, re.S)
    assert m, "README: no 'A first run of each' sh block"
    return [l for l in m.group(1).splitlines() if l.strip()]


@pytest.mark.parametrize("line", first_run_block())
def test_first_run_block_runs_as_written(line, tmp_path):
    words = shlex.split(line)
    exe = words[0]
    if exe.startswith("build/"):
        exe = str(BUILD / exe[len("build/"):])
        if not Path(exe).exists():
            pytest.skip(f"{exe} not built here")
    else:
        exe = str(ROOT / exe)
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"))
    r = subprocess.run([exe] + words[1:], cwd=ROOT, capture_output=True, text=True, timeout=300,
                       env=env)
    assert r.returncode == 0, (line, r.stdout[-2000:], r.stderr[-2000:])
    if "lmp_granvib" in exe:
        assert "LEDGER" in r.stdout and "ERROR" not in r.stdout, r.stdout[-2000:]


def test_every_path_the_readme_names_exists():
    paths = set(re.findall(r"`((?:tools|doc|examples|bench|python|src|unittest|potentials)/"
                           r"[A-Za-z0-9_./*-]*[A-Za-z0-9_*])", README))
    paths |= {p for p in re.findall(r"(?<![\w/])((?:tools|doc|examples|bench)/[\w./-]+\.\w+)",
                                    README)}
    missing = []
    for p in sorted(paths):
        if "*" in p:
            if not list(ROOT.glob(p)):
                missing.append(p)
        elif not (ROOT / p).exists():
            missing.append(p)
    assert not missing, f"README names paths that do not exist: {missing}"
    cache = BUILD / "CMakeCache.txt"
    no_bench = cache.exists() and "GRANVIB_WITH_BENCH:BOOL=OFF" in cache.read_text()
    for exe in set(re.findall(r"build/bin/([\w-]+)", README)):
        if exe == "lmp_granvib" and not (BUILD / "bin" / exe).exists():
            continue
        if no_bench and exe in ("granvib-edmd-bench", "granvib-memlat"):
            continue    # (a build without the benchmarks: the sanitizer build)
        assert (BUILD / "bin" / exe).exists(), f"README names build/bin/{exe}, not built"
