"""Physics at the extremes through the user's interface (`granvib run`, lmp_granvib).
Label "validation". Every test prints one "[measured]" line (collected in doc/extremes.md).

The in-process hard-engine extremes (energy over 1e7 events, long-run invariants, the elastic
gas, strong-driving cost per event) are in test_extremes_hard.cpp.
"""
import json
import math
import os

import numpy as np
import pytest

from conftest import EDMD, LMP, POTENTIALS, PY, SCENES, clean_env, mpirun, need, run

SMALL = os.path.join(SCENES, "small.toml")


def granvib(tmp_path, text, engine, sets=(), timeout=900, name="run", check=True):
    scene = tmp_path / f"{name}.toml"
    scene.write_text(text)
    out = tmp_path / name
    cmd = [PY, "-m", "granvib", "run", str(scene), "--engine", engine, "--out", str(out),
           "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    p = run(cmd, timeout=timeout, env=clean_env({"GRANVIB_LMP": LMP, "GRANVIB_EDMD": EDMD}))
    if check:
        assert p.returncode == 0, p.out[-3000:]
        return json.load(open(out / "summary.json")), out
    return p, out


def profile(out, name="profiles_z.csv"):
    lines = [l for l in open(out / name) if not l.startswith("#")]
    cols = lines[0].strip().split(",")
    data = np.array([[float(x) if x not in ("", "nan") else np.nan for x in l.strip().split(",")]
                     for l in lines[1:] if l.strip()])
    return {c: data[:, i] for i, c in enumerate(cols)}


def thermo_rows(log):
    """Token lists of the thermo lines (step time atoms ... of the generated input)."""
    rows = []
    for line in log.splitlines():
        t = line.split()
        if len(t) in (5, 7) and t[0].isdigit() and t[2].isdigit():
            try:
                [float(x) for x in t]
            except ValueError:
                continue
            rows.append(t)
    return rows


def report(msg):
    print("[measured] " + msg)


SCENE_SMALL = """[system]
particles = {N}
radius = {R}
[base]
amplitude = {A}
frequency = {nu}
restitution = {cb}
[particle]
restitution = {c}
[wall]
restitution = {cw}
[run]
seed = 5
temperature = {T}
equilibrate = {eq}
average = {av}
sample_interval = {si}
blocks = 8
[bins]
dr = {dr}
dz = {dz}
zmax = {zmax}
[hard]
tc = 1e-4
[soft]
tc = {tc}
dt_fraction = {dtf}
maps = {maps}
"""


def scene(**kw):
    v = dict(N=100, R=4.0, A=0.348, nu=1.13, cb=0.88, c=0.91, cw=0.68, T=1.0, eq=10.0, av=20.0,
             si=0.1, dr=0.5, dz=0.25, zmax=20.0, tc=1e-2, dtf=0.02, maps="false")
    v.update(kw)
    return SCENE_SMALL.format(**v)


# ------------------------------------------------------------------------------------------
# elastic limits: c = 1 -> beta = 1; c_w = 1 -> beta = 0 (and beta_wall = 0)
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ["hard", "soft"])
def test_elastic_particles_give_beta_one(tmp_path, engine):
    need(EDMD if engine == "hard" else LMP)
    av = 200.0 if engine == "hard" else 20.0
    s, _ = granvib(tmp_path, scene(c=1.0, av=av, eq=10.0), engine)
    report(f"{engine}: c = 1: beta = {s['beta']:.6f} +- {s['beta_err']:.2g}, D_pp / P_b = "
           f"{s['D_pp'] / s['P_b']:.2e}")
    if engine == "hard":
        # each elastic collision moves energy between directions without loss: exact
        assert abs(s["beta"] - 1.0) < 1e-9
        assert abs(s["D_pp"]) < 1e-9 * abs(s["D_pp_par"])
    else:
        # soft: the energy stored in open contacts at the window ends, O(t_c / t)
        assert abs(s["beta"] - 1.0) < max(3 * s["beta_err"], 0.02), s["beta"]
        assert abs(s["D_pp"]) < 0.02 * abs(s["D_pp_par"])


@pytest.mark.parametrize("engine", ["hard", "soft"])
def test_elastic_wall_gives_beta_zero(tmp_path, engine):
    """No energy lost at the wall: the perpendicular balance then needs D_pp_perp -> 0."""
    need(EDMD if engine == "hard" else LMP)
    av = 400.0 if engine == "hard" else 40.0
    s, _ = granvib(tmp_path, scene(cw=1.0, av=av, eq=20.0), engine)
    report(f"{engine}: c_w = 1: beta = {s['beta']:.5f} +- {s['beta_err']:.2g}, beta_wall = "
           f"{s['beta_wall']:.2e}, D_pp_perp / P_b = {s['D_pp_perp'] / s['P_b']:.2e}")
    if engine == "hard":
        assert s["beta_wall"] == 0.0 and s["D_pw"] == 0.0
    else:
        assert abs(s["beta_wall"]) < 1e-3
    assert abs(s["beta"]) < 3 * s["beta_err"] + 0.01, (s["beta"], s["beta_err"])


# ------------------------------------------------------------------------------------------
# soft energy conservation: c = c_w = c_b = 1, A = 0
# ------------------------------------------------------------------------------------------
def _initial_energy(out):
    """K + Phi of init.data (m = 1, g = 1)."""
    lines = open(out / "init.data").read().splitlines()
    ia, iv = lines.index("Atoms # sphere"), lines.index("Velocities")
    z = [float(l.split()[6]) for l in lines[ia + 2:iv] if l.strip()]
    v = [[float(x) for x in l.split()[1:4]] for l in lines[iv + 2:] if l.strip()]
    return sum(z) + 0.5 * sum(a * a + b * b + c * c for a, b, c in v)


@pytest.mark.parametrize("dtf", [0.01, 0.02, 0.05])
def test_soft_elastic_energy_drift_is_bounded(tmp_path, dtf):
    need(LMP)
    text = scene(c=1.0, cw=1.0, cb=1.0, A=0.0, T=2.0, eq=0.0, av=20.0, dtf=dtf)
    s, out = granvib(tmp_path, text, "soft")
    E0 = _initial_energy(out)
    series = np.loadtxt(out / "ledger.dat", comments="#")
    # columns: step, time, E_b, E_pw, E_pp_par, E_pp_perp, dPhi, dK_par, dK_perp, dU_el, ...
    dE = series[:, 6] + series[:, 7] + series[:, 8] + series[:, 9]
    drift = np.abs(dE).max() / E0
    final = abs(dE[-1]) / E0
    report(f"soft elastic, A = 0, N = 100, t_c = 1e-2, dt = {dtf} t_c, t = {series[-1, 1]:.4g}: "
           f"max |dE|/E0 = {drift:.2e}, final {final:.2e}, E_b/E0 = {series[-1, 2] / E0:.2e}")
    assert drift < 5e-3
    # it is the integrator, not a leak: the flows (all elastic) stay at the same level
    assert abs(series[-1, 2]) / E0 < 5e-3 and abs(series[-1, 3]) / E0 < 5e-3


# ------------------------------------------------------------------------------------------
# equilibrium: dilute elastic gas on a still elastic base (soft; hard in test_extremes_hard.cpp)
# ------------------------------------------------------------------------------------------
def test_soft_elastic_gas_equipartition_and_barometric(tmp_path):
    need(LMP)
    # N = 200 (microcanonical O(1/N) corrections small), R = 40 (packing < 0.01 at the base)
    text = scene(N=200, R=40.0, c=1.0, cw=1.0, cb=1.0, A=0.0, T=4.0, eq=100.0, av=1500.0,
                 si=0.2, dr=40.0, dz=0.5, zmax=30.0, tc=0.05, dtf=0.02, maps="true")
    s, out = granvib(tmp_path, text, "soft", timeout=1800)
    T = s["T"]
    Tm = (T["x"] + T["y"] + T["z"]) / 3
    p = profile(out)
    z, eta = p["z"], p["eta"]
    sel = (z > 1.0) & (z < 0.5 + 3 * Tm) & (eta > 0)
    # ln n + 8 eta: first-order excluded-volume correction of the hard-sphere gas
    slope = np.polyfit(z[sel], np.log(eta[sel]) + 8 * eta[sel], 1, w=np.sqrt(eta[sel]))[0]
    Tb = -1.0 / slope
    report(f"soft elastic gas N = 200, R = 40, t_c = 0.05: T_x = {T['x']:.4f}, T_y = {T['y']:.4f}, "
           f"T_z = {T['z']:.4f}, barometric T = {Tb:.4f} ({sel.sum()} bins), "
           f"wall {s['performance']['wall_seconds']:.0f} s")
    for a in "xyz":
        assert abs(T[a] / Tm - 1) < 0.03, T
    assert abs(Tb / Tm - 1) < 0.03, (Tb, Tm)


# ------------------------------------------------------------------------------------------
# strong driving: v_b = 15.7 (A = 0.348, nu = 11.3)
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("np_", [1, 2])
def test_soft_strong_driving_loses_no_atoms(tmp_path, np_):
    """Thrown high, atoms cross between the two ranks' sub-domains of the shrink-wrapped z."""
    need(LMP)
    if np_ > 1 and not mpirun():
        pytest.skip("no mpirun")
    text = scene(N=200, R=5.0, nu=11.3, eq=5.0, av=5.0, tc=3e-3, dtf=0.02)
    s, out = granvib(tmp_path, text, "soft", timeout=1800, sets=[f"soft.np={np_}"])
    log = open(out / "log.lammps").read()
    atoms = [int(t[2]) for t in thermo_rows(log)]
    report(f"soft v_b = 15.7, N = 200, t_c = 3e-3, {np_} rank(s): atoms {min(atoms)}..{max(atoms)} over "
           f"{len(atoms)} thermo lines, beta = {s['beta']:.4f} +- {s['beta_err']:.2g}, "
           f"P_b = {s['P_b']:.4g}, wall {s['performance']['wall_seconds']:.0f} s")
    assert atoms and min(atoms) == max(atoms) == 200
    assert "Lost atoms" not in log and "WARNING: Lost" not in log
    assert all(math.isfinite(s[k]) for k in ("P_b", "D_pp", "D_pw", "beta"))
    assert s["P_b"] > 0 and 0 < s["beta"] < 1


# ------------------------------------------------------------------------------------------
# dense and dissipative: N = 4200, v_b = 0.786 (A = 0.348, nu = 0.565), c = 0.8
# ------------------------------------------------------------------------------------------
DENSE = os.path.join(SCENES, "headline.toml")
DENSE_SETS = ["system.particles=4200", "base.frequency=0.565", "particle.restitution=0.8",
              "run.equilibrate=40.0", "run.average=5.0", "run.sample_interval=0.5"]


@pytest.mark.parametrize("tc", ["1e-4", "0"])
def test_hard_dense_dissipative_runs_or_stops_cleanly(tmp_path, tc):
    need(EDMD)
    import time
    t0 = time.time()
    p = run([EDMD, DENSE, "--quiet", "--out", str(tmp_path / "o"), "--set", f"hard.tc={tc}"]
            + sum((["--set", s] for s in DENSE_SETS), []), timeout=900)
    wall = time.time() - t0
    if p.returncode == 0:
        s = json.load(open(tmp_path / "o" / "summary.json"))
        report(f"hard dense N = 4200, v_b = 0.786, c = 0.8, tc = {tc}: ran t = 45 in {wall:.0f} s, "
               f"{s['performance']['events']:.3g} events, beta = {s['beta']:.4f}")
        assert math.isfinite(s["beta"])
    else:
        first = p.out.strip().splitlines()[0] if p.out.strip() else ""
        report(f"hard dense N = 4200, v_b = 0.786, c = 0.8, tc = {tc}: exit {p.returncode} "
               f"after {wall:.0f} s: {first[:200]}")
        assert p.returncode == 3, p.out
        assert "inelastic collapse" in p.out and "[hard] tc" in p.out and "particle" in p.out
    if tc != "0":
        assert p.returncode == 0, "the TC model must keep the dense bed running"


def test_soft_dense_dissipative_runs(tmp_path):
    need(LMP)
    s, out = granvib(tmp_path, "", "soft", timeout=1800, sets=[
        "system.particles=4200", "system.radius=14.5", "base.frequency=0.565",
        "particle.restitution=0.8", "run.equilibrate=40.0", "run.average=5.0",
        "run.sample_interval=0.5", "run.blocks=5", "soft.tc=1e-2", "soft.maps=false"])
    # t = 45: past the time the hard engine without the TC model collapses (t ~ 44)
    report(f"soft dense N = 4200, v_b = 0.786, c = 0.8, t_c = 1e-2: ran t = 45 in "
           f"{s['performance']['wall_seconds']:.0f} s, P_b = {s['P_b']:.4g}, beta = "
           f"{s['beta']:.4f}, residuals {s['balance']['par_residual']:.1e} "
           f"{s['balance']['perp_residual']:.1e}")
    assert all(math.isfinite(s[k]) for k in ("P_b", "D_pp", "D_pw"))
    assert abs(s["balance"]["par_residual"]) < 0.01 and abs(s["balance"]["perp_residual"]) < 0.01


# ------------------------------------------------------------------------------------------
# very stiff contacts: t_c = 1e-4 sqrt(d/g)
# ------------------------------------------------------------------------------------------
def test_soft_stiffest_contacts_stable_with_recommended_dt(tmp_path):
    need(LMP)
    # t_c = 1e-4 with the recommended dt of the shipped level (t_c / 100): 5e5 steps, the bed
    # falls onto the moving base (t = 0.5: base, wall and pair contacts all happen)
    s, out = granvib(tmp_path, scene(N=100, eq=0.1, av=0.4, si=0.05, tc=1e-4, dtf=0.01),
                     "soft", timeout=1800)
    log = open(out / "log.lammps").read()
    led = s["ledger_fix"]
    rows = thermo_rows(log)
    flows_par = abs(led["E_pp_par"]) + abs(led["E_b"]) + abs(led["delta_K_par"]) + abs(
        led["delta_Phi"])
    flows_perp = abs(led["E_pp_perp"]) + abs(led["E_pw"]) + abs(led["delta_K_perp"])
    rp, rq = led["par_residual"] / flows_par, led["perp_residual"] / flows_perp
    report(f"soft t_c = 1e-4, dt = t_c/100, N = 100, {s['counts']['steps_equilibrate'] + s['counts']['steps_average']} "
           f"steps: E_b = {led['E_b']:.4g}, E_pw = {led['E_pw']:.4g}, E_pp = "
           f"{led['E_pp_par'] + led['E_pp_perp']:.4g}, residuals / flows {rp:.1e} {rq:.1e}, "
           f"atoms {min(int(r[2]) for r in rows)}..{max(int(r[2]) for r in rows)}, wall "
           f"{s['performance']['wall_seconds']:.0f} s")
    bad = [l for l in log.splitlines()
           if l.startswith("WARNING") and "granvib" in l.lower() and "timestep" in l]
    assert not bad, bad    # no timestep warning at the recommended dt
    assert all(int(r[2]) == 100 for r in rows)
    assert led["E_b"] > 0 and led["E_pw"] < 0 and led["E_pp_par"] < 0    # every contact kind
    assert all(math.isfinite(v) for v in led.values())
    assert abs(rp) < 1e-6 and abs(rq) < 1e-6


STIFF = """include {pot}
units lj
atom_style sphere
boundary f f f
comm_modify vel yes
region box block -6 6 -6 6 -1 10 units box
create_box 1 box
create_atoms 1 single 0 0 2 units box
set group all diameter 1.0
set group all density 1.909859317102744
pair_style gran/hooke ${{gv_kn_pp}} 0.0 ${{gv_gamma_pp}} 0.0 0.0 0
pair_coeff * *
fix integ all nve/sphere
fix base all granvib/base 0.348 1.13 ${{gv_c_base}} ${{gv_kn_base}}
fix wall all granvib/wall 5.0 ${{gv_c_wall}} ${{gv_kn_wall}}
compute pow all granvib/power
timestep {dt}
run 0
"""


@pytest.mark.parametrize("div,expect", [(4, "error"), (10, "warning"), (100, "ok")])
def test_stiff_timestep_checks(tmp_path, div, expect):
    """t_c = 1e-4: dt above t_c/5 stops the run, above t_c/20 warns, t_c/100 is silent."""
    need(LMP)
    pot = os.path.join(POTENTIALS, "granvib_c0.91_cw0.68_cb0.88_tc1e-4.inc")
    dt = 1e-4 / div
    inp = tmp_path / "in.stiff"
    inp.write_text(STIFF.format(pot=pot, dt=dt))
    p = run([LMP, "-in", str(inp), "-log", "none", "-echo", "screen"], timeout=60,
            cwd=str(tmp_path))
    lines = [l for l in p.out.splitlines() if l.startswith(("ERROR", "WARNING: Fix granvib",
                                                            "WARNING: Compute granvib"))]
    report(f"t_c = 1e-4, dt = t_c/{div}: exit {p.returncode}; " + " | ".join(lines)[:300])
    if expect == "error":
        assert p.returncode != 0
        assert f"timestep {dt:g} exceeds t_c/5 = 2" in lines[0], lines    # 2e-05 (+ round-off)
    elif expect == "warning":
        assert p.returncode == 0
        assert any(f"timestep {dt:g} exceeds t_c/20 = 5" in l for l in lines), lines
    else:
        assert p.returncode == 0 and not lines, lines
