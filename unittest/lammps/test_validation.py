"""Validation (long): the paper's bed in steady state. Label "validation".

Checks the properties Krouskop and Talbot derive from the energy balances, on the soft-sphere
model at t_c = 1e-2 sqrt(d/g) after 30 time units of fluidization: D_pp_par < 0 < D_pp_perp, 0 < beta < 1, beta = beta_wall in the
steady state (to the statistical accuracy of the run), ledger residuals at round-off, and
(N = 700, R = 14.5) the chunk maps adding up to the ledger's rates.
"""
import math
import os

import pytest

from conftest import EXAMPLES, POTENTIALS, run_lmp, tagged

HEADLINE = os.path.join(EXAMPLES, "in.vibrobed")
T, EB, EW, EPAR, EPERP, DPHI, DKPAR, DKPERP, DEL, RPAR, RPERP, BETA, BETAW = range(13)


@pytest.mark.parametrize("n", [700, 2100])
def test_steady_state_balances(tmp_path, lmp_exists, n):
    v = {"potdir": POTENTIALS, "N": n, "nequil": 300000, "nsteps": 600000, "nthermo": 100000}
    _, out = run_lmp(f"include {HEADLINE}\n" + LEDGER_PRINT, tmp_path, np=2, variables=v,
                     timeout=3000)
    led = tagged(out, "LEDGER")
    assert led[EB] > 0.0 and led[EW] < 0.0
    assert led[EPAR] < 0.0 < led[EPERP]
    assert 0.0 < led[BETA] < 1.0
    assert abs(led[RPAR]) < 1e-9 * led[EB] and abs(led[RPERP]) < 1e-9 * led[EB]
    # bounded terms are small against the flows after 60 time units
    assert abs(led[DKPAR] + led[DKPERP] + led[DPHI]) < 0.1 * led[EB]
    # steady state: beta = beta_wall
    assert led[BETA] == pytest.approx(led[BETAW], rel=0.15)


LEDGER_PRINT = ('print "LEDGER $(f_ledger[1]:%.17g) $(f_ledger[2]:%.17g) $(f_ledger[3]:%.17g) '
                '$(f_ledger[4]:%.17g) $(f_ledger[5]:%.17g) $(f_ledger[6]:%.17g) '
                '$(f_ledger[7]:%.17g) $(f_ledger[8]:%.17g) $(f_ledger[9]:%.17g) '
                '$(f_ledger[10]:%.17g) $(f_ledger[11]:%.17g) $(f_ledger[12]:%.17g) '
                '$(f_ledger[13]:%.17g)"\n')


def test_chunk_maps_headline(tmp_path, lmp_exists):
    from test_ledger import read_profile
    v = {"potdir": POTENTIALS, "N": 700, "nequil": 300000, "nsteps": 200000, "nevery": 1,
         "nthermo": 100000, "out": "prof"}
    _, out = run_lmp(f"include {os.path.join(EXAMPLES, 'in.vibrobed_chunk')}\n", tmp_path, np=2,
                     variables=v, timeout=3000)
    t, epar, eperp = tagged(out, "LEDGER")[1:4]
    rows = read_profile(os.path.join(str(tmp_path), "prof.D"))
    ncbin = math.floor(14.5 / 1.0 + 0.5)
    dr = 14.5 / ncbin
    vol = [2.0 * math.pi * r[1] * dr * 0.5 for r in rows]
    assert sum(r[4] * w for r, w in zip(rows, vol)) == pytest.approx(epar / t, rel=0.01)
    assert sum(r[5] * w for r, w in zip(rows, vol)) == pytest.approx(eperp / t, rel=0.01)
