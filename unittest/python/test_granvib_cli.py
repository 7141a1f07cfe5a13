"""granvib show / compare / plot / sweep / tradeoff on fake run folders and a fake engine, and a
tiny end-to-end hard run when granvib-edmd is built."""
import json
import math
import os
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest

from granvib import cli, compare, hard, plot, tradeoff
from granvib import results as res
from granvib import scene as sc
from granvib import sweep

FAKE_ENGINE = textwrap.dedent('''\
    #!/usr/bin/python3
    # fake granvib-edmd: beta from the scene; counts its invocations; fails for particles = 13
    import json, os, sys, tomllib
    scene, out = sys.argv[1], sys.argv[sys.argv.index("--out") + 1]
    with open(os.environ["FAKE_COUNTER"], "a") as f:
        f.write(out + ("+resume" if "--resume" in sys.argv else "") + "\\n")
    s = tomllib.load(open(scene, "rb"))
    N = s.get("system", {}).get("particles", 2100)
    if N == 13:
        sys.exit(3)
    if "--resume" in sys.argv and open(os.path.join(out, "checkpoint.bin"), "rb").read() == b"v1":
        print(out + "/checkpoint.bin: checkpoint version 1 not supported (expected 3)")
        sys.exit(1)
    nu = s.get("base", {}).get("frequency", 1.13)
    beta = 0.3 * 700 / N * (1 + 0.1 * nu)
    json.dump({"engine": "hard", "scene": s, "time": 10.0, "P_b": 1.0, "D_pp": beta - 1,
               "D_pp_par": -1.0, "D_pp_perp": beta, "D_pw": -beta, "beta": beta,
               "beta_err": 0.01, "beta_wall": beta, "balance": {"par_residual": 0.0,
               "perp_residual": 0.0}, "T": {"x": 1.0, "y": 1.0, "z": 2.0},
               "counts": {"pp": 5}, "performance": {"wall_seconds": 0.01}},
              open(os.path.join(out, "summary.json"), "w"))
    with open(os.path.join(out, "profiles_z.csv"), "w") as f:
        f.write("# fake\\nz,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp\\n")
        for z in (0.25, 0.75, 1.25, 1.75):
            f.write(f"{z},0.1,1,1,2,{-beta * z},{beta * (1 - z)}\\n")
''')


@pytest.fixture
def fake_engine(tmp_path, monkeypatch):
    exe = tmp_path / "fake-edmd"
    exe.write_text(FAKE_ENGINE)
    exe.chmod(0o755)
    counter = tmp_path / "calls.txt"
    counter.write_text("")
    monkeypatch.setenv("GRANVIB_EDMD", str(exe))
    monkeypatch.setenv("FAKE_COUNTER", str(counter))
    return counter


def fake_run(d: Path, engine="hard", beta=0.2, err=0.01, shift=0.0):
    d.mkdir(parents=True)
    s = {"engine": engine, "scene": sc.validate({}), "time": 100.0, "P_b": 50.0,
         "D_pp": -40.0, "D_pp_par": -50.0 * (1 - beta) / (1 - beta) * 1.0,
         "D_pp_perp": 50.0 * beta, "D_pw": -50.0 * beta, "delta_Phi": 0.1,
         "delta_K_par": 0.2, "delta_K_perp": 0.3, "beta": beta, "beta_err": err,
         "beta_wall": beta, "balance": {"par_residual": 1e-15, "perp_residual": -1e-15},
         "base_force_mean": 2100.0, "T": {"x": 1.5, "y": 1.5, "z": 2.2},
         "counts": {"pp": 1000, "wall": 100, "base": 50},
         "performance": {"wall_seconds": 12.5, "events": 5000}}
    (d / "summary.json").write_text(json.dumps(s))
    z = np.arange(0.125, 10, 0.25)
    cols = {"z": z, "eta": np.exp(-z), "T_x": 1 + 0 * z, "T_y": 1 + 0 * z, "T_z": 2 + 0 * z,
            "D_pp_par": -np.exp(-z) * (1 + shift), "D_pp_perp": np.exp(-z) * (1 - z / 3),
            "D_pp_par_err": 0.01 + 0 * z, "D_pp_perp_err": 0.01 + 0 * z}
    res.write_profile(d / "profiles_z.csv", cols, ["fake"])
    r, zz = np.meshgrid(np.arange(0.25, 14.5, 0.5), z)
    rz = {"r": r.ravel(), "z": zz.ravel(), "eta": np.exp(-zz.ravel()), "T_x": 1 + 0 * r.ravel(),
          "T_y": 1 + 0 * r.ravel(), "T_z": 2 + 0 * r.ravel(),
          "D_pp_par": -np.exp(-zz.ravel()), "D_pp_perp": np.exp(-zz.ravel()) * (1 - zz.ravel() / 3)}
    res.write_profile(d / "profiles_rz.csv", rz, ["fake"])
    return d


def test_show_prints_ledger_beta_counts_and_wall_time(tmp_path):
    d = fake_run(tmp_path / "a")
    text = cli.show_text(d)
    for needle in ("P_b", "D_pp_par", "D_pp_perp", "D_pw", "balance residuals",
                   "beta      = -D_pp_perp / D_pp_par = 0.2000 +- 0.0100", "beta_wall",
                   "counts: pp 1000", "wall_seconds 12.5", "N = 2100", "mean base force"):
        assert needle in text, (needle, text)


def test_show_cli_exit_codes(tmp_path, capsys):
    d = fake_run(tmp_path / "a")
    assert cli.main(["show", str(d)]) == 0
    assert "beta" in capsys.readouterr().out
    assert cli.main(["show", str(tmp_path / "missing")]) == 1


def test_compare_two_runs(tmp_path):
    a = fake_run(tmp_path / "hardrun", beta=0.2, err=0.01)
    b = fake_run(tmp_path / "softrun", engine="soft", beta=0.21, err=0.01, shift=0.05)
    text = compare.compare([a, b], out=tmp_path / "cmp")
    assert "hardrun" in text and "softrun" in text
    assert "beta +0.0100 (+5.00 %, +0.71 sigma)" in text
    assert "D_pp_par(z)" in text and "chi2/bin" in text
    assert (tmp_path / "cmp" / "compare_profiles.png").stat().st_size > 1000
    d = compare.profile_diff(res.read_profile(a / "profiles_z.csv"),
                             res.read_profile(b / "profiles_z.csv"), "D_pp_par")
    assert d["rms_rel"] == pytest.approx(0.05 * np.sqrt(np.mean(np.exp(-2 * np.arange(0.125, 10, 0.25))))
                                         / np.exp(-0.125), rel=1e-3)


def test_plot_run_makes_maps_and_profiles(tmp_path):
    d = fake_run(tmp_path / "a")
    files = plot.plot_run(d)
    assert {f.name for f in files} == {"maps_rz.png", "profiles_z.png"}
    assert all(f.stat().st_size > 1000 for f in files)


def write_sweep(tmp_path, vary, mode="cartesian", extra=""):
    scene = tmp_path / "scene.toml"
    scene.write_text("[system]\nparticles = 100\nradius = 3.0\n")
    sw = tmp_path / "sw.toml"
    sw.write_text(f'[sweep]\nname = "t"\nscene = "scene.toml"\nmode = "{mode}"\n'
                  f'out = "{tmp_path / "out"}"\n[set]\n"run.average" = 5.0\n[vary]\n{vary}\n'
                  + extra)
    return sw


def test_sweep_expansion_cartesian_and_zip(tmp_path):
    sw = sweep.load(write_sweep(tmp_path, '"system.particles" = [700, 1400]\n'
                                          '"base.frequency" = [0.5, 1.0, 2.0]'))
    pts = sweep.points(sw)
    assert len(pts) == 6
    assert pts[0]["values"] == {"system.particles": 700, "base.frequency": 0.5}
    assert pts[0]["sets"] == ["run.average=5.0", "system.particles=700", "base.frequency=0.5"]
    assert len({p["name"] for p in pts}) == 6
    sw = sweep.load(write_sweep(tmp_path, '"system.particles" = [700, 1400]\n'
                                          '"base.frequency" = [0.5, 1.0]', mode="zip"))
    assert [p["values"]["base.frequency"] for p in sweep.points(sw)] == [0.5, 1.0]
    with pytest.raises(sweep.SweepError, match="equal length"):
        sweep.load(write_sweep(tmp_path, '"system.particles" = [700, 1400]\n'
                                         '"base.frequency" = [0.5]', mode="zip"))


def test_sweep_nested_vary_and_errors(tmp_path):
    sw = sweep.load(write_sweep(tmp_path, '[vary.wall]\nrestitution = [0.5, 1.0]'))
    assert list(sw["vary"]) == ["wall.restitution"]
    sw = sweep.load(write_sweep(tmp_path, '"system.particle" = [1]'))
    with pytest.raises(sweep.SweepError, match="system.particle"):
        sweep.validate_points(sw, sweep.points(sw))
    bad = tmp_path / "bad.toml"
    bad.write_text('[sweep]\nscene = "x.toml"\nengin = "hard"\n')
    with pytest.raises(sweep.SweepError, match="sweep.engin"):
        sweep.load(bad)


def test_sweep_runs_points_resumes_and_writes_workflow(tmp_path, fake_engine):
    swf = write_sweep(tmp_path, '"system.particles" = [700, 1400]\n"base.frequency" = [1.0, 2.0]',
                      extra='[figure]\nkind = "beta"\nx = "v_b"\nseries = "system.particles"\n'
                            'file = "fig/b.png"\ndata = "data/b.csv"\n')
    out = tmp_path / "out"
    # a stale partial folder from an interrupted earlier run is removed and the point rerun
    (out / "p000_particles-700_frequency-1.0.partial").mkdir(parents=True)
    assert cli.main(["sweep", str(swf), "--quiet", "--jobs", "2"]) == 0
    calls = fake_engine.read_text().split()
    assert len(calls) == 4 and all(c.endswith(".partial") for c in calls)
    assert not list(out.glob("*.partial"))
    rows = list(open(out / "data.csv"))
    assert len([r for r in rows if not r.startswith("#")]) == 5
    assert (tmp_path / "fig" / "b.png").exists() and (tmp_path / "data" / "b.csv").exists()
    # resumable: nothing runs again
    assert cli.main(["sweep", str(swf), "--quiet"]) == 0
    assert len(fake_engine.read_text().split()) == 4
    # one point removed: only it runs again
    import shutil
    shutil.rmtree(out / "p003_particles-1400_frequency-2.0")
    assert cli.main(["sweep", str(swf), "--quiet"]) == 0
    assert len(fake_engine.read_text().split()) == 5
    # workflow files for other runners
    assert "rule point" in (out / "Snakefile").read_text()
    assert len((out / "commands.txt").read_text().splitlines()) == 4
    assert (out / "points.tsv").read_text().count("system.particles=") == 4
    compile((out / "Snakefile").read_text().split("rule all")[0], "Snakefile", "exec")


def test_sweep_failed_point_leaves_no_result(tmp_path, fake_engine):
    swf = write_sweep(tmp_path, '"system.particles" = [13, 700]')
    assert cli.main(["sweep", str(swf), "--quiet", "--jobs", "1"]) == 1
    out = tmp_path / "out"
    assert not (out / "p000_particles-13").exists()
    assert (out / "p001_particles-700" / "summary.json").exists()
    assert (out / "p000_particles-13.log").exists()


def test_sweep_dry_run_and_vary_override(tmp_path, fake_engine, capsys):
    swf = write_sweep(tmp_path, '"system.particles" = [700, 1400, 2100]')
    assert cli.main(["sweep", str(swf), "--dry-run", "--vary", "system.particles=50,60"]) == 0
    out = capsys.readouterr().out
    assert "particles-50" in out and "particles-60" in out and "2100" not in out
    assert fake_engine.read_text() == ""


def test_paper_sweep_files_are_valid():
    from granvib import repo_root
    files = sorted((repo_root() / "examples" / "paper").glob("*.toml"))
    assert len(files) >= 8
    for f in files:
        sw = sweep.load(f)
        pts = sweep.points(sw)
        sweep.validate_points(sw, pts)
        assert sw["figure"].get("kind") in ("beta", "profiles", "maps"), f


def test_tradeoff_analysis_on_fake_runs(tmp_path):
    h = fake_run(tmp_path / "hard", beta=0.2, err=0.002)
    levels = []
    for tc, b in ((0.04, 0.24), (0.02, 0.22), (0.01, 0.21)):
        d = fake_run(tmp_path / f"soft-{tc}", engine="soft", beta=b, err=0.002)
        s = json.loads((d / "summary.json").read_text())
        s["soft"] = {"tc": tc, "dt": tc / 50}
        s["performance"] = {"wall_seconds": 1.0 / tc, "steps": int(1000 / tc)}
        (d / "summary.json").write_text(json.dumps(s))
        levels.append(({"name": f"soft-{tc}", "tc": tc}, d))
    a = tradeoff.analyse(h, levels, target=0.06)
    assert a["fit"]["beta_inf"] == pytest.approx(0.2, abs=0.005)
    assert a["fit"]["slope"] == pytest.approx(1.0, rel=0.1)
    assert a["answer"]["cheapest_measured"]["level"] == "soft-0.01"
    assert a["answer"]["fit_tc_max"] == pytest.approx(0.012, rel=0.15)
    text = tradeoff.table(a)
    assert "| soft-0.04 |" in text and "beta_inf" in text
    assert tradeoff.figure(a, tmp_path / "t.png").stat().st_size > 1000


edmd = hard.binary()


@pytest.mark.skipif(not edmd.exists(), reason=f"{edmd} not built (tools/build.sh; CI builds it)")
def test_tiny_hard_run_end_to_end(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text("[system]\nparticles = 50\nradius = 3.0\n[run]\nequilibrate = 1.0\n"
                 "average = 2.0\n[hard]\ntc = 1e-4\n[soft]\ntc = 0.01\n")
    out = tmp_path / "hard"
    r = subprocess.run([sys.executable, "-m", "granvib", "run", str(p), "--engine", "hard",
                        "--set", "system.particles=60", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr + r.stdout
    s = res.read_summary(out)
    assert s["engine"] == "hard"
    assert math.isfinite(s["beta"])
    scene = tomllib.loads((out / "scene.toml").read_text())
    assert scene["system"]["particles"] == 60 and "soft" not in scene
    assert (out / "profiles_z.csv").exists()
    text = cli.show_text(out)
    assert "beta" in text


def test_run_reports_scene_errors(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[system]\nparticles = -1\n")
    assert cli.main(["run", str(p), "--engine", "hard", "--out", str(tmp_path / "o")]) == 2
    assert "system.particles" in capsys.readouterr().err


def test_missing_binary_is_a_clear_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("GRANVIB_EDMD", str(tmp_path / "nope"))
    p = tmp_path / "s.toml"
    p.write_text("")
    assert cli.main(["run", str(p), "--engine", "hard", "--out", str(tmp_path / "o")]) == 1
    assert "not built" in capsys.readouterr().err


def test_merge_runs_gives_errors_from_the_spread(tmp_path):
    a = fake_run(tmp_path / "s1", beta=0.2, shift=0.0)
    b = fake_run(tmp_path / "s2", beta=0.3, shift=0.1)
    assert cli.main(["merge", str(a), str(b), "--out", str(tmp_path / "m")]) == 0
    m = res.read_summary(tmp_path / "m")
    assert m["D_pp_perp"] == pytest.approx(12.5)
    assert m["beta"] == pytest.approx(12.5 / 50.0)
    assert m["beta_err"] == pytest.approx(0.05)
    z = res.read_profile(tmp_path / "m" / "profiles_z.csv")
    assert z["D_pp_par_err"][0] == pytest.approx(0.05 * np.exp(-0.125), rel=1e-6)


def test_smoothing_removes_a_half_diameter_shift(tmp_path):
    z = np.arange(0.125, 10, 0.25)
    sharp = {"z": z, "D_pp_par": np.where(np.abs(z - 3) < 0.2, -1.0, 0.0)}
    # the same energy spread to +- 0.5 around the contact point
    spread = {"z": z, "D_pp_par": np.where(np.abs(np.abs(z - 3) - 0.5) < 0.2, -0.5, 0.0)}
    raw = compare.profile_diff(sharp, spread, "D_pp_par")
    sm = compare.profile_diff(sharp, spread, "D_pp_par", smooth=1.5)
    assert sm["max_abs"] < 0.3 * raw["max_abs"]


def test_sweep_with_seeds_merges_runs(tmp_path, fake_engine):
    swf = write_sweep(tmp_path, '"system.particles" = [700, 1400]')
    swf.write_text(swf.read_text().replace('mode = "cartesian"', 'mode = "cartesian"\nseeds = 3'))
    assert cli.main(["sweep", str(swf), "--quiet", "--jobs", "2"]) == 0
    out = tmp_path / "out"
    assert len(fake_engine.read_text().split()) == 6
    assert (out / "p000_particles-700__s1" / "summary.json").exists()
    m = res.read_summary(out / "p000_particles-700")
    assert len(m["merged_from"]) == 3 and m["beta"] == pytest.approx(0.3 * 1.113)
    assert "D_pp_par_err" in res.read_profile(out / "p000_particles-700" / "profiles_z.csv")
    assert cli.main(["sweep", str(swf), "--quiet"]) == 0
    assert len(fake_engine.read_text().split()) == 6


def test_launcher_script_runs_with_debian_python():
    from granvib import repo_root
    r = subprocess.run([str(repo_root() / "tools" / "granvib"), "keys"], capture_output=True,
                       text=True, env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert r.returncode == 0, r.stderr
    assert "[soft]" in r.stdout and "particles" in r.stdout


def test_compare_zmin_and_slab_integrals(tmp_path):
    a = fake_run(tmp_path / "a", beta=0.2)
    b = fake_run(tmp_path / "b", beta=0.2, shift=0.1)
    text = compare.compare([a, b], plots=False, smooth=1.0, zmin=2.0)
    assert "bins with z >= 2" in text and "Int D_pp_par(z) dz over z < 2" in text
    assert "(-10.0 %)" in text.replace("+-", "")


def interrupted_point(tmp_path, fake_engine, checkpoint: bytes) -> list[str]:
    """A one-point sweep whose point was interrupted with `checkpoint`; run it, return the calls."""
    swf = write_sweep(tmp_path, '"system.particles" = [700]')
    part = tmp_path / "out" / "p000_particles-700.partial"
    part.mkdir(parents=True)
    (part / "checkpoint.bin").write_bytes(checkpoint)
    (part / "scene.toml").write_text("[system]\nparticles = 700\n")
    assert cli.main(["sweep", str(swf), "--quiet"]) == 0
    assert (tmp_path / "out" / "p000_particles-700" / "summary.json").exists()
    return fake_engine.read_text().split()


def test_sweep_resumes_an_interrupted_hard_point_from_its_checkpoint(tmp_path, fake_engine):
    calls = interrupted_point(tmp_path, fake_engine, b"x")
    assert len(calls) == 1 and calls[0].endswith("+resume")


def test_sweep_restarts_a_point_whose_checkpoint_is_from_another_engine_version(tmp_path,
                                                                                fake_engine):
    calls = interrupted_point(tmp_path, fake_engine, b"v1")
    assert len(calls) == 2 and calls[0].endswith("+resume") and not calls[1].endswith("+resume")
    assert "restarting the point" in (tmp_path / "out" / "p000_particles-700.log").read_text()
