"""bench/edmd/pair_timing.py: the paired two-core timing runs both commands, pairs them by seed
and reports B/A (smoke test: a tiny window, so the ratio itself means nothing here)."""
import os
import re
import subprocess
import sys

import pytest

from granvib import build_dir

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BENCH = build_dir() / "bin" / "granvib-edmd-bench"


@pytest.mark.skipif(not BENCH.exists() or (os.cpu_count() or 1) < 2,
                    reason="granvib-edmd-bench missing or one core")
def test_pair_timing_reports_a_ratio_per_seed():
    out = subprocess.run(
        [sys.executable, os.path.join(ROOT, "bench", "edmd", "pair_timing.py"), "--passes", "1",
         "--a", str(BENCH), "--b", f"{BENCH} --prefetch 0", "--", "--repeat", "2", "--measure",
         "2", "--sizes", "", "--no-strong"],
        check=True, timeout=300, capture_output=True, text=True).stdout
    m = re.search(r"^B/A collisions/s: median ([0-9.]+)  q1 ([0-9.]+)  q3 ([0-9.]+)  n=(\d+);"
                  r"  A median ([0-9.e+]+)  B median ([0-9.e+]+)$", out, re.M)
    assert m, out
    assert int(m.group(4)) == 2    # two seeds, each paired over both core assignments
    assert all(float(x) > 0 for x in m.groups())


def test_pair_timing_rejects_output_without_seed_lines():
    r = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "edmd", "pair_timing.py"),
                        "--passes", "1", "--a", "true", "--b", "true"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "no 'seed' lines" in r.stderr


@pytest.mark.skipif(not BENCH.exists() or (os.cpu_count() or 1) < 2,
                    reason="granvib-edmd-bench missing or one core")
def test_pair_timing_cost_ratio_of_two_sizes():
    # --metric ns: A and B at two sizes, the ratio of their ns/event under the same machine state
    # (how the flatness of the cost per event is measured, bench/edmd/README.md)
    out = subprocess.run(
        [sys.executable, os.path.join(ROOT, "bench", "edmd", "pair_timing.py"), "--passes", "1",
         "--metric", "ns", "--a", f"{BENCH} --sizes 700", "--b", f"{BENCH} --sizes 2100", "--",
         "--repeat", "1", "--measure", "2", "--no-headline"],
        check=True, timeout=300, capture_output=True, text=True).stdout
    m = re.search(r"^B/A ns/event: median ([0-9.]+) .* n=1;  A median ([0-9.e+]+)  "
                  r"B median ([0-9.e+]+)$", out, re.M)
    assert m, out
    assert 50 < float(m.group(2)) < 1e5 and 50 < float(m.group(3)) < 1e5    # ns, not coll/s
