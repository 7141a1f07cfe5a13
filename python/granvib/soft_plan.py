"""The soft engine's run plan: timestep, steps and sampling cadences, all whole numbers of steps
aligned with the base period and with the hard engine's averaging window."""
from __future__ import annotations

import math

from . import scene as sc
from .soft_params import contact_parameters


def _divisors(n: int) -> list[int]:
    small = [d for d in range(1, math.isqrt(n) + 1) if n % d == 0]
    return small + [n // d for d in reversed(small)]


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
