"""Contact relations of the soft engine, in one place for the granvib command and
tools/make_potentials.py; the C++ side of the same relations is granvib::SpringDashpot in
src/GRANVIB/granvib_physics.h (the LAMMPS fixes), and unittest/python/test_schema_agreement.py
checks that both give the same numbers.

Linear spring-dashpot normal contact, F_n = k_n delta - m_eff gamma_n v_n (the form of LAMMPS'
pair gran/hooke, gamma_n in 1/time). For a restitution e in (0, 1] and a contact time t_c:
    gamma_n = -2 ln(e) / t_c,    k_n = m_eff (pi^2 / t_c^2 + gamma_n^2 / 4);
inverse: omega = sqrt(k_n / m_eff - gamma_n^2 / 4), t_c = pi / omega, e = exp(-gamma_n t_c / 2).
Pair contacts of equal spheres have m_eff = m/2, wall and base contacts m_eff = m.
Rough spheres: the tangential spring-dashpot of tangential_spring_dashpot (its docstring derives
it), Walton's rule walton_beta.
"""
from __future__ import annotations

import math


def spring_dashpot(e: float, tc: float, meff: float) -> tuple[float, float]:
    """(k_n, gamma_n) for restitution e in (0, 1], contact time tc > 0 and effective mass
    meff > 0 (as granvib::SpringDashpot::from_e_tc)."""
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {e}")
    if not (tc > 0.0 and meff > 0.0):
        raise ValueError("t_c and m_eff must be > 0")
    gamma = -2.0 * math.log(e) / tc
    kn = meff * (math.pi ** 2 / tc ** 2 + 0.25 * gamma ** 2)
    return kn, gamma


def restitution(kn: float, gamma: float, meff: float) -> tuple[float, float]:
    """Inverse: (e, t_c) of a linear spring-dashpot with spring kn and damping rate gamma."""
    omega = math.sqrt(kn / meff - 0.25 * gamma ** 2)
    tc = math.pi / omega
    return math.exp(-0.5 * gamma * tc), tc


# ------------------------------------------------------------------------------------------
# rough spheres: the tangential spring-dashpot
# ------------------------------------------------------------------------------------------
def tangential_mass(meff: float, q: float) -> float:
    """The tangential effective mass of a contact, m_t = m_eff q / (1 + q): a tangential force F
    at the contact point changes the contact point's relative velocity at the rate
    F (1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j) = F (1 + 1/q) / m_eff for I = q m r^2 (every sphere
    with the same q; a wall or the base: m_eff = m)."""
    return meff * q / (1.0 + q)


def tangential_spring_dashpot(beta0: float, tc: float, meff: float,
                              q: float = 0.4) -> tuple[float, float]:
    """(k_t, gamma_t) of a history tangential spring-dashpot whose sticking contacts have the
    tangential restitution beta0 in (-1, 1] over a contact of duration tc (the normal contact
    time), for effective mass meff and inertia I = q m r^2.

    The force is that of LAMMPS' gran/hooke/history (and the GRANVIB fixes' `tangential`
    keyword): F_t = -(k_t xi + m_eff gamma_t u), xi = the integral of the contact point's
    relative tangential velocity u over the contact, capped at mu |F_n|. While the contact
    sticks, u obeys (tangential_mass):
        xi'' + 2 zeta xi' + Omega^2 xi = 0,   2 zeta = (1 + 1/q) gamma_t,
        Omega^2 = (1 + 1/q) k_t / m_eff,
    so with xi(0) = 0, xi'(0) = u_0 and omega = sqrt(Omega^2 - zeta^2):
        u(t) / u_0 = exp(-zeta t) [cos(omega t) - (zeta / omega) sin(omega t)],
    and the contact ends at t = tc with beta = -u(tc) / u_0 (tangential_restitution).

    beta0 in (0, 1]: omega tc = pi (the damped tangential half-period equals the normal contact
    time) and exp(-zeta tc) = beta0:
        zeta = -ln(beta0) / tc,   gamma_t = 2 zeta q / (1 + q) = -2 ln(beta0) q / ((1 + q) tc),
        k_t = m_t (pi^2 + ln^2 beta0) / tc^2,   m_t = m_eff q / (1 + q).
    This is the normal relation (spring_dashpot) with m_t for m_eff and beta0 for e; with
    beta0 = c: k_t / k_n = q / (1 + q) and gamma_t / gamma_n = q / (1 + q), and the tangential
    force is then the normal force times a constant while the contact sticks, so that a contact
    with tan(psi) = |u_0| / v_n <= mu (1 + 1/q) sticks throughout and one beyond slides
    throughout: Walton's rule, up to the normal force's attractive tail (walton_beta).
    beta0 in (-1, 0]: no damping (gamma_t = 0) and omega tc = arccos(-beta0) <= pi / 2 (a spring
    whose quarter to half period is the contact):
        k_t = m_t arccos(-beta0)^2 / tc^2.
    (The two branches do not meet at beta0 = 0: beta0 -> 0+ needs zeta -> infinity.)
    beta0 = -1 (smooth) is k_t = gamma_t = 0 and is refused here: a smooth contact has no
    tangential model."""
    if not -1.0 < beta0 <= 1.0:
        raise ValueError(f"tangential restitution must be in (-1, 1], got {beta0}")
    if not (tc > 0.0 and meff > 0.0 and q > 0.0):
        raise ValueError("t_c, m_eff and q must be > 0")
    mt = tangential_mass(meff, q)
    if beta0 > 0.0:
        lb = math.log(beta0)
        return mt * (math.pi ** 2 + lb * lb) / tc ** 2, abs(2.0 * lb * q / ((1.0 + q) * tc))
    return mt * math.acos(-beta0) ** 2 / tc ** 2, 0.0


def tangential_restitution(kt: float, gamma_t: float, meff: float, q: float,
                           tc: float) -> float:
    """Inverse: the tangential restitution -u(tc) / u_0 of a sticking contact of duration tc with
    spring kt and damping rate gamma_t (tangential_spring_dashpot's ODE; overdamped too)."""
    k = (1.0 + 1.0 / q)
    zeta = 0.5 * k * gamma_t
    W2 = k * kt / meff
    d = W2 - zeta * zeta
    if d > 0.0:
        w = math.sqrt(d)
        return -math.exp(-zeta * tc) * (math.cos(w * tc) - zeta / w * math.sin(w * tc))
    if d == 0.0:
        return -math.exp(-zeta * tc) * (1.0 - zeta * tc)
    s = math.sqrt(-d)
    return -math.exp(-zeta * tc) * (math.cosh(s * tc) - zeta / s * math.sinh(s * tc))


def walton_beta(tan_psi: float, beta0: float, mu: float, c: float, q: float = 0.4) -> float:
    """Walton's tangential restitution of a collision with tan(psi) = |u_t| / v_n (u_t: the
    contact point's relative tangential velocity, spin included; v_n: the normal approach
    speed): beta = min(beta0, -1 + mu (1 + c) (1 + 1/q) / tan(psi)); the contact slides
    throughout (Coulomb) beyond tan(psi) = mu (1 + c) (1 + 1/q) / (1 + beta0), and sticks with
    beta0 below. tan_psi = 0: beta0."""
    if tan_psi <= 0.0:
        return beta0
    return min(beta0, -1.0 + mu * (1.0 + c) * (1.0 + 1.0 / q) / tan_psi)
