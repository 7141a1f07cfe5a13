"""The soft engine's rough and polydisperse beds (doc/rough.md): the smooth input unchanged, the
rough and bidisperse input, a small rough bidisperse run through the output contract, and the
refusals."""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from granvib import contract, hard, scene as sc, soft, soft_input, soft_params, soft_plan

DATA = Path(__file__).with_name("data")
BOX = {"x": (-5.0, 5.0), "y": (-5.0, 5.0), "z": (-1.5, 9.0)}

ROUGH = """
[system]
radius = 4.0
[base]
amplitude = 0.1
frequency = 2.0
[particle]
friction = 0.25
tangential_restitution = 0.4
[run]
seed = 2
equilibrate = 0.5
average = 2.0
blocks = 4
init_height = 24.0
[bins]
dr = 1.0
dz = 1.0
zmax = 12.0
[soft]
tc = 2e-3
[[species]]
name = "small"
count = 16
[[species]]
name = "big"
count = 6
diameter = 1.5
[[species_pair]]
a = "small"
b = "big"
restitution = 0.8
friction = 0.5
"""


def scene_from(text, tmp_path, name="scene.toml", sets=()):
    f = tmp_path / name
    f.write_text(text)
    return sc.load(f, list(sets))


def test_the_smooth_input_is_unchanged():
    # the generated input of a smooth one-kind bed, byte for byte as before rough and
    # polydisperse beds existed but for the ledger's four channel columns it records (planted: the extended model switched on for every scene, so
    # that nve/sphere and the spin columns enter the smooth input: this test fails)
    s = sc.load(DATA / "soft_smooth.toml")
    p = soft_plan.plan(s)
    s["_meta"] = {"file": "smooth.toml"}
    assert soft_input.extended_model(s, p) is None
    got = soft_input.input_script(s, p, BOX)
    assert got == (DATA / "soft_smooth.in.granvib").read_text()


def test_a_rough_one_kind_bed_uses_gran_hooke_history_and_nve_sphere(tmp_path):
    s = scene_from(ROUGH.split("[[species]]")[0], tmp_path)
    p = soft_plan.plan(s)
    ext = p["extended"] = soft_input.extended_model(s, p)
    text = soft_input.input_script(s, p, BOX)
    kt, gt = soft_params.physics.tangential_spring_dashpot(0.4, 2e-3, 0.5, 0.4)
    line = next(x for x in text.splitlines() if x.startswith("pair_style"))
    w = line.split()
    assert w[1] == "gran/hooke/history"
    assert float(w[2]) == pytest.approx(p["kn_pp"], rel=1e-9)
    assert float(w[3]) == pytest.approx(kt, rel=1e-9)
    assert float(w[5]) == pytest.approx(gt, rel=1e-9)
    assert float(w[6]) == 0.25 and w[7] == "1"       # dampflag 1: gamma_t is not zeroed
    assert "fix             integrate all nve/sphere" in text
    assert ext["style"] == "gran/hooke/history"


def test_a_bidisperse_bed_has_one_pair_coeff_per_pair_of_types(tmp_path):
    s = scene_from(ROUGH, tmp_path)
    p = soft_plan.plan(s)
    ext = p["extended"] = soft_input.extended_model(s, p)
    text = soft_input.input_script(s, p, BOX)
    coeffs = [x.split() for x in text.splitlines() if x.startswith("pair_coeff")]
    assert [(c[1], c[2]) for c in coeffs] == [("1", "1"), ("1", "2"), ("2", "2")]
    mb = 1.5 ** 3
    for c, meff, e in zip(coeffs, (0.5, mb / (1 + mb), mb / 2), (0.91, 0.8, 0.91)):
        kn, gn = soft_params.spring_dashpot(e, 2e-3, meff)
        assert float(c[4]) == pytest.approx(kn, rel=1e-9)     # t_c held, k_n ~ m_eff
        assert float(c[5]) == pytest.approx(gn, rel=1e-9)
        assert c[6:8] == ["damping", "mass_velocity"]
        kt, gt = soft_params.physics.tangential_spring_dashpot(0.4, 2e-3, meff, 0.4)
        assert c[8:10] == ["tangential", "linear_history"]
        assert float(c[10]) == pytest.approx(kt, rel=1e-9)
        assert float(c[11]) == pytest.approx(gt / gn, rel=1e-9)
    assert float(coeffs[1][12]) == 0.5 and float(coeffs[0][12]) == 0.25
    assert "group           sp_big type 2" in text
    assert ext["style"] == "granular"


def test_the_soft_engine_refuses_what_it_cannot_model(tmp_path):
    s = scene_from(ROUGH, tmp_path, sets=["particle.inertia=0.5"])
    p = soft_plan.plan(s)
    with pytest.raises(soft_params.SoftError, match="particle.inertia = 0.5: the soft engine "
                       "integrates solid spheres"):
        soft_input.extended_model(s, p)
    s = scene_from(ROUGH, tmp_path, sets=["wall.friction=0.3", "wall.tangential_restitution=0.5"])
    p = soft_plan.plan(s)
    if soft_input.tangential_keyword():
        ext = p["extended"] = soft_input.extended_model(s, p)
        assert " tangential " in soft_input.input_script(s, p, BOX).split("granvib/wall")[1] \
            .splitlines()[0]
        assert ext["wall"]["mu"] == 0.3
    else:
        with pytest.raises(soft_params.SoftError, match="a rough wall needs fix granvib/wall's "
                           "`tangential kt gamma_t mu` keyword"):
            soft_input.extended_model(s, p)


def test_the_keyword_detection_tells_a_build_without_it(tmp_path):
    # a stand-in `LAMMPS` that fails on every input is a build without the keyword
    fake = tmp_path / "lmp"
    fake.write_text("#!/bin/sh\necho 'ERROR: Illegal fix granvib/wall command'\nexit 1\n")
    fake.chmod(0o755)
    assert soft_input.tangential_keyword(fake) is False
    ok = tmp_path / "lmp_ok"
    ok.write_text("#!/bin/sh\nexit 0\n")
    ok.chmod(0o755)
    assert soft_input.tangential_keyword(ok) is True


def test_beta_gap_only_with_a_smooth_wall_and_base():
    # with friction at the wall or the base, beta and beta_wall differ by construction
    s = {"scene": {"system": {"geometry": "cylinder"},
                   "wall": {"friction": 0.0, "tangential_restitution": -1.0},
                   "base": {"friction": 0.0, "tangential_restitution": -1.0}},
         "beta": 0.2, "beta_err": 0.001, "beta_wall": 0.1, "beta_wall_err": 0.001,
         "time": 1.0, "P_b": 1.0, "delta_Phi": 0.0, "delta_K_par": 0.0, "delta_K_perp": 0.0}
    assert contract.steadiness(s)["beta_gap"] is not None
    s["scene"]["base"] = {"friction": 0.3, "tangential_restitution": 0.5}
    assert contract.steadiness(s)["beta_gap"] is None
    s["delta_K_rot"] = 0.5         # the spin's stored energy counts in the drift
    assert contract.steadiness(s)["energy_drift"] == pytest.approx(0.5)


# ------------------------------------------------------------------------------------------
# a small rough bidisperse run
# ------------------------------------------------------------------------------------------
def species_data(scene, path):
    """The hard engine's initial state with the scene's species as types (ids in order: the
    first species' count, then the next): what granvib-edmd --initial-data writes once it models
    species. Refuses a state whose larger spheres would overlap."""
    sp = soft_params.species_list(scene)
    kinds = []
    for k, e in enumerate(sp, 1):
        kinds += [(k, e["diameter"], e["mass"])] * e["count"]
    lines = path.read_text().splitlines()
    out, section, pos = [], None, []
    for line in lines:
        t = line.split()
        if t and t[0] in ("Atoms", "Velocities"):
            section = t[0]
        if section == "Atoms" and len(t) == 7:
            k, d, m = kinds[int(t[0]) - 1]
            rho = m / (math.pi * d ** 3 / 6.0)
            x, y, z = float(t[4]), float(t[5]), float(t[6])
            r, rmax = math.hypot(x, y), scene["system"]["radius"] - 0.5 * d - 1e-6
            if r > rmax:                # inside the cylinder with its own radius
                x, y = x * rmax / r, y * rmax / r
            line = f"{t[0]} {k} {d!r} {rho!r} {x!r} {y!r} {z!r}"
            pos.append((d, x, y, z))
        out.append(line)
    for i in range(len(pos)):
        for j in range(i):
            a, b = pos[i], pos[j]
            dist = math.dist(a[1:], b[1:])
            assert dist > 0.5 * (a[0] + b[0]), "the test's initial state overlaps: another seed"
    path.write_text("\n".join(out) + "\n")
    return path


@pytest.fixture(scope="module")
def rough_run(tmp_path_factory):
    for exe in (hard.binary(), soft.lmp_binary()):
        if not exe.exists():
            pytest.skip(f"{exe} not built (tools/build.sh; CI builds it)")
    d = tmp_path_factory.mktemp("rough")
    s = scene_from(ROUGH, d)
    real = soft_input.initial_data

    def initial(scene_file, out):
        p = real(scene_file, out)
        if len(soft_input.data_species(p)) and {a[0] for a in
                                                  soft_input.data_species(p).values()} == {1}:
            species_data(s, p)          # a hard engine that does not write species yet
        return p
    mp = pytest.MonkeyPatch()
    mp.setattr(soft_input, "initial_data", initial)
    try:
        summary = soft.run(s, d / "run", progress=False)
    finally:
        mp.undo()
    return d / "run", summary


def test_a_rough_bidisperse_run_follows_the_contract(rough_run):
    # planted: write_species_profiles skipped -> "profiles_z.big.csv: missing"; the species
    # entry without T_err.rot -> "species.big.T_err has members"
    d, s = rough_run
    assert contract.check_run(d) == []
    assert s["contract"] == contract.version()
    assert set(s["species"]) == {"small", "big"}
    big = s["species"]["big"]
    assert big["N"] == 6 and big["diameter"] == 1.5 and big["mass"] == pytest.approx(3.375)
    assert big["T"]["z"] > 0 and big["T"]["rot"] > 0
    assert s["T"]["rot"] > 0                         # rough pairs spin the spheres
    assert s["D_pp_rot"] < 0 or s["D_pp_rot"] > 0
    assert abs(s["balance"]["rot_residual"]) < 1e-6
    text = (d / "in.granvib").read_text()
    assert "pair_style      granular" in text and "nve/sphere" in text
    for name in ("small", "big"):
        assert (d / f"profiles_z.{name}.csv").exists()


def test_a_planted_species_problem_is_reported(rough_run, tmp_path):
    import shutil
    d, _ = rough_run
    bad = tmp_path / "bad"
    shutil.copytree(d, bad)
    s = json.loads((bad / "summary.json").read_text())
    del s["species"]["big"]["T_err"]["rot"]
    s["species"]["small"]["N"] = 3
    (bad / "summary.json").write_text(json.dumps(s))
    (bad / "profiles_z.big.csv").unlink()
    p = contract.check_run(bad)
    assert any("species.big.T_err has members" in x for x in p), p
    assert any("species.small.N = 3" in x for x in p), p
    assert any("profiles_z.big.csv: missing" in x for x in p), p


def test_a_smooth_bidisperse_bed_integrates_spins(tmp_path):
    # pair granular registers contact torques even without friction, and the ledger's spin
    # identity holds for fix nve/sphere only (the ledger refuses fix nve there)
    s = scene_from(ROUGH.replace("friction = 0.25", "friction = 0.0")
                   .replace("friction = 0.5", "friction = 0.0"), tmp_path)
    p = soft_plan.plan(s)
    ext = p["extended"] = soft_input.extended_model(s, p)
    assert ext["style"] == "granular" and not ext["rough"]
    text = soft_input.input_script(s, p, BOX)
    assert "fix             integrate all nve/sphere" in text
