"""potentials/: the shipped files are what tools/make_potentials.py writes, and their numbers
satisfy the exact linear spring-dashpot relations."""
import math
import os
import re
import subprocess
import sys

import pytest

from conftest import POTENTIALS, ROOT, TC_LEVELS, potential_file


def read_vars(path):
    v = {}
    for line in open(path):
        m = re.match(r"^variable\s+(\S+)\s+equal\s+(\S+)", line)
        if m:
            v[m.group(1)] = float(m.group(2))
    return v


def test_generator_matches_shipped_files():
    tool = os.path.join(ROOT, "tools", "make_potentials.py")
    p = subprocess.run([sys.executable, tool, "--check", "--out", POTENTIALS],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)
    assert p.returncode == 0, p.stdout


@pytest.mark.parametrize("tc", TC_LEVELS)
def test_exact_relations(tc):
    v = read_vars(potential_file(tc))
    assert v["gv_tc"] == pytest.approx(float(tc), rel=1e-15)
    assert v["gv_dt"] == pytest.approx(float(tc) / 100.0, rel=1e-15)
    for kn, gamma, e, meff in [(v["gv_kn_pp"], v["gv_gamma_pp"], v["gv_c_pp"], 0.5),
                               (v["gv_kn_wall"], v["gv_gamma_wall"], v["gv_c_wall"], 1.0),
                               (v["gv_kn_base"], v["gv_gamma_base"], v["gv_c_base"], 1.0)]:
        omega = math.sqrt(kn / meff - 0.25 * gamma * gamma)
        tcon = math.pi / omega
        assert tcon == pytest.approx(float(tc), rel=1e-12)
        assert math.exp(-0.5 * gamma * tcon) == pytest.approx(e, rel=1e-12)
        # the fixes' own damping rule (granvib::SpringDashpot::from_e_kn) gives the same gamma
        le = math.log(e)
        g2 = -2.0 * le * math.sqrt(kn / meff) / math.sqrt(math.pi ** 2 + le * le)
        assert g2 == pytest.approx(gamma, rel=1e-12)
    assert (v["gv_c_pp"], v["gv_c_wall"], v["gv_c_base"]) == (0.91, 0.68, 0.88)
