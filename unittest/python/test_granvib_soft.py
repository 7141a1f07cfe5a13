"""Soft engine: contact parameters, initial condition, LAMMPS input generation, output parsing,
and (when lmp_granvib is built) a tiny end-to-end run through `granvib run`."""
import math
import subprocess
import sys

import numpy as np
import pytest

from granvib import results as res
from granvib import scene as sc
from granvib import contract, hard, soft, soft_input

SMALL = """
[system]
particles = 40
radius = 3.0
[run]
equilibrate = 0.1
average = 0.2
sample_interval = 0.02
blocks = 4
[soft]
tc = 0.02
"""


@pytest.fixture
def scene(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return sc.load(p)


def test_spring_dashpot_gives_restitution_and_contact_time():
    for c in (0.5, 0.68, 0.88, 0.91, 1.0):
        tc = 1e-3
        kn, g = soft.spring_dashpot(c, tc, 0.5)
        w = math.sqrt(kn / 0.5 - g * g / 4)
        assert math.isclose(math.pi / w, tc, rel_tol=1e-12)
        assert math.isclose(math.exp(-g / 2 * tc), c, rel_tol=1e-12)
    with pytest.raises(soft.SoftError, match="c = 0"):
        soft.spring_dashpot(0.0, 1e-3, 1.0)


def test_spring_dashpot_matches_a_direct_integration():
    c, tc, m = 0.8, 1e-2, 0.5
    kn, g = soft.spring_dashpot(c, tc, m)
    x, v, dt, t = 0.0, -1.0, tc / 20000, 0.0   # x = overlap coordinate, approach at v = -1
    while True:
        a = (-kn * x - m * g * v) / m
        v += a * dt
        x += v * dt
        t += dt
        if x >= 0:
            break
    assert abs(v - c) < 2e-3
    assert abs(t - tc) < 2e-3 * tc


def test_initial_state_is_the_hard_engines(scene, tmp_path):
    """init.data comes from granvib-edmd --initial-data for the scene's seed: a data file with a
    box the soft engine resets (cylinder: +-(R + 1); the positions are kept bit for bit)."""
    if not hard.binary().exists():
        pytest.skip(f"{hard.binary()} not built")
    out = tmp_path / "run"
    p = soft.prepare(scene, out)
    text = (out / "init.data").read_text()
    box, zlo, zhi = soft_input.read_data_box(out / "init.data")
    R = scene["system"]["radius"]
    assert box["x"] == (-R - 1.0, R + 1.0) and box["y"] == (-R - 1.0, R + 1.0)
    assert "Velocities" in text and "read_data       init.data" in (out / "in.granvib").read_text()
    again = tmp_path / "again"
    soft.prepare(scene, again)
    # (the same state; the title line names the scene file each run was written from)
    assert (again / "init.data").read_text().split("\n", 1)[1] == text.split("\n", 1)[1]
    assert p["navg"] > 0


def lines(text):
    return [" ".join(ln.split("#")[0].split()) for ln in text.splitlines() if ln.split("#")[0].strip()]


def test_input_has_the_model_and_ledger_after_equilibration(scene):
    p = soft.plan(scene)
    text = soft.input_script(scene, p)
    L = lines(text)
    cmds = [ln.split()[0] for ln in L]
    assert any(ln.startswith("pair_style gran/hooke") for ln in L)
    pair = next(ln for ln in L if ln.startswith("pair_style")).split()
    assert pair[3] == "0.0" and pair[5] == "0.0" and pair[6] == "0.0"   # kt, gamma_t, xmu
    assert any(ln.split()[:4] == ["fix", "integrate", "all", "nve"] for ln in L)
    assert not any("nve/sphere" in ln for ln in L)          # smooth: no rotation
    assert not any("history" in ln for ln in L)
    assert any("granvib/base" in ln and "waveform sawtooth" in ln for ln in L)
    assert any("granvib/wall 3.0 0.68" in ln for ln in L)
    assert any(ln.startswith("fix grav all gravity 1.0 vector 0 0 -1") or
               ln.split()[:4] == ["fix", "grav", "all", "gravity"] for ln in L)
    first_run = cmds.index("run")
    ledger = next(i for i, ln in enumerate(L) if "granvib/ledger" in ln)
    assert ledger > first_run
    assert "base base wall wall power power" in L[ledger]
    assert cmds.count("run") == 2
    assert f"run {p['navg']}" in " ".join(L[-1].split())
    assert any(ln.split()[:3] == ["neighbor", "0.3", "bin"] for ln in L)
    assert any("chunk/atom bin/cylinder" in ln for ln in L)
    assert sum("ave/chunk" in ln for ln in L) == 2
    # timestep = dt_fraction * t_c, shortened by at most 1 % to fit a base period
    ts = float(next(ln for ln in L if ln.startswith("timestep")).split()[1])
    assert ts == p["dt"] and 0.99 * 0.02 * 0.02 <= ts <= 0.02 * 0.02


def test_no_chunks_when_maps_are_off_and_skin_follows_scene(scene):
    scene["soft"]["maps"] = False
    scene["soft"]["skin"] = 0.45
    L = lines(soft.input_script(scene, soft.plan(scene)))
    assert not any("chunk" in ln for ln in L)
    assert any(ln.split()[:3] == ["neighbor", "0.45", "bin"] for ln in L)


def test_plan_aligns_blocks(scene):
    p = soft.plan(scene)
    assert p["navg"] == p["blocks"] * p["nfreq"]
    assert p["nfreq"] % p["sample_every"] == 0 and p["nfreq"] % p["power_every"] == 0
    assert p["neq"] % p["nfreq"] == 0
    assert abs(p["navg"] * p["dt"] - scene["run"]["average"]) <= p["nfreq"] * p["dt"]


@pytest.mark.parametrize("eq, avg, nu, blocks, si", [
    (100.0, 400.0, 1.13, 10, 0.1), (30.0, 40.0, 1.13, 10, 0.1), (0.0, 5.0, 1.13, 10, 0.1),
    (2.0, 3.0, 11.3, 4, 0.1), (10.0, 50.0, 0.565, 10, 2.5), (1.0, 0.5, 1.13, 10, 0.1)])
def test_window_and_blocks_are_whole_base_periods(scene, eq, avg, nu, blocks, si):
    # the energy flows are phase-locked to the base: every block holds whole periods
    scene["run"].update(equilibrate=eq, average=avg, blocks=blocks, sample_interval=si)
    scene["base"]["frequency"] = nu
    w = sc.averaging_window(scene)
    kb, T = w["periods_per_block"], 1.0 / nu
    assert kb >= 1 and 1 <= w["blocks"] <= blocks
    assert w["block"] == pytest.approx(kb * T, rel=1e-12)
    assert w["start"] >= eq - 1e-9 and w["start"] - eq < w["block"] + 1e-9
    assert w["end"] - w["start"] == pytest.approx(w["blocks"] * w["block"], rel=1e-12)
    assert abs((w["end"] - w["start"]) - avg) <= 0.5 * max(avg, w["blocks"] * T) + T
    p = soft.plan(scene)
    P = p["period_steps"]
    assert P * p["dt"] == pytest.approx(T, rel=1e-12)
    assert p["dt"] <= p["dt_requested"] * (1 + 1e-12)
    assert p["nfreq"] == kb * P and p["neq"] * p["dt"] == pytest.approx(w["start"], rel=1e-12)
    assert p["nfreq"] % p["sample_every"] == 0 and p["nfreq"] % p["power_every"] == 0
    assert p["navg"] * p["dt"] == pytest.approx(w["end"] - w["start"], rel=1e-12)


def test_headline_window():
    # 100 + 400 at nu = 1.13: 10 blocks of 45 periods from the 3rd block boundary
    w = sc.averaging_window(sc.validate({}) | {"run": sc.validate({})["run"] | {
        "equilibrate": 100.0, "average": 400.0}})
    assert w["periods_per_block"] == 45 and w["blocks"] == 10 and w["start_blocks"] == 3
    assert w["start"] == pytest.approx(3 * 45 / 1.13) and w["end"] == pytest.approx(13 * 45 / 1.13)


def test_level_from_potentials(scene):
    levels = soft.shipped_levels(scene)
    if not levels:
        pytest.skip("potentials/ has no file for c = 0.91, c_w = 0.68, c_b = 0.88")
    scene["soft"]["level"] = levels[0]
    cp = soft.contact_parameters(scene)
    v = soft.read_potential(soft.level_file(scene, levels[0]))
    assert cp["kn_pp"] == v["kn_pp"] and cp["tc"] == v["tc"]
    kn, g = soft.spring_dashpot(0.91, v["tc"], 0.5)
    assert math.isclose(kn, v["kn_pp"], rel_tol=1e-9) and math.isclose(g, v["gamma_pp"],
                                                                       rel_tol=1e-9)
    scene["soft"]["level"] = "softest"
    with pytest.raises(soft.SoftError, match="level"):
        soft.contact_parameters(scene)


def test_separate_wall_and_base_contact_times(scene):
    """[soft] tc_wall / tc_base: the wall's and the base's kn from their own contact times (the
    same exact relation), the pairs' unchanged, dt from the shortest contact."""
    scene["soft"]["tc"] = 3e-3
    same = soft.contact_parameters(scene)
    assert same["tc_wall"] == same["tc_base"] == 3e-3
    scene["soft"]["tc_wall"] = 3e-2
    cp = soft.contact_parameters(scene)
    assert cp["kn_pp"] == same["kn_pp"] and cp["kn_base"] == same["kn_base"]
    assert cp["kn_wall"] == soft.spring_dashpot(0.68, 3e-2, 1.0)[0]
    assert cp["kn_wall"] < same["kn_wall"] / 50    # 10x slower: ~100x softer
    assert cp["dt"] == same["dt"]
    scene["soft"]["tc_base"] = 1e-3                # shorter than the pairs': dt follows it
    cp = soft.contact_parameters(scene)
    assert cp["tc_base"] == 1e-3 and cp["dt"] == pytest.approx(scene["soft"]["dt_fraction"] * 1e-3)
    assert cp["kn_base"] == soft.spring_dashpot(0.88, 1e-3, 1.0)[0]
    assert "contact times: pairs 0.003, wall 0.03, base 0.001" in soft.input_script(
        scene, soft.plan(scene))


def fake_outputs(scene, out, p):
    """ledger.dat and map files as LAMMPS would write them, with known contents: the ledger's
    vector by name (its enum), the mean m v_a^2 per atom and the total z momentum."""
    bb = contract.bins(scene)
    names = contract.ledger_columns()
    N, g = scene["system"]["particles"], scene["system"]["gravity"]
    rows = []
    steps = range(p["neq"], p["neq"] + p["navg"] + 1, p["sample_every"])
    for st in steps:
        t = (st - p["neq"]) * p["dt"]
        v = dict.fromkeys(names, 0.0)
        v.update(time=t, E_b=10 * t, E_pw=-3 * t, E_pp_par=-8 * t, E_pp_perp=3 * t,
                 delta_Phi=0.1, delta_K_par=0.2, delta_K_perp=0.3, par_residual=1e-12,
                 perp_residual=-1e-12, beta=0.375, beta_wall=0.3)
        pz = 0.5 * N * g * t          # mean base force 1.5 N g
        rows.append(" ".join(str(x) for x in [st] + [v[n] for n in names] + [1.0, 1.1, 2.0, pz]))
    (out / "ledger.dat").write_text("# Time-averaged data\n# TimeStep ...\n" + "\n".join(rows)
                                    + "\n")
    nchunk = bb["nr"] * bb["nz"]
    for name, vals in (("map_T.dat", (1.0, 1.0, 2.0)), ("map_P.dat", (-0.01, 0.005))):
        txt = ["# Chunk-averaged data", "# Timestep Number-of-chunks Total-count",
               "# Chunk Coord1 Coord2 Ncount " + " ".join(f"v{i}" for i in range(len(vals)))]
        for k in range(p["blocks"]):
            txt.append(f"{p['neq'] + (k + 1) * p['nfreq']} {nchunk} 40")
            for ir in range(bb["nr"]):
                for iz in range(bb["nz"]):
                    cid = ir * bb["nz"] + iz + 1
                    cnt = 0.5 if iz < 4 else 0.0
                    v = vals if cnt else (0.0,) * len(vals)
                    rc = (ir + 0.5) * bb["dr"]     # LAMMPS: full-width bins to nr dr
                    txt.append(f"  {cid} {rc} {bb['z_centres'][iz]} {cnt} "
                               + " ".join(str(x) for x in v))
        (out / name).write_text("\n".join(txt) + "\n")


def test_collect_writes_the_output_contract(scene, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    scene["base"]["frequency"] = 20.0    # 4 blocks of one base period in average = 0.2
    scene["bins"].update(dr=0.7, dz=0.45, zmax=8.0)   # bins that do not divide R or zmax
    p = soft.plan(scene)
    assert p["blocks"] == 4
    fake_outputs(scene, out, p)
    s = soft.collect(scene, out, p, wall=1.5, np_=1)
    assert contract.check_run(out) == []
    assert s["engine"] == "soft" and s["contract"] == contract.version()
    assert math.isclose(s["beta"], 3 / 8) and math.isclose(s["beta_wall"], 0.3)
    assert math.isclose(s["P_b"], 10.0) and math.isclose(s["D_pp"], -5.0)
    assert s["beta_err"] == pytest.approx(0.0, abs=1e-12)
    assert s["base_force_mean"] == pytest.approx(1.5 * 40) and s["base_force_expected"] == 40
    assert s["steady"]["verdict"] == "unsteady" and s["steady"]["force_gap"] == pytest.approx(0.5)
    # the balance relative to the sum of the channel's terms
    assert s["balance"]["par_residual"] == pytest.approx(1e-12 / (8 * s["time"] + 10 * s["time"]
                                                                   + 0.2 + 0.1))
    assert s["performance"]["wall_seconds"] == 1.5 and s["performance"]["steps"] > 0
    assert s["T"]["z"] == pytest.approx(2.0) and s["T_err"]["z"] == pytest.approx(0.0)
    z = res.read_profile(out / "profiles_z.csv")
    rz = res.read_profile(out / "profiles_rz.csv")
    bb = contract.bins(scene)
    assert bb["nr"] == 5 and bb["r_centres"][-1] == pytest.approx(2.9)   # 2.8 .. R = 3
    # reduced profile: sum over annuli of the chunk power / dz
    assert z["D_pp_par"][0] == pytest.approx(-0.01 * bb["nr"] / bb["dz"])
    # the map integrates back to the reduced profile, with the truncated last annulus
    vol = np.repeat(bb["volume"], bb["nz"])
    assert np.nansum(rz["D_pp_perp"] * vol) == pytest.approx(np.nansum(z["D_pp_perp"]) * bb["dz"])
    assert np.nansum(rz["eta"] * vol) == pytest.approx(np.nansum(z["eta"]) * bb["slab"])
    assert np.nanmax(z["T_z"]) == pytest.approx(2.0)
    assert res.read_summary(out)["beta"] == s["beta"]


lmp = soft.lmp_binary()


@pytest.mark.skipif(not lmp.exists(), reason=f"{lmp} not built (tools/build.sh; CI builds it)")
def test_tiny_soft_run_end_to_end(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(SMALL)
    out = tmp_path / "soft"
    r = subprocess.run([sys.executable, "-m", "granvib", "run", str(p), "--engine", "soft",
                        "--out", str(out), "--quiet"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr + r.stdout
    s = res.read_summary(out)
    assert s["engine"] == "soft"
    assert s["performance"]["steps"] > 100
    assert math.isfinite(s["P_b"])
    assert abs(s["balance"]["par_residual"]) < 1e-6 and abs(s["balance"]["perp_residual"]) < 1e-6
    assert (out / "in.granvib").exists() and (out / "profiles_z.csv").exists()
    show = subprocess.run([sys.executable, "-m", "granvib", "show", str(out)],
                          capture_output=True, text=True)
    assert "beta" in show.stdout and show.returncode == 0


def test_without_maps_the_summary_alone_follows_the_contract(scene, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    scene["base"]["frequency"] = 20.0
    scene["soft"]["maps"] = False
    p = soft.plan(scene)
    fake_outputs(scene, out, p)
    for f in ("map_T.dat", "map_P.dat"):
        (out / f).unlink()
    soft.collect(scene, out, p, wall=1.0, np_=1)
    assert not (out / "profiles_rz.csv").exists()
    assert contract.check_run(out) == []
    # with maps on, missing profiles are a departure
    s = res.read_summary(out)
    s["scene"]["soft"]["maps"] = True
    res.write_json_atomic(out / "summary.json", s)
    assert "profiles_rz.csv: missing" in contract.check_run(out)
