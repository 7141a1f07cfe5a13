"""The OPENMP variants (-sf omp -pk omp 2, two threads): compute granvib/power and the ledger
give what the plain styles give. Runs when the LAMMPS under test has the OPENMP package (its
"lmp -h" lists the installed packages; Debian's LAMMPS has none: skipped with that reason)."""
import os
import re
import subprocess

import pytest

from conftest import EXAMPLES, LMP, POTENTIALS, potential_file, run_lmp, tagged
from test_pair_styles import PAIRS
from test_rotation import FRICTION, ISOLATED, LEDGER, bed_text


def installed_packages(lmp):
    """The package names "lmp -h" lists under "Installed packages:" (empty if it cannot run)."""
    if not os.path.exists(lmp):
        return set()
    p = subprocess.run([lmp, "-h"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True, timeout=60, stdin=subprocess.DEVNULL)
    m = re.search(r"Installed packages:\s*\n\s*\n(.*?)\n\s*\n", p.stdout, re.S)
    return set(m.group(1).split()) if m else set()


HAS_OPENMP = "OPENMP" in installed_packages(LMP)
pytestmark = pytest.mark.skipif(not HAS_OPENMP,
                                reason=f"the LAMMPS under test ({LMP}) has no OPENMP package")

OMP = ["-sf", "omp", "-pk", "omp", "2"]
ENV = {"OMP_NUM_THREADS": "2"}
EB, RPAR, RPERP, RROT = 1, 9, 10, 15

STYLES = {
    "gran/hooke": PAIRS["hooke_friction"],
    "gran/hooke/history": PAIRS["hooke_history_friction"],
    "gran/hertz/history": PAIRS["hertz_friction"],
    "granular": FRICTION["granular_hertz_material_mindlin_rolling_twisting"],
}
POW = ("compute sp all reduce sum c_pow[1] c_pow[2] c_pow[3]\n"
       "thermo_style custom step c_pow[1] c_pow[2] c_pow[3] c_sp[1] c_sp[2] c_sp[3]\n"
       "run 0 post no\n"
       'print "POW $(c_pow[1]:%.17g) $(c_pow[2]:%.17g) $(c_pow[3]:%.17g) '
       '$(c_sp[1]:%.17g) $(c_sp[2]:%.17g) $(c_sp[3]:%.17g)"\n')


def ran_styles(out):
    return set(re.findall(r"^\s*\(\d+\) pair (\S+),", out, re.M))


def check_variant(out, style):
    """The pair style LAMMPS ran: the /omp variant where the version has one."""
    names = ran_styles(out)
    assert names, out[-3000:]
    if any(n.endswith("/omp") for n in names):
        assert names == {style + "/omp"}
    else:
        assert names == {style} and style == "granular", f"{style}: ran {names}"


@pytest.mark.parametrize("style", sorted(STYLES))
def test_omp_isolated_pair_same(tmp_path, lmp_exists, style):
    """The oblique collision of two spinning spheres: every step's powers and the ledger
    (translational and spin channels) the same as with the plain style, to 1e-12."""
    pair = STYLES[style]
    text = ISOLATED.format(pot=potential_file("1e-2"), pair=pair) + LEDGER
    _, plain = run_lmp(text, tmp_path)
    rows_a = open(os.path.join(str(tmp_path), "pw.txt")).read().splitlines()
    _, omp = run_lmp(text, tmp_path, args=OMP, env=ENV, name="in.omp")
    rows_b = open(os.path.join(str(tmp_path), "pw.txt")).read().splitlines()
    check_variant(omp, style)
    a = [[float(x) for x in l.split()] for l in rows_a if not l.startswith("#")]
    b = [[float(x) for x in l.split()] for l in rows_b if not l.startswith("#")]
    assert len(a) == len(b) == 3001
    scale = max(abs(x) for r in a for x in r[1:])
    assert scale > 0.1
    for ra, rb in zip(a, b):
        for x, y in zip(ra[1:], rb[1:]):
            assert abs(x - y) <= 1e-12 * scale, f"step {ra[0]}: plain {ra} omp {rb}"
    la, lo = tagged(plain, "LEDGER"), tagged(omp, "LEDGER")
    big = max(abs(x) for x in la[1:16])
    for i in range(1, 16):
        assert abs(la[i] - lo[i]) <= 1e-12 * big, f"ledger[{i + 1}] plain {la[i]} omp {lo[i]}"


@pytest.mark.parametrize("style", sorted(STYLES))
def test_omp_bed_power_and_ledger(tmp_path, lmp_exists, style):
    """The vibrated bed with friction, plain and under -sf omp from the same start: the ledger
    after 2500 steps as on 1 vs 2 ranks (1e-7 of its largest entry: the force sums' order
    differs, so the trajectories separate like round-off), the powers of the last step to 1e-6,
    the per-atom powers summing to the totals and the ledger closing under -sf omp."""
    pair = STYLES[style]
    v = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": 500}
    _, plain = run_lmp(bed_text(pair, POW), tmp_path, variables=v)
    _, omp = run_lmp(bed_text(pair, POW), tmp_path, variables=v, args=OMP, env=ENV,
                     name="in.omp")
    check_variant(omp, style)
    pa, po = tagged(plain, "POW"), tagged(omp, "POW")
    scale = max(abs(x) for x in pa)
    assert scale > 1.0
    for x, y in zip(pa, po):
        assert abs(x - y) <= 1e-6 * scale, f"power plain {pa} omp {po}"
    for x, y in zip(po[:3], po[3:]):
        assert abs(x - y) <= 1e-10 * scale, "per-atom sums under -sf omp"
    la, lo = tagged(plain, "LEDGER"), tagged(omp, "LEDGER")
    big = max(abs(x) for x in la[1:9])
    for i in list(range(1, 9)) + [13, 14]:
        assert abs(la[i] - lo[i]) <= 1e-7 * big, f"ledger[{i + 1}] plain {la[i]} omp {lo[i]}"
    assert abs(lo[EB]) > 5.0, "the base must have done work"
    for i in (RPAR, RPERP, RROT):
        assert abs(lo[i]) < 1e-10 * abs(lo[EB]), f"omp residual ledger[{i + 1}] = {lo[i]}"


def test_omp_small_example_ledger(tmp_path, lmp_exists):
    """The shipped small example under -sf omp (gran/hooke/omp, frictionless: the per-contact
    evaluation) closes, and its ledger agrees with the plain run."""
    v = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": 2000}
    text = open(os.path.join(EXAMPLES, "in.vibrobed_small")).read() + LEDGER
    _, a = run_lmp(text, tmp_path, variables=v)
    _, b = run_lmp(text, tmp_path, variables=v, args=OMP, env=ENV, name="in.omp")
    assert "pair gran/hooke/omp" in b
    la, lb = tagged(a, "LEDGER"), tagged(b, "LEDGER")
    big = max(abs(x) for x in la[1:9])
    for i in range(1, 9):
        assert abs(la[i] - lb[i]) <= 1e-7 * big
    assert abs(lb[EB]) > 5.0, "the base must have done work"
    for i in (RPAR, RPERP):
        assert abs(lb[i]) < 1e-10 * abs(lb[EB])
