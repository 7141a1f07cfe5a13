"""Energy ledger of the small example: closure, MPI invariance, restart continuation, chunk maps."""
import os

import pytest

from conftest import EXAMPLES, POTENTIALS, run_lmp, tagged

SMALL = os.path.join(EXAMPLES, "in.vibrobed_small")
CHUNK = os.path.join(EXAMPLES, "in.vibrobed_chunk")
# f_ledger indices (0-based in the printed LEDGER line)
T, EB, EW, EPAR, EPERP, DPHI, DKPAR, DKPERP, DEL, RPAR, RPERP, BETA, BETAW = range(13)


def small(tmp_path, np=1, **kw):
    v = {"potdir": POTENTIALS}
    v.update(kw)
    _, out = run_lmp(f"include {SMALL}\n", tmp_path, np=np, variables=v)
    return tagged(out, "LEDGER"), tagged(out, "BASE"), out


@pytest.mark.parametrize("newton", ["on", "off"])
def test_ledger_closes(tmp_path, lmp_exists, newton):
    led, _, _ = small(tmp_path, nequil=2000, nsteps=8000, newton=newton)
    assert led[EB] > 10.0, "the base must have done work"
    for r in (led[RPAR], led[RPERP]):
        assert abs(r) < 0.01 * abs(led[EB])        # the ledger must close to 1 % of the base energy
        assert abs(r) < 1e-9 * abs(led[EB]) + 1e-9  # round-off, in fact
    # the parts: par balance has base, pair par, gravity and kinetic; perp has wall and pair perp
    assert led[EW] < 0.0 and led[EPAR] < 0.0
    assert led[BETA] == pytest.approx(-led[EPERP] / led[EPAR])
    assert led[BETAW] == pytest.approx(-led[EW] / led[EB])


def test_one_vs_two_ranks(tmp_path, lmp_exists):
    a, ba, _ = small(tmp_path, np=1, nequil=2000, nsteps=1000)
    b, bb, _ = small(tmp_path, np=2, nequil=2000, nsteps=1000)
    scale = max(abs(x) for x in a[1:9])
    for i, (x, y) in enumerate(zip(a, b)):
        if i in (RPAR, RPERP):
            continue
        ref = abs(x) if i in (BETA, BETAW) else scale
        assert abs(x - y) <= 1e-8 * ref, f"ledger[{i + 1}] 1 rank {x} 2 ranks {y}"
    assert ba[:3] == pytest.approx(bb[:3], rel=1e-8, abs=1e-12)


def test_newton_off_same_as_on(tmp_path, lmp_exists):
    a, _, _ = small(tmp_path, np=2, nequil=1000, nsteps=1000, newton="on")
    b, _, _ = small(tmp_path, np=2, nequil=1000, nsteps=1000, newton="off")
    scale = max(abs(x) for x in a[1:9])
    for i in range(1, 9):
        assert abs(a[i] - b[i]) <= 1e-8 * scale


RESTART_SYSTEM = """
include {pot}
units lj
atom_style sphere
boundary p p m
comm_modify vel yes
read_restart {rst}
# LAMMPS (2021, 2025, 2026) leaves limit_damping of gran/hooke unset after read_restart; the
# restored base and wall set it from their records, and the pair style is restated as it was
pair_style gran/hooke ${{gv_kn_pp}} 0.0 ${{gv_gamma_pp}} 0.0 0.0 0
pair_coeff * *
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
fix integ all nve/sphere
fix grav all gravity 1.0 vector 0 0 -1
fix base all granvib/base 0.348 1.13 ${{gv_c_base}} ${{gv_kn_base}}
fix wall all granvib/wall 5.0 ${{gv_c_wall}} ${{gv_kn_wall}}
compute pow all granvib/power
fix ledger all granvib/ledger base base wall wall power pow
thermo_modify norm no
run 1000
print "LEDGER $(f_ledger[1]:%.17g) $(f_ledger[2]:%.17g) $(f_ledger[3]:%.17g) $(f_ledger[4]:%.17g) $(f_ledger[5]:%.17g) $(f_ledger[6]:%.17g) $(f_ledger[7]:%.17g) $(f_ledger[8]:%.17g) $(f_ledger[9]:%.17g) $(f_ledger[10]:%.17g) $(f_ledger[11]:%.17g) $(f_ledger[12]:%.17g) $(f_ledger[13]:%.17g)"
print "BASE $(f_base[1]:%.17g) $(f_base[2]:%.17g) $(f_base[3]:%.17g) $(f_base[4]:%.17g) WALL $(f_wall[1]:%.17g) $(f_wall[2]:%.17g)"
"""


@pytest.mark.parametrize("np", [1, 2])
def test_restart_continuation(tmp_path, lmp_exists, np):
    pot = os.path.join(POTENTIALS, "granvib_c0.91_cw0.68_cb0.88_tc1e-2.inc")
    v = {"potdir": POTENTIALS, "nequil": 1500, "nsteps": 1000}
    # uninterrupted: run 1000 more in the same process
    _, out = run_lmp(f"include {SMALL}\nrun 1000\n" + RESTART_SYSTEM.split("run 1000", 1)[1],
                     tmp_path, np=np, variables=v)
    ref, refb = tagged(out, "LEDGER"), tagged(out, "BASE")
    # interrupted: write a restart file, continue in a new process
    run_lmp(f"include {SMALL}\nwrite_restart granvib.rst\n", tmp_path, np=np, variables=v)
    _, out = run_lmp(RESTART_SYSTEM.format(pot=pot, rst="granvib.rst"), tmp_path, np=np,
                     name="in.restart")
    got, gotb = tagged(out, "LEDGER"), tagged(out, "BASE")
    assert got[T] == pytest.approx(ref[T], rel=1e-12)
    assert gotb[1] == pytest.approx(refb[1], rel=1e-12, abs=1e-12)    # base position: the phase
    assert gotb[2] == pytest.approx(refb[2], rel=1e-12, abs=1e-12)
    scale = max(abs(x) for x in ref[1:9])
    for i in range(1, 9):
        # atoms are re-sorted by read_restart: sums in a different order, round-off only
        assert abs(got[i] - ref[i]) <= 1e-7 * scale, f"ledger[{i + 1}] {got[i]} vs {ref[i]}"
    # two runs in one process: two segments of the ledger, still closed
    assert abs(ref[RPAR]) < 1e-9 * abs(ref[EB]) + 1e-9
    assert abs(ref[RPERP]) < 1e-9 * abs(ref[EB]) + 1e-9
    assert abs(got[RPAR]) < 1e-9 * abs(got[EB]) + 1e-9
    assert abs(got[RPERP]) < 1e-9 * abs(got[EB]) + 1e-9
    assert gotb[0] == pytest.approx(refb[0], rel=1e-7)


def read_profile(path):
    """Last block of a fix ave/chunk file: list of rows (chunk, c1, c2, count, values...)."""
    rows, block = [], []
    for line in open(path):
        if line.startswith("#"):
            continue
        parts = line.split()
        if len(parts) == 3:
            block = []
            rows = block
        else:
            block.append([float(x) for x in parts])
    return rows


def test_chunk_maps_add_up(tmp_path, lmp_exists):
    import math
    nsteps, dt = 20000, 1e-4
    v = {"potdir": POTENTIALS, "N": 200, "R": 5.0, "nsteps": nsteps, "nequil": 5000,
         "nevery": 1, "out": "prof", "nthermo": nsteps, "dr": 1.0, "dz": 0.5}
    _, out = run_lmp(f"include {CHUNK}\n", tmp_path, variables=v)
    t, epar, eperp = tagged(out, "LEDGER")[1:4]
    rows = read_profile(os.path.join(str(tmp_path), "prof.D"))
    dr, dz = 1.0, 0.5
    vol = [2.0 * math.pi * r[1] * dr * dz for r in rows]    # coord1 = r centre, coord2 = z centre
    sum_par = sum(r[4] * w for r, w in zip(rows, vol))
    sum_perp = sum(r[5] * w for r, w in zip(rows, vol))
    count = sum(r[3] for r in rows)
    assert count == pytest.approx(200.0, rel=1e-9)
    assert sum_par == pytest.approx(epar / t, rel=0.01)
    assert sum_perp == pytest.approx(eperp / t, rel=0.01)
    tot = [l.split() for l in open(os.path.join(str(tmp_path), "prof.total"))
           if not l.startswith("#")][-1]
    assert sum_par == pytest.approx(float(tot[1]), rel=1e-4)
    assert sum_perp == pytest.approx(float(tot[2]), rel=1e-4)
    eta = sum(r[6] * w for r, w in zip(rows, vol))
    assert eta == pytest.approx(200 * math.pi / 6.0, rel=1e-4)


@pytest.mark.parametrize("newton", ["on", "off"])
def test_peratom_power_sums_to_global_mpi(tmp_path, lmp_exists, newton):
    """Per-atom powers (ghost contributions summed back) add up to the global totals."""
    text = (f"include {SMALL}\ncompute sp all reduce sum c_pow[1] c_pow[2]\n"
            "thermo_style custom step c_pow[1] c_pow[2] c_sp[1] c_sp[2]\nthermo_modify norm no\n"
            "run 200\n"
            'print "POW $(c_pow[1]:%.15g) $(c_pow[2]:%.15g) $(c_sp[1]:%.15g) $(c_sp[2]:%.15g)"\n')
    v = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": 1000, "newton": newton}
    _, out = run_lmp(text, tmp_path, np=2, variables=v)
    gpar, gperp, spar, sperp = tagged(out, "POW")
    assert abs(gpar) > 1.0
    assert spar == pytest.approx(gpar, rel=1e-10)
    assert sperp == pytest.approx(gperp, rel=1e-10)


def test_power_vector_after_peratom_same_step(tmp_path, lmp_exists):
    """The global vector requested after the per-atom array in the same step (one pair loop)
    equals the global vector evaluated alone, bit for bit, on 1 and 2 ranks."""
    after = (f"include {SMALL}\ncompute sp all reduce sum c_pow[1] c_pow[2]\n"
             "fix fa all ave/time 1 1 1 c_sp[1] c_sp[2]\n"
             "fix fb all ave/time 1 1 1 c_pow[1] c_pow[2]\nrun 50\n"
             'print "A $(f_fa[1]:%.17g) $(f_fb[1]:%.17g) $(f_fb[2]:%.17g)"\n'
             'print "P $(c_pow[1]:%.17g)"\n')
    alone = (f"include {SMALL}\nfix fb all ave/time 1 1 1 c_pow[1] c_pow[2]\nrun 50\n"
             'print "A $(f_fb[1]:%.17g) $(f_fb[2]:%.17g)"\n')
    v = {"potdir": POTENTIALS, "nequil": 1000, "nsteps": 200}
    for np in (1, 2):
        _, out = run_lmp(after, tmp_path, np=np, variables=v)
        sa, ba1, ba2 = tagged(out, "A")
        p = tagged(out, "P")[0]
        _, out = run_lmp(alone, tmp_path, np=np, variables=v, name="in.alone")
        b1, b2 = tagged(out, "A")
        assert abs(b1) > 1.0
        assert (ba1, ba2) == (b1, b2), f"{np} ranks: after per-atom {ba1} {ba2}, alone {b1} {b2}"
        assert sa == pytest.approx(b1, rel=1e-10)
        assert p == b1


def test_per_step_sum_matches_trapezoid(tmp_path, lmp_exists):
    """What the ledger's page says about matching per-step sums: fix ave/time with Nevery = 1
    samples P(t_1) ... P(t_N) of a run; times dt, plus dt (P(t_0) - P(t_N))/2, it is the
    ledger's pair work to round-off (and differs from it without that term)."""
    from test_guard_rails import BASE_HIGH, bed, wall
    n, dt = 2000, 1e-4
    text = (bed() + BASE_HIGH + wall(5.0) + "compute pow all granvib/power\n"
            "fix ledger all granvib/ledger base base wall wall power pow\n"
            f"fix avp all ave/time 1 {n} {n} c_pow[1] c_pow[2]\n"
            f"thermo {n}\nthermo_style custom step c_pow[1] c_pow[2]\n"
            "thermo_modify format float %.17g\n"
            f"run {n}\n"
            'print "SUMS $(f_avp[1]:%.17g) $(f_avp[2]:%.17g) $(f_ledger[4]:%.17g) '
            '$(f_ledger[5]:%.17g)"\n')
    _, out = run_lmp(text, tmp_path)
    rows = [l.split() for l in out.splitlines()
            if l.split()[:1] in (["0"], [str(n)]) and len(l.split()) == 3]
    (_, p0par, p0perp), (_, pnpar, pnperp) = [[float(x) for x in r] for r in rows[:2]]
    apar, aperp, epar, eperp = tagged(out, "SUMS")
    for avg, p0, pn, e in ((apar, p0par, pnpar, epar), (aperp, p0perp, pnperp, eperp)):
        plain = dt * n * avg
        assert abs(e) > 1.0
        assert plain + 0.5 * dt * (p0 - pn) == pytest.approx(e, rel=1e-10, abs=1e-12)
        assert abs(plain - e) > 1e-8 * abs(e)
