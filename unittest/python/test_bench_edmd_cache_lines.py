"""bench/edmd/cache_lines.py: lines per event from valgrind's cache simulation of the bench's
timed window (smoke test: N = 700 fits the simulated 1 MB level, so a tiny first level is set to
make the counts non-zero)."""
import os
import re
import shutil
import subprocess
import sys

import pytest

from granvib import build_dir

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BENCH = build_dir() / "bin" / "granvib-edmd-bench"
SCRIPT = os.path.join(ROOT, "bench", "edmd", "cache_lines.py")


@pytest.mark.skipif(not BENCH.exists() or shutil.which("valgrind") is None,
                    reason="granvib-edmd-bench or valgrind missing")
def test_cache_lines_per_event():
    out = subprocess.run(
        [sys.executable, SCRIPT, "--l2", "4096,2", "--llc", "1048576,8", "--", str(BENCH),
         "--repeat", "1", "--no-headline", "--sizes", "700", "--warm", "2", "--measure", "2"],
        check=True, timeout=300, capture_output=True, text=True).stdout
    m = re.search(r"^events (\d+)  instructions/event ([0-9.]+)$", out, re.M)
    assert m, out
    assert int(m.group(1)) > 1000 and 500 < float(m.group(2)) < 20000
    small = re.search(r"^lines/event beyond 4 kB: read ([0-9.]+) write ([0-9.]+)$", out, re.M)
    big = re.search(r"^lines/event beyond 1024 kB: read ([0-9.]+) write ([0-9.]+)$", out, re.M)
    assert small and big, out
    # a 4 kB level misses often; the whole N = 700 state (~0.2 MB) stays in 1 MB
    assert float(small.group(1)) > 1.0
    assert float(big.group(1)) < 0.1


def test_cache_lines_needs_a_command():
    r = subprocess.run([sys.executable, SCRIPT], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "no bench command" in r.stderr
