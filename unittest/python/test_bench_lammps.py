"""bench/lammps/run_bench.py runs every mode and MPI variant and reports each speed-up (smoke
test with --quick: 100-500 steps, so the times themselves mean nothing here)."""
import os
import re
import shutil
import subprocess
import sys

import pytest

from granvib import build_dir

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LMP = build_dir() / "bin" / "lmp_granvib"


@pytest.mark.skipif(not LMP.exists() or shutil.which("mpirun") is None,
                    reason="lmp_granvib or mpirun missing")
def test_quick_bench_reports_every_mode_and_variant(tmp_path):
    out = tmp_path / "results.md"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    subprocess.run([sys.executable, os.path.join(ROOT, "bench", "lammps", "run_bench.py"),
                    "--lmp", str(LMP), "--quick", "--repeat", "1", "--no-control",
                    "--modes", "stock,granvib_on", "--out", str(out)],
                   check=True, timeout=600, env=env, stdout=subprocess.DEVNULL)
    text = out.read_text()
    rows = re.findall(r"^\| (2100|20000) \| ([0-9:a-z]+) \| (\d+) \| ([0-9.]+) \(", text, re.M)
    assert [(n, c) for n, c, _, _ in rows] == [("2100", "1"), ("20000", "1"), ("20000", "2"),
                                               ("20000", "2:nocma")]
    assert all(float(t) > 0 for *_, t in rows)
    for c in ("2", "2:nocma"):
        m = re.search(rf"^MPI speed-up 1 -> {c} ranks, N = 20000 .*: stock ([0-9.]+) / "
                      r"([0-9.]+), granvib_on ([0-9.]+) / ([0-9.]+)$", text, re.M)
        assert m and all(float(x) > 0 for x in m.groups())
        assert re.search(rf"^Paired .*T_{c} in the same repetition\): stock [0-9.]+, "
                         r"granvib_on [0-9.]+$", text, re.M)
    # the 2-rank breakdown has both ranks' atoms: the decomposition splits the bed
    nloc = re.findall(r"^\| granvib_on \| .* \| (\d+) / (\d+) \|$", text, re.M)
    assert len(nloc) == 2 and all(0 < int(a) <= int(b) and int(a) + int(b) == 20000
                                  for a, b in nloc)


def test_bad_mpi_variant_is_refused():
    p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "lammps", "run_bench.py"),
                        "--ranks", "1,2:fast"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "'2:fast' is not RANKS[:VARIANT]" in p.stderr
