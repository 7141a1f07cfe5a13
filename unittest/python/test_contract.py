"""The output contract (python/granvib/output_contract.toml): its rules (bins, the block_ratio
estimator, the steadiness verdict, the ledger's columns), and one scene run by both engines whose
run folders follow it and agree in every key, column and bin; planted divergences are found."""
import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

from granvib import contract, hard, soft, soft_input
from granvib import scene as sc

# bins that divide neither R (3.2 / 0.75 = 4.27) nor zmax (7.3 / 0.45 = 16.2) nor box_x
# (4.6 / 0.75 = 6.13), with fractions below 1/2: rounding would drop the partial bin
SCENE = """
[system]
particles = 60
radius = 3.2
[run]
equilibrate = 0.5
average = 3.6
sample_interval = 0.05
blocks = 4
[bins]
dr = 0.75
dz = 0.45
zmax = 7.3
[soft]
tc = 0.02
"""
PERIODIC = ["system.geometry=periodic", "system.box_x=4.6", "system.box_y=4.0"]


def scene(overrides=()):
    raw = sc.apply_overrides(__import__("tomllib").loads(SCENE), overrides)
    return sc.validate(raw)


# ------------------------------------------------------------------------------------------
# the rules
# ------------------------------------------------------------------------------------------
def test_cylinder_bins_truncate_the_last_annulus_at_R():
    b = contract.bins(scene())
    assert b["lateral"] == "r" and b["nr"] == 5
    assert np.allclose(b["r_edges"], [0, 0.75, 1.5, 2.25, 3.0, 3.2])
    assert np.allclose(b["r_centres"], [0.375, 1.125, 1.875, 2.625, 3.1])
    assert b["volume"].sum() == pytest.approx(math.pi * 3.2 ** 2 * 0.45)
    assert b["slab"] == pytest.approx(math.pi * 3.2 ** 2 * 0.45)
    # z: ceil(7.3 / 0.45) = 17 full-width layers, the last reaching 7.65
    assert b["nz"] == 17 and b["z_centres"][-1] == pytest.approx(7.425)
    assert b["z_edges"][-1] == pytest.approx(7.65)
    assert np.allclose(np.diff(b["z_edges"]), 0.45)


def test_bins_that_divide_are_not_split_by_round_off():
    s = scene(["bins.dr=0.4", "bins.zmax=8.1"])     # 3.2 / 0.4 = 8, 8.1 / 0.45 = 18.000...04
    b = contract.bins(s)
    assert b["nr"] == 8 and b["nz"] == 18 and b["r_edges"][-1] == 3.2


def test_periodic_bins_truncate_the_last_slab_at_box_x():
    b = contract.bins(scene(PERIODIC))
    assert b["lateral"] == "x" and b["nr"] == 7
    assert b["r_centres"][-1] == pytest.approx(4.55) and b["r_edges"][-1] == 4.6
    assert np.allclose(b["volume"][:-1], 0.75 * 4.0 * 0.45)
    assert b["volume"][-1] == pytest.approx(0.1 * 4.0 * 0.45)     # 4.5 .. 4.6
    assert b["slab"] == pytest.approx(4.6 * 4.0 * 0.45)
    assert contract.profile_files(scene(PERIODIC))["map"]["file"] == "profiles_xz.csv"


def test_block_ratio_is_the_delta_method_error_of_the_ratio():
    rng = np.random.default_rng(3)
    x, y = rng.normal(2.0, 0.3, 7), rng.normal(5.0, 0.5, 7)
    q, e = contract.block_ratio(x, y)
    assert q == pytest.approx(x.sum() / y.sum())
    B = len(x)
    want = math.sqrt(np.sum((x - q * y) ** 2) / (B * (B - 1))) / abs(y.mean())
    assert e == pytest.approx(want, rel=1e-12)
    # with equal y it is the standard error of the mean of x / y
    q, e = contract.block_ratio(x, np.ones(B))
    assert e == pytest.approx(x.std(ddof=1) / math.sqrt(B), rel=1e-12)
    assert math.isnan(contract.block_ratio([1.0], [2.0])[1])
    assert all(math.isnan(v) for v in contract.block_ratio([1.0, 2.0], [0.0, 0.0]))
    # a bin visited in one block only: its ratio, but no error (the residuals vanish)
    q, e = contract.block_ratio([0.0, 3.0, 0.0], [0.0, 2.0, 0.0])
    assert q == 1.5 and math.isnan(e)
    # columns: one y per block for every column
    Q, E = contract.block_ratio(np.stack([x, 2 * x], axis=1), y)
    assert Q[1] == pytest.approx(2 * Q[0]) and E[1] == pytest.approx(2 * E[0])


def steady_summary(**kw):
    s = {"scene": scene(), "time": 100.0, "P_b": 10.0, "delta_Phi": 1.0, "delta_K_par": 0.5,
         "delta_K_perp": 0.5, "beta": 0.30, "beta_err": 0.01, "beta_wall": 0.31,
         "beta_wall_err": 0.01, "base_force_mean": 60.6, "base_force_expected": 60.0}
    s.update(kw)
    return s


def test_steadiness_thresholds_and_reasons():
    st = contract.steadiness(steady_summary())
    assert st["verdict"] == "steady" and st["reasons"] == []
    assert st["energy_drift"] == pytest.approx(2.0 / 1000) and st["force_gap"] == pytest.approx(0.01)
    assert st["beta_gap"] == pytest.approx(-0.01 / math.sqrt(2e-4))
    st = contract.steadiness(steady_summary(delta_Phi=30.0))          # 3 % of the input
    assert st["verdict"] == "unsteady" and "energy_drift" in st["reasons"][0]
    st = contract.steadiness(steady_summary(beta_wall=0.40))          # 6.4 sigma apart
    assert st["verdict"] == "unsteady" and "beta_gap" in st["reasons"][0]
    st = contract.steadiness(steady_summary(base_force_mean=62.0))
    assert st["verdict"] == "unsteady" and "force_gap" in st["reasons"][0]
    st = contract.steadiness(steady_summary(base_force_mean=None))    # a null measure: not counted
    assert st["verdict"] == "steady" and st["force_gap"] is None
    st = contract.steadiness(steady_summary(scene=scene(PERIODIC), beta_wall=0.0))
    assert st["verdict"] == "steady" and st["beta_gap"] is None        # no wall, no beta_wall test


def test_every_ledger_value_has_a_summary_name(tmp_path):
    names = contract.ledger_enum()
    assert names[:3] == ["TIME", "EBASE", "EWALL"]
    cols = contract.ledger_columns()
    assert len(cols) == len(names) and len(set(cols)) == len(cols)
    assert set(contract.LEDGER_NAMES) == set(names), "LEDGER_NAMES and the ledger's enum differ"
    # a value added to the enum without a summary name is an error naming it
    text = contract.ledger_header().read_text().replace("EWALL_ROT, NVALUES", "EWALL_ROT, E_NEW, NVALUES")
    assert "E_NEW" in text
    (tmp_path / "ledger.h").write_text(text)
    with pytest.raises(contract.ContractError, match="E_NEW"):
        contract.ledger_columns(tmp_path / "ledger.h")


def test_the_contract_lists_its_keys_once_with_a_meaning():
    C = contract.read()
    keys = C["summary"]["keys"]
    assert len(keys) == len(set(keys))
    for k in keys:
        if k.endswith("_err") or k == "base_force_err":
            continue
        assert k in C["keys"], f"[keys] {k}: no meaning"
    for f in ("rz", "xz", "z"):
        cols = C["profiles"][f]["columns"]
        q = [c for c in cols if c not in ("r", "x", "z") and not c.endswith("_err")]
        assert [c for c in cols if c.endswith("_err")] == [c + "_err" for c in q]


# ------------------------------------------------------------------------------------------
# both engines, one scene
# ------------------------------------------------------------------------------------------
def run_engine(engine, out, sets=()):
    path = out.parent / "scene.toml"
    path.write_text(SCENE)
    cmd = [sys.executable, "-m", "granvib", "run", str(path), "--engine", engine, "--out",
           str(out), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    return r.returncode, r.stderr + r.stdout


def run(engine, out, sets=()):
    rc, msg = run_engine(engine, out, sets)
    assert rc == 0, msg
    return out


def need_engines():
    for exe in (hard.binary(), soft.lmp_binary()):
        if not exe.exists():
            pytest.skip(f"{exe} not built (tools/build.sh; CI builds it)")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    need_engines()
    d = tmp_path_factory.mktemp("contract")
    (d / "hard").mkdir()
    (d / "soft").mkdir()
    return run("hard", d / "hard" / "run"), run("soft", d / "soft" / "run")


def test_both_engines_follow_the_contract_with_the_same_keys_columns_and_bins(runs):
    h, s = runs
    assert contract.check_run(s) == []
    assert contract.check_run(h) == []
    assert contract.differences(h, s) == []
    sh = json.loads((h / "summary.json").read_text())
    ss = json.loads((s / "summary.json").read_text())
    assert sh["window"] == pytest.approx(ss["window"])       # one averaging window
    assert ss["window"]["blocks"] == 4


ROUGH_SPECIES = ["particle.friction=0.3", "particle.tangential_restitution=0.4", "hard.tc=1e-4"]
SPECIES_TABLES = """
[[species]]
name = "small"
count = 45

[[species]]
name = "big"
count = 15
diameter = 1.5
"""


@pytest.fixture(scope="module")
def rough_runs(tmp_path_factory):
    need_engines()
    d = tmp_path_factory.mktemp("contract_rough")
    out = {}
    for engine in ("hard", "soft"):
        (d / engine).mkdir()
        path = d / engine / "scene.toml"
        path.write_text(SCENE.replace("particles = 60\n", "") + SPECIES_TABLES)
        cmd = [sys.executable, "-m", "granvib", "run", str(path), "--engine", engine, "--out",
               str(d / engine / "run"), "--quiet"]
        for s in ROUGH_SPECIES:
            cmd += ["--set", s]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr + r.stdout
        out[engine] = d / engine / "run"
    return out["hard"], out["soft"]


def test_both_engines_describe_rough_bidisperse_beds_alike(rough_runs):
    # planted: the hard engine's species profiles not written -> "profiles_z.big.csv: missing";
    # its T_rot column dropped -> the columns differ
    h, s = rough_runs
    assert contract.check_run(h) == []
    assert contract.check_run(s) == []
    assert contract.differences(h, s) == []
    sh = json.loads((h / "summary.json").read_text())
    ss = json.loads((s / "summary.json").read_text())
    for q in (sh, ss):
        assert set(q["species"]) == {"small", "big"}
        assert q["T"]["rot"] > 0 and q["species"]["big"]["T"]["rot"] > 0
        assert abs(q["balance"]["rot_residual"]) < 1e-6
    for name in ("small", "big"):
        hh, _ = contract._read_csv(h / f"profiles_z.{name}.csv")
        hs, _ = contract._read_csv(s / f"profiles_z.{name}.csv")
        assert hh == hs == contract.read()["profiles"]["species"]["columns"]
    # both started from one state: the soft engine's data file is the hard engine's
    data = (s / "init.data").read_text()
    assert "2 atom types" in data and " 2 1.5 " in data


def test_both_engines_start_from_one_initial_state(runs):
    h, s = runs
    data = (s / "init.data").read_text()
    assert "Velocities" in data
    # the soft engine's initial state is the hard engine's for the same scene and seed
    mine = h.parent / "again.data"
    subprocess.run([str(hard.binary()), str(s / "scene.toml"), "--initial-data", str(mine)],
                   check=True, capture_output=True, timeout=60)
    atoms = lambda t: t.split("Atoms", 1)[1]      # noqa: E731 (the soft engine resets the box)
    assert atoms(mine.read_text()) == atoms(data)


def planted(src, dst, what):
    shutil.copytree(src, dst)
    s = json.loads((dst / "summary.json").read_text())
    if what == "key dropped":
        del s["beta_wall_err"]
    elif what == "member dropped":
        del s["balance"]["perp_residual"]
    elif what == "extra key":
        s["beta_raw"] = 0.5
    elif what == "scene changed":
        s["scene"]["bins"]["dr"] = 0.7
    elif what == "verdict":
        s["steady"]["verdict"] = "steady" if s["steady"]["verdict"] == "unsteady" else "unsteady"
    (dst / "summary.json").write_text(json.dumps(s))
    rz = dst / "profiles_rz.csv"
    lines = rz.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("r,"))
    if what == "column renamed":
        lines[i] = lines[i].replace("T_z_err", "Tz_err")
    elif what == "columns swapped":
        lines[i] = lines[i].replace("T_x,T_y", "T_y,T_x")
    elif what == "bin shifted":
        j = next(k for k in range(i + 1, len(lines)) if not lines[k].startswith("#"))
        row = lines[j].split(",")
        row[0] = repr(float(row[0]) + 0.01)
        lines[j] = ",".join(row)
    elif what == "bin dropped":
        del lines[-1]
    rz.write_text("\n".join(lines) + "\n")
    if what == "z profile rescaled":        # eta(z) on another slab area (pi R^2 in a box)
        zf = dst / "profiles_z.csv"
        lines = zf.read_text().splitlines()
        i = next(k for k, ln in enumerate(lines) if ln.startswith("z,"))
        for k in range(i + 1, len(lines)):
            if not lines[k].startswith("#"):
                row = lines[k].split(",")
                row[1] = repr(float(row[1]) * 0.8)
                lines[k] = ",".join(row)
        zf.write_text("\n".join(lines) + "\n")
    return dst


@pytest.mark.parametrize("what, found", [
    ("key dropped", "key beta_wall_err missing"),
    ("member dropped", "balance.perp_residual missing"),
    ("extra key", "key beta_raw is not in the contract"),
    ("verdict", "steady.verdict"),
    ("scene changed", "r centres"),
    ("column renamed", "missing T_z_err; not in the contract: Tz_err"),
    ("columns swapped", "in another order"),
    ("bin shifted", "r centres 0.385"),
    ("bin dropped", "rows; the bins are 5 x 17 = 85"),
    ("z profile rescaled", "eta(z) is not the map summed over the lateral bins"),
])
def test_a_planted_divergence_is_reported(runs, tmp_path, what, found):
    h, s = runs
    assert contract.check_run(s) == []
    assert contract.check_run(h) == []
    for src in (h, s):
        bad = planted(src, tmp_path / src.parent.name, what)
        problems = contract.check_run(bad)
        assert any(found in p for p in problems), (what, problems)
    if what in ("key dropped", "member dropped", "column renamed", "bin shifted", "bin dropped",
                "scene changed"):
        diff = contract.differences(s, tmp_path / "soft")
        assert diff, what


@pytest.fixture(scope="module")
def periodic_runs(tmp_path_factory):
    need_engines()
    d = tmp_path_factory.mktemp("periodic")
    (d / "soft").mkdir()
    (d / "hard").mkdir()
    s = run("soft", d / "soft" / "run", PERIODIC)
    rc, msg = run_engine("hard", d / "hard" / "run", PERIODIC)
    return (d / "hard" / "run" if rc == 0 else None), s, msg


def test_a_periodic_box_follows_the_contract_in_the_soft_engine(periodic_runs):
    _, s, _ = periodic_runs
    assert contract.check_run(s) == []
    ss = json.loads((s / "summary.json").read_text())
    assert ss["D_pw"] == 0.0 and ss["steady"]["beta_gap"] is None
    assert abs(ss["balance"]["par_residual"]) < 1e-9 and abs(ss["balance"]["perp_residual"]) < 1e-9
    assert (s / "profiles_xz.csv").exists() and not (s / "profiles_rz.csv").exists()
    text = (s / "in.granvib").read_text()
    assert "boundary        p p m" in text and "granvib/wall" not in text
    box, _, _ = soft_input.read_data_box(s / "init.data")
    assert box["x"][1] - box["x"][0] == 4.6 and box["y"][1] - box["y"][0] == 4.0


def test_a_periodic_box_agrees_in_both_engines(periodic_runs):
    h, s, hard_msg = periodic_runs
    assert h is not None, "the hard engine cannot run the periodic scene:\n" + hard_msg
    assert contract.check_run(h) == []
    assert contract.differences(h, s) == []
