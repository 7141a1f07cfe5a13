"""The OPENMP variants (-sf omp -pk omp 2, two threads): compute granvib/power and the ledger
give what the plain styles give. Needs a LAMMPS with the OPENMP package: runs when
GRANVIB_TEST_OMP=1 (the omp kind of tools/test_lammps_current.sh), skipped otherwise."""
import os
import re

import pytest

from conftest import EXAMPLES, POTENTIALS, potential_file, run_lmp, tagged
from test_pair_styles import PAIRS
from test_rotation import FRICTION, LEDGER, RESTART, bed_text

pytestmark = pytest.mark.skipif(os.environ.get("GRANVIB_TEST_OMP") != "1",
                                reason="needs a LAMMPS with the OPENMP package (GRANVIB_TEST_OMP=1)")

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
       "run 0\n"
       'print "POW $(c_pow[1]:%.17g) $(c_pow[2]:%.17g) $(c_pow[3]:%.17g) '
       '$(c_sp[1]:%.17g) $(c_sp[2]:%.17g) $(c_sp[3]:%.17g)"\n')


@pytest.mark.parametrize("style", sorted(STYLES))
def test_omp_same_power_and_ledger(tmp_path, lmp_exists, style):
    """From the same restart file: the powers of the same configuration to round-off (1e-12),
    the ledger after 300 steps as on 1 vs 2 ranks (1e-7 of its largest entry: the force sums'
    order differs, the trajectories separate like round-off), and it closes under -sf omp."""
    pair = STYLES[style]
    v = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": 500}
    run_lmp(bed_text(pair, "write_restart bed.rst\n"), tmp_path, variables=v)
    text = RESTART.format(pot=potential_file("1e-2"), rst="bed.rst", pair=pair).replace(
        "run 300\n", POW + "run 300\n") + LEDGER
    _, plain = run_lmp(text, tmp_path, name="in.plain")
    _, omp = run_lmp(text, tmp_path, name="in.omp", args=OMP, env=ENV)
    # the style LAMMPS ran: the /omp variant where the version has one
    names = set(re.findall(r"^\s*\(\d+\) pair (\S+),", omp, re.M))
    assert names, omp[-3000:]
    if any(n.endswith("/omp") for n in names):
        assert names == {style + "/omp"}
    else:
        assert names == {style} and style == "granular", f"{style}: ran {names}"
    pa, po = tagged(plain, "POW"), tagged(omp, "POW")
    scale = max(abs(x) for x in pa)
    assert scale > 1.0
    for x, y in zip(pa, po):
        assert abs(x - y) <= 1e-12 * scale, f"power plain {pa} omp {po}"
    for x, y in zip(po[:3], po[3:]):
        assert abs(x - y) <= 1e-12 * scale, "per-atom sums under -sf omp"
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
