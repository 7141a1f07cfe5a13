"""The soft engine (`granvib run --engine soft`) swept over the extremes of its parameters
(validation tier; doc/extremes.md, "The extremes sweep (soft engine)"): gravity, base speed
over gravity, frequency, N, R, every restitution from 0 to 1, contact times too long for the
base period, the impacts or the weight, timesteps too long for the contact time, overlapping
initial states.

Each case is examples/scenes/small.toml (N = 200 in R = 5, the headline restitutions and base)
over 1 + 2 time units in two blocks, without maps, with one or a few keys changed. It is one of:
  run       exit 0, a closing ledger (both residuals below 1e-8 of the flows), the atom count
            constant, and none of the LAMMPS styles' warnings about unresolved contacts
            (timestep against the contact time, overlaps, positive pair work) in log.lammps
  warns     the same, except that log.lammps carries the warning given (its text asserted)
  refused   a nonzero exit before LAMMPS starts (no in.granvib, no log.lammps, no summary.json)
            with its own message naming the key and the numbers
Never a crash, a hang, lost atoms or a LAMMPS error. `-s` prints one `[measured]` line per case.
The refused cases alone (`-k refused`, a second or two) are also in the unit tier.
"""
import json
import math
import os
import shutil
import tempfile
import time

import pytest

from conftest import EDMD, LMP, PY, SCENES, clean_env, need, run

SCENE = os.path.join(SCENES, "small.toml")
SHORT = ["run.equilibrate=1", "run.average=2", "run.blocks=2", "soft.maps=false"]

# the LAMMPS styles' warnings about unresolved contacts (unittest/lammps/test_numerics.py)
OVERLAP = "Fix granvib/ledger: atoms "
WORK = "Fix granvib/ledger: the pair contacts did positive work"
DT_PAIR = "Compute granvib/power timestep "
DT_WALL = "Fix granvib/wall timestep "
DT_BASE = "Fix granvib/base timestep "
UNRESOLVED = (OVERLAP, WORK, DT_PAIR, DT_WALL, DT_BASE, "exceeds t_c/")


def scaled(g, extra=()):
    """The short scene in the units of gravity g: the same dimensionless system (nu, T, the
    times and the contact time scaled by sqrt(g))."""
    s = math.sqrt(g)
    return [f"system.gravity={g!r}", f"base.frequency={1.13 * s!r}", f"run.temperature={g!r}",
            f"run.equilibrate={1 / s!r}", f"run.average={2 / s!r}",
            f"run.sample_interval={0.1 / s!r}", f"soft.tc={0.01 / s!r}"] + list(extra)


def nu_scaled(nu, extra=()):
    """The short scene at base frequency nu with gravity (nu / 1.13)^2."""
    return scaled((nu / 1.13) ** 2, extra)


# a known gap: the impact check's 2 v_b t_c / pi = 0.99 d passes, and LAMMPS loses an atom
# through the soft wall ("Lost atoms: original 200 current 199"); the same wall contact time at
# nu = 11.3 (examples/paper/strong, t_c_wall = 0.09: 2 v_b t_c / pi = 0.9) overlaps ~0.3 d
LOST = "known gap: loses an atom through the wall"
HALF_PERIOD = "longer than half the base period 1 / (2 nu) = "
C0 = "restitution 0.0: the soft engine needs 0 < c <= 1"

# (id, --set list, expectation, warning (warns) or message (refused) fragment, or note (run))
CASES = [
    # gravity
    ("g=1e-3, scaled units", scaled(1e-3), "run", ""),
    ("g=1e2, scaled units", scaled(1e2), "run", ""),
    ("g=1e-8, scaled units", scaled(1e-8), "run", ""),
    ("g=1e-3", ["system.gravity=1e-3"], "run", "flights of 3146 time units: not a steady state"),
    ("g=1e2", ["system.gravity=1e2"], "run", "a bed the base cannot lift"),
    ("g=1e2, tc=0.1", ["system.gravity=1e2", "soft.tc=0.1"], "refused",
     "soft.tc = 0.1 (the pair contact time): the weight of one sphere (g = 100) compresses the "
     "pair contact by m g / k_n = 0.202 d"),
    # base speed over gravity
    ("v_b/g=15.7", ["base.frequency=11.3"], "warns", OVERLAP),
    ("v_b/g=15.7, tc=3e-3", ["base.frequency=11.3", "soft.tc=3e-3"], "run", ""),
    ("v_b/g=1e2", ["base.frequency=71.8"], "refused",
     "soft.tc = 0.01 (the pair contact time): " + HALF_PERIOD + "0.00696379 (nu = 71.8)"),
    ("v_b/g=1e2, tc=1e-3", ["base.frequency=71.8", "soft.tc=1e-3"], "run", ""),
    # frequency
    ("nu=1e-3, scaled units", nu_scaled(1e-3), "run", ""),
    ("nu=1e3, scaled units", nu_scaled(1e3), "run", ""),
    ("nu=1e-2", ["base.frequency=1e-2"], "run",
     "equilibrate = 1 and average = 2 each round up to one base period of 100 (5e5 steps)"),
    # N and R
    ("N=1", ["system.particles=1"], "run", ""),
    ("dense, N=2000 in R=5", ["system.particles=2000"], "run", "a bed ~25 layers deep"),
    ("R=0.5001, N=1", ["system.particles=1", "system.radius=0.5001"], "run", ""),
    ("R=0.6, N=20", ["system.particles=20", "system.radius=0.6"], "run",
     "a column one sphere wide"),
    ("R=100, N=400", ["system.particles=400", "system.radius=100", "bins.dr=5"], "run", ""),
    # restitutions
    ("c=c_b=c_w=1", ["particle.restitution=1", "base.restitution=1", "wall.restitution=1"],
     "run", ""),
    ("c=c_b=c_w=1e-6", ["particle.restitution=1e-6", "base.restitution=1e-6",
                        "wall.restitution=1e-6"], "run", ""),
    ("c=0", ["particle.restitution=0"], "refused", "particle." + C0),
    ("c_b=0", ["base.restitution=0"], "refused", "base." + C0),
    ("c_w=0", ["wall.restitution=0"], "refused", "wall." + C0),
    # contact times against the base period, the impacts, the weight
    ("tc=1", ["soft.tc=1"], "refused",
     "soft.tc = 1 (the pair contact time): " + HALF_PERIOD + "0.442478 (nu = 1.13)"),
    ("tc_base=1", ["soft.tc_base=1"], "refused",
     "soft.tc_base = 1 (the base contact time): " + HALF_PERIOD + "0.442478"),
    ("tc_wall=10", ["soft.tc_wall=10"], "refused",
     "soft.tc_wall = 10 (the wall contact time): a sphere leaving the base at 2 v_b = 3.14592 "
     "compresses the wall contact by about 2 v_b t_c / pi = 10 d, more than 1 d"),
    ("A=10, nu=0.1, tc_wall=4", ["base.amplitude=10", "base.frequency=0.1", "soft.tc_wall=4",
                                 "run.average=10"], "refused",
     "soft.tc_wall = 4 (the wall contact time): a sphere leaving the base at 2 v_b = 8 "
     "compresses the wall contact by about 2 v_b t_c / pi = 10.2 d, more than 1 d"),
    ("A=10, nu=0.1, tc_wall=0.19", ["base.amplitude=10", "base.frequency=0.1",
                                    "soft.tc_wall=0.19", "run.average=10"], "run", ""),
    ("A=10, nu=0.1, tc_wall=0.39", ["base.amplitude=10", "base.frequency=0.1",
                                    "soft.tc_wall=0.39", "run.average=10"], "run", LOST),
    # the timestep against the contact time
    ("dt_fraction=0.1", ["soft.dt_fraction=0.1"], "warns", DT_PAIR),
    ("dt_fraction=0.2", ["soft.dt_fraction=0.2"], "warns", DT_BASE),
    ("dt_fraction=0.25", ["soft.dt_fraction=0.25"], "refused",
     "key soft.dt_fraction = 0.25: must be <= 0.2"),
    # overlapping initial states
    ("N=20000 in R=1", ["system.particles=20000", "system.radius=1"], "refused",
     "[system] particles = 20000: cannot place the particles without overlap"),
]


@pytest.fixture(scope="module")
def work():
    d = tempfile.mkdtemp(prefix="granvib_soft_sweep_")
    yield d
    shutil.rmtree(d, ignore_errors=True)


def run_case(work, name, sets, timeout=600):
    out = os.path.join(work, "".join(ch if ch.isalnum() or ch in "=.-" else "_" for ch in name))
    cmd = [PY, "-m", "granvib", "run", SCENE, "--engine", "soft", "--out", out, "--quiet"]
    cmd += sum((["--set", s] for s in SHORT + list(sets)), [])
    t0 = time.perf_counter()
    p = run(cmd, timeout=timeout, env=clean_env({"GRANVIB_LMP": LMP, "GRANVIB_EDMD": EDMD}))
    wall = time.perf_counter() - t0
    summary = os.path.join(out, "summary.json")
    d = json.load(open(summary)) if p.returncode == 0 else None
    return p, d, out, wall


def log_lines(out):
    path = os.path.join(out, "log.lammps")
    return open(path, errors="replace").read().splitlines() if os.path.exists(path) else []


def atom_counts(lines):
    """The atoms column of the thermo lines (step time atoms ...)."""
    counts = []
    for l in lines:
        t = l.split()
        if len(t) >= 4 and t[0].isdigit() and t[2].isdigit():
            try:
                float(t[1])
            except ValueError:
                continue
            counts.append(int(t[2]))
    return counts


PARAMS = [pytest.param(*c, id=f"{c[2]}:{c[0]}",
                       marks=[pytest.mark.xfail(strict=True, reason=c[3])] if c[3] == LOST
                       else []) for c in CASES]


@pytest.mark.parametrize("name,sets,expect,note", PARAMS)
def test_soft_extreme(work, name, sets, expect, note):
    need(LMP)
    need(EDMD)
    p, d, out, wall = run_case(work, name, sets)
    lines = log_lines(out)
    text = "\n".join(lines)
    if expect in ("run", "warns"):
        assert p.returncode == 0, f"{name}: exit {p.returncode}: {p.out[-2000:]}"
        assert "Lost atoms" not in text and "ERROR" not in text, text[-2000:]
        n = d["counts"].get("particles") or int(dict(s.split("=") for s in SHORT + sets
                                                    ).get("system.particles", 200))
        counts = atom_counts(lines)
        assert counts and set(counts) == {n}, f"{name}: atom counts {sorted(set(counts))}"
        b = d["balance"]
        res = [r for r in (b["par_residual"], b["perp_residual"]) if r is not None]
        assert res and all(abs(r) < 1e-8 for r in res), b
        warns = [l for l in lines if l.startswith("WARNING") and any(u in l for u in UNRESOLVED)]
        if expect == "run":
            assert not warns, f"{name}: unexpected warnings:\n" + "\n".join(warns)
        else:
            assert any(note in l for l in warns), f"{name}: no WARNING with {note!r}:\n" + \
                "\n".join(warns or lines[-20:])
        steps = d["counts"].get("steps_equilibrate", 0) + d["counts"].get("steps_average", 0)
        beta = d.get("beta")
        print(f"[measured] {name}: {steps} steps in {wall:.1f} s, residuals "
              + " ".join(f"{r:.1e}" for r in res)
              + (f", beta = {beta:.4f}" if beta is not None else ", no beta (no pair contacts)")
              + (f"; warns: {warns[0][:160]}" if expect == "warns" else "")
              + (f"; {note}" if note and expect == "run" else ""))
    else:
        assert p.returncode != 0, f"{name}: exit 0, expected a refusal"
        assert note in p.out, f"{name}: {p.out[-2000:]}"
        for f in ("in.granvib", "log.lammps", "summary.json"):
            assert not os.path.exists(os.path.join(out, f)), f"{name}: {f} written"
        msg = p.out.strip().splitlines()[-1] if p.out.strip() else ""
        print(f"[measured] {name}: refused (exit {p.returncode}, {wall:.1f} s): {msg}")
