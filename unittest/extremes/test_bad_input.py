"""Bad input, as the user meets it: through the process interfaces of both engines and
of the `granvib` command. Each malformed scene, option or LAMMPS command must give its own clear
message and a non-zero exit, never a crash (signal, sanitizer report, traceback) or a hang.

The in-process parser checks of unittest/edmd/test_scene.cpp, unittest/python/test_granvib_scene.py
and the LAMMPS messages of unittest/lammps/test_errors.py are not repeated here: these cases are
the ones those files do not cover, and they go through main(), exit codes and the CLI.
"""
import os
import subprocess
import sys
import textwrap

import pytest

from conftest import EDMD, LMP, POTENTIALS, PY, SCENES, clean_env, need, run

SMALL = os.path.join(SCENES, "small.toml")
SHORT = ["--set", "run.equilibrate=0", "--set", "run.average=0.5", "--set",
         "run.sample_interval=0.25"]

# --------------------------------------------------------------------------------------------
# hard engine: granvib-edmd SCENE [options]  -> exit 2 (scene / usage error) with the message
# (name, scene text or None for SMALL, extra CLI args, expected exit code, expected message)
# --------------------------------------------------------------------------------------------
NOSCENE = "<no scene argument>"
HARD = [
    ("amplitude_negative", "[base]\namplitude = -0.3\n", [], 2,
     "[base] amplitude = -0.3: must be >= 0"),
    ("frequency_negative", "[base]\nfrequency = -1.13\n", [], 2,
     "[base] frequency = -1.13: must be > 0"),
    ("radius_zero", "[system]\nradius = 0\n", [], 2,
     "[system] radius = 0.0: must be > 0.5 (cylinder radius R"),
    ("radius_negative", "[system]\nradius = -2.0\n", [], 2, "[system] radius = -2.0: must be > 0.5"),
    ("cylinder_smaller_than_particle", "[system]\nradius = 0.45\n", [], 2,
     "[system] radius = 0.45: must be > 0.5 (cylinder radius R"),
    ("radius_inf", "[system]\nradius = inf\n", [], 2, "[system] radius = inf: must be a finite number"),
    ("restitution_nan", "[particle]\nrestitution = nan\n", [], 2,
     "[particle] restitution = nan: must be a finite number"),
    ("base_restitution_negative", "[base]\nrestitution = -0.2\n", [], 2,
     "[base] restitution = -0.2: must be in [0, 1]"),
    ("wall_restitution_above_one", "[wall]\nrestitution = 1.0001\n", [], 2,
     "[wall] restitution = 1.0001: must be in [0, 1]"),
    ("particles_array", "[system]\nparticles = [1, 2]\n", [], 2, "must be an integer"),
    ("particles_table", "[system]\nparticles = {n = 1}\n", [], 2,
     "[system] particles = n = 1\n: must be an integer"),
    ("restitution_bool", "[particle]\nrestitution = true\n", [], 2,
     "[particle] restitution = true: must be a number"),
    ("waveform_integer", "[base]\nwaveform = 3\n", [], 2, "[base] waveform = 3: must be a string"),
    ("key_outside_section", "particles = 10\n", [], 2, "unknown section [particles]"),
    ("duplicate_key", "[system]\nparticles = 10\nparticles = 20\n", [], 2,
     "TOML syntax error: [error] toml::insert_value: value (\"particles\") already exists"),
    ("too_many_particles", "[system]\nparticles = 200000000\n", [], 2, "[system] particles = 200000000: must be in [1, 1e8]"),
    ("integer_overflow", "[system]\nparticles = 99999999999999999999\n", [], 2,
     "[system] particles"),
    ("particles_do_not_fit", "[system]\nparticles = 3000\nradius = 4.0\n[run]\ninit_height = 3\n",
     [], 2, "cannot fit in the initial fill region ([run] init_height too small for N)"),
    ("gravity_zero", "[system]\ngravity = 0\n", [], 2, "[system] gravity = 0.0: must be > 0"),
    ("blocks_zero", "[run]\nblocks = 0\n", [], 2, "[run] blocks = 0: must be in [1, 1e5]"),
    ("bin_height_zero", "[bins]\ndz = 0\n", [], 2, "[bins] dz = 0.0: must be > 0"),
    ("too_many_bins", "[bins]\ndr = 1e-4\ndz = 1e-4\n", [], 2, "too many bins (> 5e7)"),
    ("temperature_negative", "[run]\ntemperature = -1\n", [], 2,
     "[run] temperature = -1.0: must be in [0, 1e8]"),
    ("checkpoint_interval_negative", "[run]\ncheckpoint_interval = -1\n", [], 2,
     "[run] checkpoint_interval = -1.0: must be >= 0 (hard engine: seconds"),
    ("sample_longer_than_average", "[run]\naverage = 1.0\nsample_interval = 2.0\n", [], 2,
     "[run] sample_interval = 2.0: must not exceed [run] average"),
    ("soft_key_array", "[soft]\ntc = [1e-3]\n", [], 2, "must be a scalar"),
    ("binary_garbage", "\x01\x02[[[\xff==\n\x7f", [], 2, "TOML syntax error"),
    ("non_ascii_key", "[system]\nparticl\u00e9s = 1\n", [], 2, "TOML syntax error"),
    ("missing_scene_file", NOSCENE, ["@nonexistent.toml"], 2, "cannot open scene file"),
    ("unknown_option", None, ["--frobnicate"], 2, "unknown option --frobnicate"),
    ("set_without_value", None, ["--set"], 2, "--set needs a value"),
    ("set_without_equals", None, ["--set", "base.amplitude"], 2,
     "--set base.amplitude: expected section.key=value"),
    ("set_non_numeric", None, ["--set", "base.amplitude=abc"], 2,
     "[base] amplitude = \"abc\": must be a number"),
    ("set_unknown_section", None, ["--set", "basis.amplitude=1"], 2,
     "unknown section [basis]"),
    ("two_scene_files", None, ["@" + SMALL], 2, "more than one scene file"),
    ("stop_at_non_numeric", None, ["--stop-at", "soon"], 2,
     "--stop-at soon: must be a simulated time >= 0"),
    pytest.param("base_frequency_extreme", None, ["--set", "base.frequency=1e9"] + SHORT, 2,
                 "[base] frequency = 1000000000.0: the base speed"),
    ("base_amplitude_extreme", None, ["--set", "base.amplitude=1e6"] + SHORT, 2,
     "(with [base] amplitude = 1e+06) must be <= 1e4"),
    pytest.param("fill_height_extreme", None, ["--set", "run.init_height=1e9"] + SHORT, 2,
                 "[run] init_height = 1000000000.0: must be in [0, 1e5]"),
    ("bins_attribution_unknown", None, ["--set", "bins.attribution=centre"], 2,
     '[bins] attribution = "centre": must be "contact" or "particles"'),
    ("resume_missing_dir", None, ["--resume", "@nonexistent_dir"], 1,
     "nonexistent_dir/checkpoint.bin: cannot open checkpoint"),
    ("resume_with_set", None, ["--resume", "@.", "--set", "run.seed=3"], 2,
     "--set cannot be combined with --resume"),
]


def _hard_cmd(tmp_path, text, extra):
    cmd = [EDMD, "--quiet", "--out", str(tmp_path / "out")]
    if text == NOSCENE:
        pass
    elif text is not None:
        scene = tmp_path / "bad.toml"
        scene.write_bytes(text.encode("utf-8", "surrogateescape")
                          if "\xff" not in text else text.encode("latin-1"))
        cmd.append(str(scene))
    elif not any(a == "--resume" for a in extra):
        cmd.append(SMALL)
    for a in extra:
        cmd.append(str(tmp_path / a[1:]) if a.startswith("@") and not a.startswith("@/")
                   else a[1:] if a.startswith("@") else a)
    return cmd


def _ids(cases):
    return [c.values[0] if hasattr(c, "values") else c[0] for c in cases]


@pytest.mark.parametrize("name,text,extra,code,msg", HARD, ids=_ids(HARD))
def test_hard_engine_bad_input(tmp_path, name, text, extra, code, msg):
    need(EDMD)
    p = run(_hard_cmd(tmp_path, text, extra), timeout=30)
    assert p.returncode == code, f"exit {p.returncode}, expected {code}:\n{p.out}"
    assert msg in p.out, f"expected {msg!r} in:\n{p.out}"
    if text not in (None, NOSCENE):
        assert "bad.toml" in p.out, p.out    # the message names the file
    assert not (tmp_path / "out" / "summary.json").exists()


def test_hard_engine_resume_garbage_checkpoint(tmp_path):
    need(EDMD)
    d = tmp_path / "run"
    d.mkdir()
    (d / "checkpoint.bin").write_bytes(b"GRANVIB?" + os.urandom(4000))
    p = run([EDMD, "--resume", str(d), "--quiet"], timeout=30)
    assert p.returncode != 0 and "checkpoint" in p.out, p.out


def test_hard_engine_truncated_checkpoint(tmp_path):
    """A checkpoint cut short (disk full, SIGKILL while writing a non-atomic copy) is refused."""
    need(EDMD)
    d = tmp_path / "run"
    p = run([EDMD, SMALL, "--quiet", "--out", str(d), "--stop-at", "2"] + SHORT[:2], timeout=60)
    assert p.returncode == 0, p.out
    ck = d / "checkpoint.bin"
    data = ck.read_bytes()
    ck.write_bytes(data[: len(data) // 2])
    p = run([EDMD, "--resume", str(d), "--quiet"], timeout=30)
    assert p.returncode != 0 and "checkpoint" in p.out, p.out


def test_hard_engine_zero_amplitude_is_valid(tmp_path):
    """A = 0 is a still base, not an error."""
    need(EDMD)
    p = run([EDMD, SMALL, "--quiet", "--out", str(tmp_path / "o"), "--set", "base.amplitude=0"]
            + SHORT, timeout=60)
    assert p.returncode == 0, p.out
    assert (tmp_path / "o" / "summary.json").exists()


# --------------------------------------------------------------------------------------------
# the granvib command: python3 -m granvib run SCENE --engine hard|soft
# --------------------------------------------------------------------------------------------
GRANVIB = [
    ("soft_restitution_zero", "[particle]\nrestitution = 0.0\n", ["--engine", "soft"], 1,
     "restitution 0.0: the soft engine needs 0 < c <= 1"),
    ("soft_contact_time_zero", "[soft]\ntc = 0.0\n", ["--engine", "soft"], 2,
     "key soft.tc = 0.0: must be > 0.0"),
    ("soft_contact_time_negative", "[soft]\ntc = -1e-3\n", ["--engine", "soft"], 2,
     "key soft.tc = -0.001: must be > 0.0"),
    ("soft_timestep_unsafe", "[soft]\ndt_fraction = 0.25\n", ["--engine", "soft"], 2,
     "key soft.dt_fraction = 0.25: must be <= 0.2"),
    ("soft_unknown_level", "[soft]\nlevel = \"fast\"\n", ["--engine", "soft"], 1,
     "[soft] level = 'fast': not a shipped level"),
    ("soft_skin_zero", "[soft]\nskin = 0.0\n", ["--engine", "soft"], 2,
     "key soft.skin = 0.0: must be > 0.0"),
    ("soft_particles_do_not_fit",
     "[system]\nparticles = 400\nradius = 3.0\n[run]\ninit_height = 4.0\n",
     ["--engine", "soft"], 1, "cannot fit in the initial fill region"),
    ("unknown_engine", "", ["--engine", "medium"], 2, "invalid choice: 'medium'"),
    ("radius_smaller_than_particle", "[system]\nradius = 0.4\n", ["--engine", "hard"], 2,
     "key system.radius = 0.4: must be > 0.5"),
    ("frequency_negative", "[base]\nfrequency = -2.0\n", ["--engine", "soft"], 2,
     "key base.frequency = -2.0: must be > 0.0"),
    ("seed_negative", "[run]\nseed = -1\n", ["--engine", "hard"], 2,
     "key run.seed = -1: must be >= 0"),
    ("wrong_type", "[soft]\nmaps = \"yes\"\n", ["--engine", "soft"], 2,
     "key soft.maps = 'yes': expected true or false"),
    ("unknown_key", "[wall]\ncw = 0.5\n", ["--engine", "hard"], 2, "unknown key wall.cw"),
    ("missing_scene", None, ["--engine", "hard"], 2, "no such scene file"),
]


@pytest.mark.parametrize("name,text,extra,code,msg", GRANVIB, ids=[c[0] for c in GRANVIB])
def test_granvib_run_bad_input(tmp_path, name, text, extra, code, msg):
    scene = tmp_path / "bad.toml"
    if text is not None:
        # small and short unless the case sets the section itself
        base = {"[system]": "[system]\nparticles = 20\nradius = 3.0\n",
                "[run]": "[run]\nequilibrate = 0.0\naverage = 0.2\nsample_interval = 0.1\n"}
        scene.write_text(text + "".join(v for k, v in base.items() if k not in text))
    env = clean_env({"GRANVIB_LMP": LMP, "GRANVIB_EDMD": EDMD})
    p = run([PY, "-m", "granvib", "run", str(scene), "--out", str(tmp_path / "o"), "--quiet"]
            + extra, timeout=60, env=env)
    assert p.returncode == code, f"exit {p.returncode}, expected {code}:\n{p.out}"
    assert msg in p.out, f"expected {msg!r} in:\n{p.out}"
    assert not (tmp_path / "o" / "summary.json").exists()


# --------------------------------------------------------------------------------------------
# LAMMPS commands in lmp_granvib (cases not in unittest/lammps/test_errors.py)
# --------------------------------------------------------------------------------------------
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lammps"))
from lmp_snippets import BASE, POW, SETUP, SPHERE, WALL  # noqa: E402

LAMMPS = [
    ("base_extra_arg", "fix b all granvib/base 0.3 1.1 0.88 1e5 7\n",
     "Unknown fix granvib/base keyword '7'"),
    ("base_amplitude_nan", "fix b all granvib/base nan 1.1 0.88 1e5\n",
     "Fix granvib/base amplitude must be a number, got 'nan'"),
    ("wall_kn_inf", "fix w all granvib/wall 5 0.68 inf\n",
     "Fix granvib/wall kn must be a number, got 'inf'"),
    ("base_frequency_negative", "fix b all granvib/base 0.3 -1.1 0.88 1e5\n",
     "Fix granvib/base frequency must be > 0, got -1.1"),
    ("base_kn_negative", "fix b all granvib/base 0.3 1.1 0.88 -1e5\n",
     "Fix granvib/base kn must be > 0, got -100000"),
    ("base_kn_suffix", "fix b all granvib/base 0.3 1.1 0.88 1e5x\n",
     "Fix granvib/base kn must be a number, got '1e5x'"),
    ("base_amplitude_word", "fix b all granvib/base big 1.1 0.88 1e5\n",
     "Fix granvib/base amplitude must be a number, got 'big'"),
    ("base_cb_negative", "fix b all granvib/base 0.3 1.1 -0.5 1e5\n",
     "Fix granvib/base restitution c_b must be in (0,1], got -0.5"),
    ("base_z0_word", "fix b all granvib/base 0.3 1.1 0.88 1e5 z0 low\n",
     "Fix granvib/base z0 must be a number, got 'low'"),
    ("base_phase_negative", "fix b all granvib/base 0.3 1.1 0.88 1e5 phase -0.1\n",
     "Fix granvib/base phase must be in [0,1) periods, got -0.1"),
    ("wall_radius_zero", "fix w all granvib/wall 0 0.68 1e5\n",
     "Fix granvib/wall radius R must be > 0, got 0"),
    ("wall_cw_zero", "fix w all granvib/wall 5 0 1e5\n",
     "Fix granvib/wall restitution c_w must be in (0,1], got 0"),
    ("wall_cw_word", "fix w all granvib/wall 5 soft 1e5\n",
     "Fix granvib/wall restitution c_w must be a number, got 'soft'"),
    ("wall_extra_arg", "fix w all granvib/wall 5 0.68 1e5 2\n",
     "Unknown fix granvib/wall keyword '2'"),
    ("wall_center_word", "fix w all granvib/wall 5 0.68 1e5 center 0 y\n",
     "Fix granvib/wall center yc must be a number, got 'y'"),
    ("ledger_no_args", "fix l all granvib/ledger\n",
     "Fix granvib/ledger requires keyword base BASE-ID"),
    ("ledger_missing_power", BASE + WALL + "fix l all granvib/ledger base base wall wall\n",
     "Fix granvib/ledger requires keyword power POWER-ID"),
    ("ledger_no_such_wall", BASE + POW + "fix l all granvib/ledger base base wall nope power pow\n",
     "Fix granvib/ledger: wall fix ID nope does not exist"),
    ("ledger_wall_is_base", BASE + WALL + POW
     + "fix l all granvib/ledger base base wall base power pow\n",
     "Fix granvib/ledger: fix base is of style granvib/base, not granvib/wall"),
    ("ledger_keyword_no_value", BASE + WALL + POW
     + "fix l all granvib/ledger base base wall wall power\n",
     "Fix granvib/ledger keyword power needs a value"),
]


def _lmp(tmp_path, text, timeout=60):
    inp = tmp_path / "in.bad"
    inp.write_text(text)
    return run([LMP, "-in", str(inp), "-log", "none", "-echo", "screen"], timeout=timeout,
               cwd=str(tmp_path))


def _setup(style="sphere", bnd="f f f"):
    pot = os.path.join(POTENTIALS, "granvib_c0.91_cw0.68_cb0.88_tc1e-2.inc")
    return SETUP.format(pot=pot, style=style, bnd=bnd)


@pytest.mark.parametrize("name,cmd,msg", LAMMPS, ids=_ids(LAMMPS))
def test_lammps_bad_command(tmp_path, name, cmd, msg):
    need(LMP)
    p = _lmp(tmp_path, _setup() + SPHERE + cmd)
    assert p.returncode != 0, p.out[-2000:]
    errors = [l for l in p.out.splitlines() if l.startswith("ERROR")]
    assert errors, p.out[-2000:]
    assert msg in errors[0], f"expected {msg!r}, got {errors[0]!r}"


def test_lammps_ledger_on_group_without_radius(tmp_path):
    """atom_style atomic: the ledger (defined first, before any other GRANVIB style) refuses."""
    need(LMP)
    p = _lmp(tmp_path, _setup(style="atomic") + "mass 1 1.0\n"
             + "fix l all granvib/ledger base b wall w power p\n")
    assert p.returncode != 0
    assert "Fix granvib/ledger requires atom attribute rmass (atom_style sphere)" in p.out, p.out


def test_lammps_periodic_z_at_run(tmp_path):
    """change_box to a periodic z after the base is defined is caught at init (run 0)."""
    need(LMP)
    p = _lmp(tmp_path, _setup() + SPHERE + BASE + "change_box all boundary f f p\nrun 0\n")
    assert p.returncode != 0
    assert "Fix granvib/base requires a non-periodic z boundary" in p.out, p.out


def test_lammps_zero_amplitude_is_valid(tmp_path):
    need(LMP)
    p = _lmp(tmp_path, _setup() + SPHERE
             + "fix b all granvib/base 0.0 1.13 ${gv_c_base} ${gv_kn_base}\nrun 10\n")
    assert p.returncode == 0, p.out[-2000:]


def test_hard_engine_scene_with_quoted_soft_string_resumes(tmp_path):
    """A [soft] string with a quote survives DIR/scene.toml and the checkpoint (scene.cpp literal()
    escapes it; fuzz/regressions/soft_string_with_quote.toml)."""
    need(EDMD)
    scene = tmp_path / "q.toml"
    scene.write_text('[system]\nparticles = 20\nradius = 3.0\n[run]\nequilibrate = 1.0\n'
                     'average = 2.0\nsample_interval = 0.5\n[soft]\nlevel = "a\\"b"\n')
    out = tmp_path / "o"
    p = run([EDMD, str(scene), "--quiet", "--out", str(out), "--stop-at", "1"], timeout=60)
    assert p.returncode == 0, p.out
    p = run([EDMD, "--resume", str(out), "--quiet"], timeout=60)
    assert p.returncode == 0, p.out


def test_hard_engine_wide_dilute_cylinder_stays_small(tmp_path):
    """R = 3000 with N = 200: the cross-section has at most max(1024, 8 N) cell columns, so the
    run stays small (a grid dense over [-R, R]^2 would take 2.4 GB)."""
    import resource
    need(EDMD)
    scene = tmp_path / "wide.toml"
    scene.write_text("[system]\nparticles = 200\nradius = 3000.0\n"
                     "[run]\nequilibrate = 1.0\naverage = 2.0\n")
    p = subprocess.run([EDMD, str(scene), "--quiet", "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=120, env=clean_env())
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "out" / "summary.json").exists()
    assert resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss < 600_000    # KiB
