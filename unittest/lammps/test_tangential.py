"""Keyword tangential of fix granvib/base and fix granvib/wall (a linear tangential
spring-dashpot with history and a Coulomb cap): a sphere sliding on a still base until it rolls
at 5/7 of its speed, an oblique impact on the wall against an independent integration of the
same model, a sphere rolling under a constant force (acceleration 5/7 F/m), the ledger's three
residuals with friction in pairs, base and wall on 1 and 2 ranks, the history through
write_restart/read_restart and across MPI ranks, and the unchanged frictionless contact."""
import math
import os
import re

import numpy as np
import pytest

from conftest import POTENTIALS, potential_file, run_lmp, tagged
from test_pair_styles import trapz_file
from test_rotation import FRICTION, bed_text

# the ledger's columns (1-based in LAMMPS: index + 1)
T, EB, EW, EPAR, EPERP, DPHI, DKPAR, DKPERP, DEL, RPAR, RPERP, BETA, BETAW = range(13)
DKROT, EROT, RROT, EBPERP, EBROT, EWPAR, EWROT = range(13, 20)
LEDGER20 = ("print \"LEDGER " + " ".join(f"$(f_ledger[{i}]:%.17g)" for i in range(1, 21))
            + "\"\n")

KN = 1.0e5
KT = 2.0 / 7.0 * KN
ONE = """
units lj
atom_style sphere
atom_modify map array
boundary {bnd}
comm_modify vel yes
{procs}
region box block {box} units box
create_box 1 box
create_atoms 1 single {pos} units box
set group all diameter 1.0
set group all density 1.909859317102744
pair_style gran/hooke 1e5 0.0 0.0 0.0 0.0 0
pair_coeff * *
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
fix integ all nve/sphere
timestep {dt}
compute w all property/atom omegax omegay omegaz
compute ws all reduce sum c_w[1] c_w[2] c_w[3]
thermo_style custom step c_ws[1] c_ws[2] c_ws[3]
thermo 100000
"""
# one sphere: its spin is the sum over the group (current at the end of every run: thermo)
STATE = ('print "STATE $(x[1]:%.17g) $(y[1]:%.17g) $(z[1]:%.17g) $(vx[1]:%.17g) $(vy[1]:%.17g) '
         '$(vz[1]:%.17g) $(c_ws[1]:%.17g) $(c_ws[2]:%.17g) $(c_ws[3]:%.17g)"\n')


def history(fix):
    return (f'print "XI {fix} $(f_{fix}[1][1]:%.17g) $(f_{fix}[1][2]:%.17g) '
            f'$(f_{fix}[1][3]:%.17g)"\n')


def one_sphere(pos, box="-50 50 -5 5 -1 5", bnd="p p f", dt=1e-4, procs=""):
    return ONE.format(pos=pos, box=box, bnd=bnd, dt=dt, procs=procs)


# --------------------------------------------------------------------------------------------
# (a) sliding on a still base: deceleration mu g, then rolling at 5/7 of the initial speed

SLIDE = one_sphere("-40 0 $(0.5-1.0/1e5)") + """
fix grav all gravity 1.0 vector 0 0 -1
fix base all granvib/base 0.0 1.0 0.5 1e5 tangential $(2.0/7.0*1e5) 50 {mu}
velocity all set {v0} 0 0
variable vx equal vx[1]
thermo_style custom step v_vx c_ws[1] c_ws[2] c_ws[3]
thermo_modify format float %.17g
thermo 2000
run 15000
""" + STATE + history("base") + 'print "WORK $(f_base[1]:%.17g)"\n'


def thermo_rows(out, ncol):
    rows = []
    for line in out.splitlines():
        f = line.split()
        if len(f) == ncol and all(re.match(r"^[-+]?[0-9.]+(e[-+]?[0-9]+)?$", x) for x in f):
            rows.append([float(x) for x in f])
    return rows


@pytest.mark.parametrize("mu,v0", [(0.5, 1.0), (0.2, 0.6)])
def test_sliding_sphere_rolls_at_five_sevenths(tmp_path, lmp_exists, mu, v0):
    """While it slides the sphere decelerates at mu g and spins up at (5/2) mu g / r; once the
    contact point sticks it rolls at v = omega r = 5/7 v0 (angular momentum about the contact
    line is conserved, I = 2/5 m r^2), and the base's work is the kinetic energy lost."""
    _, out = run_lmp(SLIDE.format(mu=mu, v0=v0), tmp_path)
    rows = {int(r[0]): r for r in thermo_rows(out, 5)}
    # deceleration and spin-up about y between t = 0.2 and t = 0.4 (sliding, after the first
    # contact transient): mu g and (5/2) mu g / r
    a, b = rows[2000], rows[4000]
    assert (a[1] - b[1]) / 0.2 == pytest.approx(mu * 1.0, rel=1e-9)
    assert (b[3] - a[3]) / 0.2 == pytest.approx(2.5 * mu / 0.5, rel=1e-9)
    s = tagged(out, "STATE")
    vx, wy = s[3], s[7]
    assert vx / v0 == pytest.approx(5.0 / 7.0, rel=1e-9)
    assert wy * 0.5 == pytest.approx(vx, rel=1e-9)
    assert abs(s[4]) < 1e-14 and abs(s[6]) < 1e-14 and abs(s[8]) < 1e-14
    k_lost = 0.5 * v0 ** 2 - 0.5 * vx ** 2 - 0.5 * 0.1 * wy ** 2
    work = tagged(out, "WORK")[0]
    assert work == pytest.approx(-k_lost, rel=1e-6)
    assert work == pytest.approx(-v0 ** 2 / 7.0, rel=1e-6)


ROLL = one_sphere("{x0} 0 $(0.5-1.0/1e5)", box="-10 10 -5 5 -1 5", dt=2e-4,
                  procs="{procs}") + """
fix grav all gravity 1.0 vector 0 0 -1
fix base all granvib/base 0.0 1.0 0.5 1e5 tangential $(2.0/7.0*1e5) 50 0.5
fix push all addforce {fpush} 0.0 0.0
velocity all set {v0} 0 0
set atom 1 omega 0.0 $(2.0*{v0}) 0.0
run {n1}
""" + STATE + history("base")


def test_rolling_under_a_force_accelerates_at_five_sevenths(tmp_path, lmp_exists):
    """A force F at the center of a rolling sphere: a = 5/7 F / m, static friction 2/7 F held by
    the spring, xi = -2/7 F / kt along x."""
    f = 0.3
    text = ROLL.format(x0=-5.0, v0=0.5, procs="", fpush=f, n1=10000)
    _, out = run_lmp(text, tmp_path)
    s = tagged(out, "STATE")
    t = 10000 * 2e-4
    assert s[3] == pytest.approx(0.5 + 5.0 / 7.0 * f * t, rel=1e-6)
    assert s[7] * 0.5 == pytest.approx(s[3], rel=1e-7)
    xi = tagged(out, "XI base")
    assert xi[0] == pytest.approx(2.0 / 7.0 * f / KT, rel=1e-4)
    assert xi[1] == 0.0 and xi[2] == 0.0


# --------------------------------------------------------------------------------------------
# (b) oblique impact on the wall against an independent integration of the same model

def gamma_n(e, kn, m):
    le = math.log(e)
    return -2.0 * le * math.sqrt(kn / m) / math.sqrt(math.pi ** 2 + le ** 2)


def window_force(delta, u, dt, kn, mgam):
    """The normal force averaged over the kick window (granvib_contact.h)."""
    a, b = -0.5 * dt, 0.5 * dt
    if u > 0.0:
        a = max(a, -delta / u)
    elif u < 0.0:
        b = min(b, -delta / u)
    elif delta <= 0.0:
        return 0.0, False
    if b <= a:
        return 0.0, False
    ln = b - a
    return (kn * (delta * ln + 0.5 * u * (b * b - a * a)) + mgam * u * ln) / dt, True


def tangential(xi, n, vrel, om, r, m, fn, kt, gt, mu, dt):
    """Linear tangential spring-dashpot with history and Coulomb cap, as the doc page states it:
    returns the force and the torque; updates xi."""
    vt = vrel - np.dot(vrel, n) * n
    vtr = vt - r * np.cross(om, n)
    fcrit = mu * abs(fn)
    rsht = np.dot(xi, n)
    if abs(rsht) * kt > 1e-10 * fcrit:
        mag = np.linalg.norm(xi)
        xi -= rsht * n
        prj = np.linalg.norm(xi)
        xi *= mag / prj if prj > 0 else 0.0
    xi += dt * vtr
    ft = -kt * xi - m * gt * vtr
    mag = np.linalg.norm(ft)
    if mag > fcrit:
        ft *= fcrit / mag
        xi[:] = -(ft + m * gt * vtr) / kt
    return ft, np.cross(-r * n, ft)


def integrate_wall_impact(x, v, om, nsteps, dt, rw, cw, kn, kt, gt, mu):
    """Velocity Verlet with the half kicks of fix nve/sphere, one sphere (d = 1, m = 1) against
    the inside of a cylinder of radius rw about the z axis, no gravity."""
    r, m = 0.5, 1.0
    inertia = 0.4 * m * r * r
    mgam = m * gamma_n(cw, kn, 1.0) / math.sqrt(m)
    xi = np.zeros(3)
    f = np.zeros(3)
    tq = np.zeros(3)
    for _ in range(nsteps):
        v = v + 0.5 * dt * f / m
        om = om + 0.5 * dt * tq / inertia
        x = x + dt * v
        rho = math.hypot(x[0], x[1])
        nout = np.array([x[0] / rho, x[1] / rho, 0.0])
        w, touch = window_force(rho - (rw - r), np.dot(v, nout), dt, kn, mgam)
        if touch:
            fn = -w
            ft, tq = tangential(xi, -nout, v, om, r, m, fn, kt, gt, mu, dt)
            f = fn * nout + ft
        else:
            xi[:] = 0.0
            f = np.zeros(3)
            tq = np.zeros(3)
        v = v + 0.5 * dt * f / m
        om = om + 0.5 * dt * tq / inertia
    return x, v, om, xi


WALL_IMPACT = one_sphere("{x0} {y0} 0.0", box="-6 6 -6 6 -3 3", bnd="f f p") + """
fix wall all granvib/wall 5.0 {cw} 1e5 tangential {kt} {gt} {mu}
velocity all set {v[0]} {v[1]} {v[2]}
set atom 1 omega {w[0]} {w[1]} {w[2]}
run {n}
""" + STATE + history("wall")


@pytest.mark.parametrize("case", [
    # tangential velocity along the axis and around the cylinder, spin against it: slides, then
    # sticks
    dict(v=(1.0, 0.4, 0.6), w=(0.3, -0.5, 2.0), mu=0.3, gt=10.0),
    # a grazing impact that slides throughout
    dict(v=(0.5, 1.5, -0.8), w=(-1.0, 0.0, 0.5), mu=0.1, gt=0.0),
    # sticking throughout (large mu)
    dict(v=(1.0, 0.2, 0.1), w=(0.0, 0.0, 0.0), mu=5.0, gt=30.0),
])
def test_oblique_wall_impact_against_direct_integration(tmp_path, lmp_exists, case):
    x0, y0, n, dt, cw = 4.2, 0.1, 6000, 1e-4, 0.68
    text = WALL_IMPACT.format(x0=x0, y0=y0, cw=cw, kt=KT, n=n, **case)
    _, out = run_lmp(text, tmp_path)
    s = tagged(out, "STATE")
    x, v, om, xi = integrate_wall_impact(np.array([x0, y0, 0.0]), np.array(case["v"]),
                                         np.array(case["w"]), n, dt, 5.0, cw, KN, KT,
                                         case["gt"], case["mu"])
    assert math.hypot(s[0], s[1]) < 4.45, "the sphere must have left the wall"
    assert np.allclose(s[0:3], x, rtol=0, atol=1e-11), (s[0:3], x)
    assert np.allclose(s[3:6], v, rtol=0, atol=1e-10), (s[3:6], v)
    assert np.allclose(s[6:9], om, rtol=0, atol=1e-10), (s[6:9], om)
    # the wall changed the spin and the tangential velocity
    assert np.linalg.norm(np.array(s[6:9]) - np.array(case["w"])) > 0.1
    assert tagged(out, "XI wall") == [0.0, 0.0, 0.0]


# --------------------------------------------------------------------------------------------
# (c) the ledger with friction in pairs, base and wall

CHANNELS = ('print "CH $(f_base[1]:%.17g) $(f_base[5]:%.17g) $(f_base[6]:%.17g) '
            '$(f_wall[1]:%.17g) $(f_wall[3]:%.17g) $(f_wall[4]:%.17g)"\n')


def tangential_bed(pair=FRICTION["gran_hooke_history"], extra=""):
    """The small bed with friction in the pairs, the base and the wall; the base's and wall's
    channel work printed (CH) before the ledger starts and at the end."""
    text = bed_text(pair, extra).replace(LEDGER16, LEDGER20 + CHANNELS)
    lines = text.splitlines()
    for k, l in enumerate(lines):
        if l.startswith("fix") and " granvib/base " in l:
            lines[k] = l + " tangential $(2.0/7.0*v_gv_kn_base) 20 0.4"
        if l.startswith("fix") and " granvib/wall " in l:
            lines[k] = l + " tangential $(2.0/7.0*v_gv_kn_wall) 20 0.3"
        if l.startswith("fix") and " granvib/ledger " in l:
            lines[k] = CHANNELS.strip() + "\n" + l
    return "\n".join(lines) + "\n"


def channel_lines(out):
    return [[float(x) for x in l.split()[1:]] for l in out.splitlines() if l.startswith("CH ")]


LEDGER16 = "print \"LEDGER " + " ".join(f"$(f_ledger[{i}]:%.17g)" for i in range(1, 17)) + "\"\n"
BED_VARS = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": 3000, "nthermo": 3000}


@pytest.mark.parametrize("np_", [1, 2])
def test_ledger_closes_with_tangential_base_and_wall(tmp_path, lmp_exists, np_):
    """The three residuals are round-off (< 1e-10 of E_b) with friction in the pairs, the base
    and the wall; the base's x-y and spin work and the wall's z and spin work are not
    negligible and are the changes of the base's and wall's own channel work (f_base[5], [6],
    f_wall[3], [4]); the pair works are the trapezoidal sums of compute granvib/power (so the
    base and wall power is not booked as pair power); 1 and 2 ranks agree."""
    text = tangential_bed().replace(
        "run             ${nsteps}",
        'fix pw all ave/time 1 1 1 c_pow[1] c_pow[2] c_pow[3] file pw.txt format " %.17g"\n'
        "run             ${nsteps}")
    _, out = run_lmp(text, tmp_path, np=np_, variables=BED_VARS)
    led = tagged(out, "LEDGER")
    assert len(led) == 20
    eb = abs(led[EB])
    assert eb > 10.0
    for i in (RPAR, RPERP, RROT):
        assert abs(led[i]) < 1e-10 * eb, f"residual ledger[{i + 1}] = {led[i]}, E_b = {eb}"
    for i in (EBPERP, EBROT, EWPAR, EWROT):
        assert abs(led[i]) > 1e-3 * eb, f"ledger[{i + 1}] = {led[i]}"
    # the base's z work and the wall's x-y work are what is left of the totals
    assert abs(led[EB] - led[EBPERP] - led[EBROT]) > 0.5 * eb
    c0, c1 = channel_lines(out)
    d = [b - a for a, b in zip(c0, c1)]
    assert c0[1] != 0.0, "the base must have done channel work before the ledger started"
    for k, i in enumerate((EB, EBPERP, EBROT, EW, EWPAR, EWROT)):
        assert led[i] == pytest.approx(d[k], rel=1e-12, abs=1e-12 * eb), f"ledger[{i + 1}]"
    (wpar, wperp, wrot), _ = trapz_file(os.path.join(str(tmp_path), "pw.txt"), 1e-4)
    assert wpar == pytest.approx(led[EPAR], abs=1e-10 * eb)
    assert wperp == pytest.approx(led[EPERP], abs=1e-10 * eb)
    assert wrot == pytest.approx(led[EROT], abs=1e-10 * eb)
    if np_ == 2:
        _, out1 = run_lmp(tangential_bed(), tmp_path, np=1, variables=BED_VARS)
        ref = tagged(out1, "LEDGER")
        for i in (EB, EW, EBPERP, EBROT, EWPAR, EWROT, DKROT, EROT):
            assert led[i] == pytest.approx(ref[i], rel=1e-9, abs=1e-10 * eb), f"ledger[{i + 1}]"


def test_frictionless_base_and_wall_channels_zero(tmp_path, lmp_exists):
    v = dict(BED_VARS, nequil=200, nsteps=300)
    text = bed_text(FRICTION["gran_hooke_history"]).replace(LEDGER16, LEDGER20)
    _, out = run_lmp(text, tmp_path, variables=v)
    led = tagged(out, "LEDGER")
    assert [led[i] for i in (EBPERP, EBROT, EWPAR, EWROT)] == [0.0, 0.0, 0.0, 0.0]


# --------------------------------------------------------------------------------------------
# (e) restart: the history through write_restart / read_restart

RESTART_ONE = """
units lj
atom_style sphere
atom_modify map array
boundary p p f
comm_modify vel yes
read_restart one.rst
pair_style gran/hooke 1e5 0.0 0.0 0.0 0.0 0
pair_coeff * *
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
fix integ all nve/sphere
compute w all property/atom omegax omegay omegaz
compute ws all reduce sum c_w[1] c_w[2] c_w[3]
thermo_style custom step c_ws[1] c_ws[2] c_ws[3]
thermo 100000
fix grav all gravity 1.0 vector 0 0 -1
fix base all granvib/base 0.0 1.0 0.5 1e5 tangential $(2.0/7.0*1e5) 50 0.5
fix push all addforce 0.3 0.0 0.0
run 0
""" + history("base") + "run {n2}\n" + STATE + history("base")


def test_restart_keeps_the_history(tmp_path, lmp_exists):
    """A sphere rolling under a force holds static friction in the spring (xi = 2/7 F / kt):
    read back from the restart file, the history is the one written, and the run continued
    from it follows the unsplit run (to the setup force recomputed at full-step velocities)."""
    _, ref = run_lmp(ROLL.format(x0=-5.0, v0=0.5, procs="", fpush=0.3, n1=6000), tmp_path)
    first = ROLL.format(x0=-5.0, v0=0.5, procs="", fpush=0.3, n1=3000) + "write_restart one.rst\n"
    _, out1 = run_lmp(first, tmp_path, name="in.first")
    _, out2 = run_lmp(RESTART_ONE.format(n2=3000), tmp_path, name="in.second")
    xi_written = tagged(out1, "XI base")
    xi_read = [float(x) for x in
               [l for l in out2.splitlines() if l.startswith("XI base ")][0].split()[2:]]
    assert xi_written[0] != 0.0
    assert xi_read == xi_written
    a, b = tagged(ref, "STATE"), tagged(out2, "STATE")
    assert np.allclose(a, b, rtol=1e-9, atol=1e-12), (a, b)
    xa, xb = tagged(ref, "XI base"), tagged(out2, "XI base")
    assert xb[0] == pytest.approx(xa[0], rel=1e-6)


@pytest.mark.parametrize("np_", [1, 2])
def test_restart_continues_ledger_with_tangential(tmp_path, lmp_exists, np_):
    """The bed with friction everywhere, split by a restart file: the channel columns go on as
    in the unsplit run, still closed."""
    v = dict(BED_VARS, nequil=3000, nsteps=1000)
    _, out = run_lmp(tangential_bed(extra="run 300\n" + LEDGER20), tmp_path, np=np_, variables=v)
    ref = tagged(out, "LEDGER")
    run_lmp(tangential_bed(extra="write_restart granvib.rst\n"), tmp_path, np=np_, variables=v)
    text = RESTART_BED.format(pot=potential_file("1e-2"), pair=FRICTION["gran_hooke_history"])
    _, out = run_lmp(text + LEDGER20, tmp_path, np=np_, name="in.restart")
    got = tagged(out, "LEDGER")
    eb = abs(ref[EB])
    for i in (EB, EW, EBPERP, EBROT, EWPAR, EWROT, DKROT, EROT):
        assert got[i] == pytest.approx(ref[i], abs=1e-7 * eb), f"ledger[{i + 1}]"
    for led in (ref, got):
        for i in (RPAR, RPERP, RROT):
            assert abs(led[i]) < 1e-10 * eb


RESTART_BED = """
include {pot}
units lj
atom_style sphere
boundary p p m
comm_modify vel yes
read_restart granvib.rst
{pair}
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
fix integ all nve/sphere
fix grav all gravity 1.0 vector 0 0 -1
fix base all granvib/base 0.348 1.13 ${{gv_c_base}} ${{gv_kn_base}} tangential $(2.0/7.0*v_gv_kn_base) 20 0.4
fix wall all granvib/wall 5.0 ${{gv_c_wall}} ${{gv_kn_wall}} tangential $(2.0/7.0*v_gv_kn_wall) 20 0.3
compute pow all granvib/power
fix ledger all granvib/ledger base base wall wall power pow
thermo_modify norm no
run 300
"""


@pytest.mark.parametrize("change,msg", [
    ("fix base all granvib/base 0.348 1.13 ${{gv_c_base}} ${{gv_kn_base}}",
     "Fix granvib/base base: the contact has keyword tangential in the restart file, but it is "
     "not given now"),
    ("fix base all granvib/base 0.348 1.13 ${{gv_c_base}} ${{gv_kn_base}} tangential "
     "$(2.0/7.0*v_gv_kn_base) 20 0.5",
     "Fix granvib/base base: tangential mu 0.5 differs from 0.4 in the restart file"),
])
def test_restart_with_other_tangential_is_an_error(tmp_path, lmp_exists, change, msg):
    v = dict(BED_VARS, nequil=10, nsteps=10)
    run_lmp(tangential_bed(extra="write_restart granvib.rst\n"), tmp_path, variables=v)
    text = RESTART_BED.format(pot=potential_file("1e-2"), pair=FRICTION["gran_hooke_history"])
    lines = text.splitlines()
    k = next(i for i, l in enumerate(lines) if " granvib/base " in l)
    lines[k] = change.replace("{{", "{").replace("}}", "}")
    rc, out = run_lmp("\n".join(lines) + "\n", tmp_path, check=False, name="in.restart")
    assert rc != 0
    assert msg in out


# --------------------------------------------------------------------------------------------
# (f) migration: a sphere rolling across the boundary between two ranks keeps its history

def test_history_migrates_across_ranks(tmp_path, lmp_exists):
    """On two ranks (processors 2 1 1, boundary at x = 0) the rolling sphere crosses from one
    rank to the other while its spring holds the static friction; a single sphere has no pair
    forces, so the run equals the serial one bit for bit."""
    text = ROLL.format(x0=-0.5, v0=0.5, procs="processors ${px} 1 1", fpush=0.3, n1=10000)
    _, out1 = run_lmp(text, tmp_path, np=1, variables={"px": 1})
    _, out2 = run_lmp(text, tmp_path, np=2, variables={"px": 2})
    s1, s2 = tagged(out1, "STATE"), tagged(out2, "STATE")
    assert s1[0] > 0.5, "the sphere must have crossed x = 0"
    assert s2 == s1
    xi1, xi2 = tagged(out1, "XI base"), tagged(out2, "XI base")
    assert xi1[0] == pytest.approx(2.0 / 7.0 * 0.3 / KT, rel=1e-3)
    assert xi2 == xi1


def test_setup_leaves_the_history(tmp_path, lmp_exists):
    """The forces a run recomputes at its setup use the history without advancing it: runs of
    0 steps leave it as it is, bit for bit (a sphere rolling under a force, mid-run; and
    sliding)."""
    for v0, omega in ((0.5, 1.0), (1.0, 0.0)):
        text = ROLL.format(x0=-5.0, v0=v0, procs="", fpush=0.3, n1=1500)
        text = text.replace("set atom 1 omega 0.0 $(2.0*{}) 0.0".format(v0),
                            f"set atom 1 omega 0.0 {omega} 0.0")
        text += "run 0\nrun 0\n" + history("base").replace("XI base", "XI2 base")
        _, out = run_lmp(text, tmp_path)
        a, b = tagged(out, "XI base"), tagged(out, "XI2 base")
        assert a[0] != 0.0
        assert b == a


def test_ledger_books_the_tangential_spring_energy(tmp_path, lmp_exists):
    """Index 9 of the ledger (the change of the stored elastic energy) includes the base's
    tangential spring, kt |xi|^2 / 2: a sphere rolling under a force, whose spring holds the
    static friction, in a box periodic in x and y (no wall)."""
    text = ROLL.format(x0=-5.0, v0=0.5, procs="", fpush=0.3, n1=0).replace(
        "run 0\n", "compute pow all granvib/power\n"
        "fix ledger all granvib/ledger base base power pow\nrun 0\n"
        'print "Z0 $(z[1]:%.17g)"\nrun 4000\n'
        'print "DEL $(f_ledger[9]:%.17g)"\n', 1)
    _, out = run_lmp(text, tmp_path)
    z0, z1 = tagged(out, "Z0")[0], tagged(out, "STATE")[2]
    xi = tagged(out, "XI base")
    u_n = [0.5 * KN * (0.5 - z) ** 2 for z in (z0, z1)]
    u_t = 0.5 * KT * sum(x * x for x in xi)
    assert u_t > 1e-7
    assert tagged(out, "DEL")[0] == pytest.approx(u_n[1] - u_n[0] + u_t, rel=1e-9, abs=1e-16)
