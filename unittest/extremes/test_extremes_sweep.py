"""The hard engine swept over the extremes of its parameters (validation tier; doc/extremes.md,
"The extremes sweep"): gravity 1e-8 ... 1e2, base speed over gravity up to 1e4, frequency
1e-3 ... 1e3, N from 1 to 1e6, R from just above d/2 to 1e3, every restitution from 0 to 1.

Each case is one of:
  run       exit 0, a closing ledger (both residuals below 1e-9 of the flows), finite beta, and
            events/s at least a third of the reference scene's (measured first, in the same
            session; runs of fewer than 1e5 events are too short to time and are not compared)
  costly    the same, with events/s at least a tenth of the reference's, and the reason for the
            cost (its note; doc/extremes.md)
  refused   exit 2 at validation, before the run, with its own message and no summary.json
  collapse  exit 3, the inelastic-collapse message with its remedy (a bed at rest, which the
            hard-sphere model cannot follow without the TC model)
Never an internal error (exit 1), a crash or a hang (conftest.run). `-s` prints one
`[measured]` line per case.
"""
import json
import math
import os
import shutil
import tempfile

import pytest

from conftest import EDMD, SCENES, need, run

SCENE = os.path.join(SCENES, "headline.toml")
# the reference: the headline system's restitutions and base, N = 700 in R = 8.5, 5 + 20
SMALL = ["system.particles=700", "system.radius=8.5", "run.equilibrate=5", "run.average=20"]


def scaled(g, extra=()):
    """The SMALL scene in the units of gravity g: the same dimensionless system (A in d, nu,
    T and times scaled by sqrt(g)), so the engine's numbers change by orders of magnitude and
    its results must not."""
    s = math.sqrt(g)
    return [f"system.gravity={g}", f"base.frequency={1.13 * s!r}", f"run.temperature={g!r}",
            "system.particles=700", "system.radius=8.5", f"run.equilibrate={5 / s!r}",
            f"run.sample_interval={0.1 / s!r}", f"run.average={20 / s!r}"] + list(extra)


def nu_scaled(nu, extra=()):
    """The SMALL scene at base frequency nu with gravity (nu / 1.13)^2: the headline's
    dimensionless driving at that frequency"""
    return scaled((nu / 1.13) ** 2, extra)


# (id, --set list, expectation, message fragment (refused, collapse) or note (run))
CASES = [
    # gravity
    ("g=1e-8, scaled units", scaled(1e-8), "run", ""),
    ("g=1e-4, scaled units", scaled(1e-4), "run", ""),
    ("g=1e2, scaled units", scaled(1e2), "run", ""),
    ("g=1e-8, sine, scaled units", scaled(1e-8, ["base.waveform=sine"]), "run", ""),
    ("g=1e-8", SMALL + ["system.gravity=1e-8"], "refused", "must be <= 1e4 sqrt(g d) = 1"),
    ("g=1e-5", SMALL + ["system.gravity=1e-5"], "refused", "comes back after 2 v / g"),
    ("g=1e-3, sine", SMALL + ["system.gravity=1e-3", "base.waveform=sine"], "refused",
     "more than 100 times the whole run"),
    ("g=1e-2", SMALL + ["system.gravity=1e-2"], "run", "flights of 314 time units"),
    ("g=1e2, tc=1e-4", SMALL + ["system.gravity=1e2", "hard.tc=1e-4"], "costly",
     "a bed the base cannot lift: dense, 1.6e6 events per time unit"),
    # base speed over gravity
    ("v_b/g=15.7", SMALL + ["base.frequency=11.3"], "run", ""),
    ("v_b/g=15.7, no tails", SMALL + ["base.frequency=11.3", "hard.tc=1e-4",
                                      "hard.tc_clocks=shared"], "run", ""),
    ("v_b/g=1e2", SMALL + ["base.frequency=71.8"], "run", ""),
    ("v_b/g=1e2, sine", SMALL + ["base.frequency=45.7", "base.waveform=sine"], "run", ""),
    ("v_b/g=1e3", SMALL + ["base.frequency=718"], "run", "cell crossings of flights 1e4 d high"),
    ("v_b/g=1e4, g=1e-3", SMALL + ["system.gravity=1e-3", "base.frequency=7.184",
                                   "run.equilibrate=10", "run.average=200",
                                   "run.temperature=1e-3", "bins.zmax=100"], "run", ""),
    ("v_b=1e4", SMALL + ["base.frequency=7183"], "refused", "more than 100 times the whole run"),
    ("v_b above 1e4", SMALL + ["base.frequency=7200"], "refused", "must be <= 1e4 sqrt(g d)"),
    ("v_b=1e3, long run", SMALL + ["base.frequency=718", "run.average=2e4",
                                   "run.equilibrate=0"], "refused", "the cell grid"),
    # frequency
    ("nu=1e-3, scaled units", nu_scaled(1e-3), "run", ""),
    ("nu=1e3, scaled units", nu_scaled(1e3), "run", ""),
    ("nu=1e3, A=3.92e-4", SMALL + ["base.frequency=1e3", "base.amplitude=3.92e-4"], "run", ""),
    ("nu=1e3, A=0.348", SMALL + ["base.frequency=1e3"], "refused", "comes back after"),
    ("nu=1e-3, A=392", SMALL + ["base.frequency=1e-3", "base.amplitude=392"], "collapse",
     "inelastic collapse"),
    ("nu t above 1e11", SMALL + ["run.average=1e11"], "refused", "base periods"),
    # N and R
    ("N=1", ["system.particles=1", "system.radius=8.5", "run.equilibrate=5",
             "run.average=20"], "run", ""),
    ("N=1e6, R=300", ["system.particles=1000000", "system.radius=300", "run.equilibrate=0.2",
                      "run.average=0.3", "run.sample_interval=0.1", "bins.dr=5", "bins.dz=1"],
     "costly", "the memory hierarchy: ~250 MB of state beyond the caches (doc/performance.md)"),
    ("R=0.5001, N=1", ["system.particles=1", "system.radius=0.5001", "run.equilibrate=5",
                       "run.average=20"], "run", ""),
    ("R=0.6, N=20", ["system.particles=20", "system.radius=0.6", "run.equilibrate=5",
                     "run.average=20"], "run", "a column one sphere wide"),
    ("R=1e3, N=1e4", ["system.particles=10000", "system.radius=1000", "run.equilibrate=5",
                      "run.average=20", "bins.dr=20"], "run", ""),
    # restitutions
    ("c=1", SMALL + ["particle.restitution=1"], "run", ""),
    ("c_b=1", SMALL + ["base.restitution=1"], "run", ""),
    ("c_w=1", SMALL + ["wall.restitution=1"], "run", ""),
    ("c=c_b=c_w=1", SMALL + ["particle.restitution=1", "base.restitution=1",
                             "wall.restitution=1"], "run", ""),
    ("c=0.5, tc=1e-4", SMALL + ["particle.restitution=0.5", "hard.tc=1e-4"], "costly",
     "a dense bed: more neighbours per scan, and the TC model's elastic chains"),
    ("c=0", SMALL + ["particle.restitution=0"], "collapse", "remedy"),
    ("c_b=0", SMALL + ["base.restitution=0"], "collapse", "remedy"),
    ("c_w=0", SMALL + ["wall.restitution=0"], "collapse", "remedy"),
    ("c=0, tc=1e-4", SMALL + ["particle.restitution=0", "hard.tc=1e-4"], "collapse",
     "despite the TC model"),
]


@pytest.fixture(scope="module")
def work():
    d = tempfile.mkdtemp(prefix="granvib_sweep_")
    yield d
    shutil.rmtree(d, ignore_errors=True)


def run_case(work, name, sets, timeout=1200):
    out = os.path.join(work, name.replace(" ", "_").replace("/", "_").replace(",", ""))
    cmd = [need(EDMD), SCENE, "--out", out, "--quiet"] + sum((["--set", s] for s in sets), [])
    p = run(cmd, timeout=timeout)
    summary = os.path.join(out, "summary.json")
    d = json.load(open(summary)) if p.returncode == 0 else None
    return p, d, summary


@pytest.fixture(scope="module")
def reference(work):
    rates = []
    for k in range(3):
        p, d, _ = run_case(work, f"reference{k}", SMALL)
        assert p.returncode == 0, p.out
        rates.append(d["performance"]["events_per_second"])
    rate = sorted(rates)[1]
    print(f"\n[measured] reference (N = 700, R = 8.5, headline base, 5 + 20): "
          f"{rate:.3g} events/s (median of 3)")
    return rate


@pytest.mark.parametrize("name,sets,expect,note", CASES, ids=[c[0] for c in CASES])
def test_extreme(work, reference, name, sets, expect, note):
    p, d, summary = run_case(work, name, sets)
    msg = p.out.strip().splitlines()[-1] if p.out.strip() else ""
    if expect in ("run", "costly"):
        assert p.returncode == 0, f"{name}: exit {p.returncode}: {p.out[-2000:]}"
        assert d["finished"]
        b, perf = d["balance"], d["performance"]
        assert abs(b["par_residual"]) < 1e-9 and abs(b["perp_residual"]) < 1e-9, b
        assert math.isfinite(d["beta"])
        rate, events = perf["events_per_second"], perf["events"]
        print(f"[measured] {name}: {events:.3g} events, {rate:.3g} events/s "
              f"({rate / reference:.2f} of the reference), residuals "
              f"{b['par_residual']:.1e} {b['perp_residual']:.1e}, beta = {d['beta']:.4f}"
              + (f"; {note}" if note else ""))
        floor = 3.0 if expect == "run" else 10.0
        if events >= 1e5:
            assert rate > reference / floor, (
                f"{name}: {rate:.3g} events/s, below 1/{floor:g} of the reference "
                f"{reference:.3g}")
    elif expect == "refused":
        assert p.returncode == 2, f"{name}: exit {p.returncode}: {p.out[-2000:]}"
        assert note in p.out, f"{name}: {p.out}"
        assert not os.path.exists(summary)
        print(f"[measured] {name}: refused: {msg}")
    else:
        assert p.returncode == 3, f"{name}: exit {p.returncode}: {p.out[-2000:]}"
        assert "inelastic collapse" in p.out and note in p.out, p.out
        assert not os.path.exists(summary)
        print(f"[measured] {name}: stopped: {msg}")
