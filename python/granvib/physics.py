"""Contact relations of the soft engine, in one place for the granvib command and
tools/make_potentials.py; the C++ side of the same relations is granvib::SpringDashpot in
src/GRANVIB/granvib_physics.h (the LAMMPS fixes), and unittest/python/test_schema_agreement.py
checks that both give the same numbers.

Linear spring-dashpot normal contact, F_n = k_n delta - m_eff gamma_n v_n (the form of LAMMPS'
pair gran/hooke, gamma_n in 1/time). For a restitution e in (0, 1] and a contact time t_c:
    gamma_n = -2 ln(e) / t_c,    k_n = m_eff (pi^2 / t_c^2 + gamma_n^2 / 4);
inverse: omega = sqrt(k_n / m_eff - gamma_n^2 / 4), t_c = pi / omega, e = exp(-gamma_n t_c / 2).
Pair contacts of equal spheres have m_eff = m/2, wall and base contacts m_eff = m.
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
