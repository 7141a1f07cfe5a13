"""The soft engine's run plan: timestep, steps and sampling cadences, all whole numbers of steps
aligned with the base period and with the hard engine's averaging window."""
from __future__ import annotations

import math

from . import contract
from . import scene as sc
from .soft_params import SoftError, contact_parameters

# the largest compression of a contact, in d, the soft engine runs: under the weight of one
# sphere (the LAMMPS ledger warns above 5 % of a pair's contact distance) and at the impact of
# a sphere leaving the base at 2 v_b (a diameter; the cylinder's LAMMPS box ends 1.5 d beyond
# the wall contact: deeper wall hits lose atoms)
WEIGHT_OVERLAP = 0.05
IMPACT_OVERLAP = 1.0


def _divisors(n: int) -> list[int]:
    small = [d for d in range(1, math.isqrt(n) + 1) if n % d == 0]
    return small + [n // d for d in reversed(small)]


def check_contacts(scene: dict, cp: dict, period: float) -> None:
    """Refuse, before LAMMPS starts, contacts too soft for the scene's driving: a pair or base
    contact longer than half a base period (the base reverses within it), a contact that a
    sphere leaving the base at 2 v_b compresses by more than IMPACT_OVERLAP (v t_c / pi for a
    linear contact), or a pair or base contact that the weight of a sphere compresses by more
    than WEIGHT_OVERLAP (m g / k_n).
    The messages name the key, the numbers and a contact time that passes."""
    soft = scene["soft"]
    pair = "soft.level" if soft["level"] else "soft.tc"
    kinds = [("pair", pair, cp["tc"], cp["kn_pp"])]
    if contract.geometry(scene) != "periodic":
        kinds.append(("wall", "soft.tc_wall" if soft["tc_wall"] else pair, cp["tc_wall"],
                      cp["kn_wall"]))
    kinds.append(("base", "soft.tc_base" if soft["tc_base"] else pair, cp["tc_base"],
                  cp["kn_base"]))
    nu = scene["base"]["frequency"]
    v = 2.0 * sc.base_speed(scene)
    g = scene["system"]["gravity"]
    for what, key, tc, kn in kinds:
        where = f"{key} = {tc:g} (the {what} contact time)"
        if what != "wall" and tc > 0.5 * period:
            raise SoftError(f"{where}: longer than half the base period 1 / (2 nu) = "
                            f"{0.5 * period:g} (nu = {nu:g}): the base reverses within one "
                            f"contact; use a contact time well below it (e.g. {0.05 * period:.3g})")
        hit = v * tc / math.pi
        if hit > IMPACT_OVERLAP:
            raise SoftError(f"{where}: a sphere leaving the base at 2 v_b = {v:g} compresses "
                            f"the {what} contact by about 2 v_b t_c / pi = {hit:.3g} d, more "
                            f"than {IMPACT_OVERLAP:g} d; use a contact time below "
                            f"{IMPACT_OVERLAP * math.pi / v:.3g}")
        sink = g / kn            # the weight m g = g of one sphere resting on the contact
        if what != "wall" and sink > WEIGHT_OVERLAP:
            raise SoftError(f"{where}: the weight of one sphere (g = {g:g}) compresses the "
                            f"{what} contact by m g / k_n = {sink:.3g} d (k_n = {kn:.6g}), more "
                            f"than {WEIGHT_OVERLAP:g} d; use a contact time below "
                            f"{tc * math.sqrt(WEIGHT_OVERLAP / sink):.3g}")


def plan(scene: dict) -> dict:
    """Steps and sampling cadences, all integer steps and aligned with the base period.

    The averaging window is the hard engine's (sc.averaging_window: blocks of whole base
    periods). The timestep is shortened (by at most 1 %) so that a base period is exactly P
    steps, P a multiple of the power cadence pe; the sample cadence is the divisor of the block
    length closest to [run] sample_interval (trying at most 50 P, from the longest timestep, for
    one within 10 %). Blocks, samples and map outputs then fall on whole periods, and LAMMPS'
    fixes, which output on multiples of their Nfreq, line up with the window.
    """
    cp = contact_parameters(scene)
    w = sc.averaging_window(scene)
    T, kb = w["period"], w["periods_per_block"]
    check_contacts(scene, cp, T)
    pe = scene["soft"]["power_every"] or max(1, round(0.1 * cp["tc"] / cp["dt"]))
    c0 = math.ceil(T / cp["dt"] / pe)
    best = None
    for c in range(c0, max(c0 + 1, min(c0 + 50, math.floor(1.01 * c0) + 1))):
        P = pe * c                            # steps per base period (dt shortened, never longer)
        nfreq = kb * P
        target = scene["run"]["sample_interval"] / (T / P)
        ns = min(_divisors(nfreq), key=lambda d: (abs(math.log(d / target)), d))
        miss = abs(math.log(ns / target))
        if best is None or miss < best[0] - 1e-12:
            best = (miss, P, ns)
        if miss <= math.log(1.1):
            break
    _, P, ns = best
    dt = T / P
    nfreq = kb * P
    B = w["blocks"]
    navg = B * nfreq
    neq = w["start_blocks"] * nfreq
    thermo = max(1, min(navg, neq or navg) // 100)
    # snapshots: every the whole number of steps nearest to [run] snapshot_interval (0: none)
    si = scene["run"].get("snapshot_interval", 0.0)
    snap = max(1, round(si / dt)) if si > 0 else 0
    cp = dict(cp, dt=dt, dt_requested=cp["dt"])
    return dict(cp, blocks=B, sample_every=ns, power_every=pe, nfreq=nfreq, navg=navg, neq=neq,
                thermo=thermo, period_steps=P, window=w, snapshot_every=snap)
