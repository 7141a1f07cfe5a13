"""Hertz and granular contact laws with and without friction: single-collision restitution where
the law defines it (against the shipped c, or against the collision integrated here from the
law's definition), ledger closure, chunk sums of compute granvib/power equal to the ledger, and
1 vs 2 ranks."""
import math
import os

import pytest

from conftest import POTENTIALS, run_lmp, tagged
from test_collisions import pair_input
from test_ledger import read_profile
from test_pair_styles import PAIRS, trapz_file
from test_rotation import FRICTION, LEDGER, bed_text

T, EB, EW, EPAR, EPERP, DPHI, DKPAR, DKPERP, DEL, RPAR, RPERP, BETA, BETAW = range(13)
DKROT, EROT, RROT = 13, 14, 15
HOOKE = "pair_style gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0\npair_coeff * *\n"

# ---------------------------------------------------------------------------------------------
# restitution of a head-on collision (two spheres d = 1, m = 1, no gravity)
# ---------------------------------------------------------------------------------------------
# e follows from kn, gamma_n as for gran/hooke (the shipped c = 0.91): linear spring, damping
# gamma_n m_eff v_n, with and without tangential friction
HOOKE_LIKE = {
    "gran_hooke_history_friction": PAIRS["hooke_history_friction"],
    "granular_hooke_mass_velocity_friction":
        "pair_style granular\npair_coeff * * hooke ${gv_kn_pp} ${gv_gamma_pp} damping "
        "mass_velocity tangential linear_history $(2.0/7.0*v_gv_kn_pp) 0.5 0.5\n",
    "granular_hooke_mass_velocity_smooth":
        "pair_style granular\npair_coeff * * hooke ${gv_kn_pp} ${gv_gamma_pp} damping "
        "mass_velocity tangential linear_nohistory 0.0 0.0\n",
}


def measured_e(tmp_path, pair, v):
    _, out = run_lmp(pair_input("1e-2", v).replace(HOOKE, pair), tmp_path)
    v1, v2 = tagged(out, "RESULT")
    return (v2 - v1) / (2.0 * v)


@pytest.mark.parametrize("style", sorted(HOOKE_LIKE))
def test_restitution_hooke_laws(tmp_path, lmp_exists, style):
    for v in (0.5, 2.0):
        e = measured_e(tmp_path, HOOKE_LIKE[style], v)
        assert abs(e / 0.91 - 1.0) < 0.005, f"{style}: e = {e} at v = {v}"
    assert measured_e(tmp_path, HOOKE_LIKE[style], 0.5) == pytest.approx(
        measured_e(tmp_path, HOOKE_LIKE[style], 2.0), abs=1e-9)


def collision_e(stiffness, damping, meff=0.5, v0=1.0, nsteps=20000):
    """Restitution of m_eff delta'' = -S(delta) delta - eta(S) delta', delta(0) = 0,
    delta'(0) = v0, until delta returns to 0 (RK4; a first pass finds the contact time, the
    second takes nsteps steps per contact)."""
    def acc(d, w):
        s = stiffness(max(d, 0.0))
        return -(s * d + damping(s) * w) / meff

    def collide(h):
        d, w, t = 0.0, v0, 0.0
        while True:
            k1d, k1w = w, acc(d, w)
            k2d, k2w = w + 0.5 * h * k1w, acc(d + 0.5 * h * k1d, w + 0.5 * h * k1w)
            k3d, k3w = w + 0.5 * h * k2w, acc(d + 0.5 * h * k2d, w + 0.5 * h * k2w)
            k4d, k4w = w + h * k3w, acc(d + h * k3d, w + h * k3w)
            dn = d + h / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d)
            wn = w + h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w)
            if dn <= 0.0:
                frac = d / (d - dn)
                return t + frac * h, -(w + frac * (wn - w)) / v0
            d, w, t = dn, wn, t + h

    tc, _ = collide(1e-5)
    return collide(tc / nsteps)[1]


def tsuji_alpha(e):
    return (1.2728 - 4.2783 * e + 11.087 * e ** 2 - 22.348 * e ** 3 + 27.467 * e ** 4
            - 18.022 * e ** 5 + 4.8218 * e ** 6)


# Hertz with Tsuji's damping eta = alpha(e) sqrt(m_eff S), S = k_n a the Hertz stiffness
# (a = sqrt(R_eff delta), R_eff = 1/4): e is the same at every impact speed, given by the law
R_EFF = 0.25
HERTZ_TSUJI = {
    "granular_hertz_tsuji_friction":
        ("pair_style granular\npair_coeff * * hertz 1.0e5 0.8 damping tsuji tangential "
         "linear_history 1.0e4 0.5 0.5\n", 1.0e5, 0.8),
    "granular_hertz_material_tsuji_mindlin":
        ("pair_style granular\npair_coeff * * hertz/material 1.0e6 0.5 0.3 tangential mindlin "
         "NULL 1.0 0.4 damping tsuji\n", 4.0 / 3.0 * 1.0e6 / (2.0 * (1.0 - 0.3 ** 2)), 0.5),
}


@pytest.mark.parametrize("style", sorted(HERTZ_TSUJI))
def test_restitution_hertz_tsuji(tmp_path, lmp_exists, style):
    pair, kn, epar = HERTZ_TSUJI[style]
    alpha = tsuji_alpha(epar)
    ref = collision_e(lambda d: kn * math.sqrt(R_EFF * d),
                      lambda s: alpha * math.sqrt(0.5 * s))
    for v in (0.5, 2.0):
        e = measured_e(tmp_path, pair, v)
        assert e == pytest.approx(ref, abs=1e-3), f"{style}: e = {e} at v = {v}, law {ref}"


@pytest.mark.parametrize("normal", ["hooke", "hertz"])
def test_restitution_coeff_restitution(tmp_path, lmp_exists, normal):
    """damping coeff_restitution (LAMMPS after 2021): hooke gives e exactly; hertz gives the
    e of its damping law (eta = 2 sqrt(5/6) sqrt(3/2) (-ln e)/sqrt(pi^2 + ln^2 e) sqrt(m_eff S)),
    close to e."""
    e_set = 0.8
    k = "${gv_kn_pp}" if normal == "hooke" else "1.0e5"
    pair = (f"pair_style granular\npair_coeff * * {normal} {k} {e_set} damping coeff_restitution "
            "tangential linear_history 1.0e4 0.5 0.5\n")
    rc, out = run_lmp(pair_input("1e-2", 1.0).replace(HOOKE, pair), tmp_path, check=False)
    if rc != 0 and "unrecognized damping model" in out:
        pytest.skip("this LAMMPS has no damping coeff_restitution")
    assert rc == 0, out[-3000:]
    e = measured_e(tmp_path, pair, 1.0)
    if normal == "hooke":
        assert abs(e / e_set - 1.0) < 0.005, f"e = {e}"
    else:
        le = math.log(e_set)
        damp = -math.sqrt(1.5) * 2.0 * math.sqrt(5.0 / 6.0) * le / math.sqrt(math.pi ** 2 + le ** 2)
        ref = collision_e(lambda d: 1.0e5 * math.sqrt(R_EFF * d),
                          lambda s: damp * math.sqrt(0.5 * s))
        assert e == pytest.approx(ref, abs=1e-3)
        assert abs(e / e_set - 1.0) < 0.05
        assert measured_e(tmp_path, pair, 2.0) == pytest.approx(e, abs=1e-3)


# ---------------------------------------------------------------------------------------------
# the vibrated bed: ledger closure, chunk sums, 1 vs 2 ranks
# ---------------------------------------------------------------------------------------------
BEDS = {
    "hertz_smooth": PAIRS["hertz_smooth"],
    "hertz_friction": PAIRS["hertz_friction"],
    "granular_hertz_smooth":
        "pair_style granular\npair_coeff * * hertz $(10*v_gv_kn_pp) ${gv_gamma_pp} damping "
        "mass_velocity tangential linear_nohistory 0.0 0.0\n",
    "granular_hertz_material_friction_rolling_twisting":
        FRICTION["granular_hertz_material_mindlin_rolling_twisting"],
}
FRICTIONLESS = ("hertz_smooth", "granular_hertz_smooth")

# compute chunk/atom: z slabs of the bed (every atom in one); fix ave/chunk: the time average of
# each slab's summed per-atom powers over the window's steps 1 ... N
CHUNKS = """
compute slabs all chunk/atom bin/1d z lower 1.0 bound z 0.0 60.0 units box
fix prof all ave/chunk 1 ${nsteps} ${nsteps} slabs c_pow[1] c_pow[2] c_pow[3] norm none file prof.txt format " %.17g"
fix pw all ave/time 1 1 1 c_pow[1] c_pow[2] c_pow[3] file pw.txt format " %.17g"
"""


@pytest.mark.parametrize("style", sorted(BEDS))
def test_bed_ledger_and_chunk_sums(tmp_path, lmp_exists, style):
    """The ledger closes (all three residuals < 1e-10 of E_b), and the slabs' power sums give the
    ledger's pair works: N dt (sum over slabs of the mean) = E_pp + dt (P_N - P_0)/2 (the
    trapezoid's ends), per channel."""
    n, dt = 2000, 1e-4
    v = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": n, "nthermo": n}
    text = bed_text(BEDS[style]).replace("run             ${nsteps}",
                                         CHUNKS + "run             ${nsteps}")
    _, out = run_lmp(text, tmp_path, variables=v)
    led = tagged(out, "LEDGER")
    eb = abs(led[EB])
    assert eb > 5.0
    for i in (RPAR, RPERP, RROT):
        assert abs(led[i]) < 1e-10 * eb, f"residual ledger[{i + 1}] = {led[i]}"
    if style in FRICTIONLESS:
        assert led[EROT] == 0.0 and led[DKROT] == 0.0
    else:
        assert abs(led[EROT]) > 1e-3 * eb
    rows = read_profile(os.path.join(str(tmp_path), "prof.txt"))
    assert sum(r[2] for r in rows) == pytest.approx(200.0)    # every atom in a slab
    _, pw = trapz_file(os.path.join(str(tmp_path), "pw.txt"), dt)
    for col, e_pp in ((3, led[EPAR]), (4, led[EPERP]), (5, led[EROT])):
        chunk_sum = n * dt * sum(r[col] for r in rows)
        ends = 0.5 * dt * (pw[-1][col - 2] - pw[0][col - 2])
        assert chunk_sum == pytest.approx(e_pp + ends, abs=1e-10 * eb), f"column {col}"


@pytest.mark.parametrize("style", sorted(BEDS))
def test_bed_one_vs_two_ranks(tmp_path, lmp_exists, style):
    v = {"potdir": POTENTIALS, "nequil": 2000, "nsteps": 2000}
    _, a = run_lmp(bed_text(BEDS[style]), tmp_path, variables=v)
    _, b = run_lmp(bed_text(BEDS[style]), tmp_path, np=2, variables=v)
    la, lb = tagged(a, "LEDGER"), tagged(b, "LEDGER")
    scale = max(abs(x) for x in la[1:9])
    assert abs(la[EB]) > 5.0, "the base must have done work"
    for i in list(range(1, 9)) + [DKROT, EROT]:
        assert abs(la[i] - lb[i]) <= 1e-7 * scale, f"ledger[{i + 1}] 1 rank {la[i]} 2 ranks {lb[i]}"
    for i in (RPAR, RPERP, RROT):
        assert abs(lb[i]) < 1e-10 * abs(lb[EB])
