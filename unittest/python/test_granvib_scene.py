"""Scene files: parsing, defaults, --set overrides, validation messages naming the key."""
import tomllib

import pytest

from granvib import repo_root
from granvib import scene as sc


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_headline_scene_loads_with_paper_values():
    s = sc.load(repo_root() / "examples" / "scenes" / "headline.toml")
    assert s["system"]["particles"] == 2100
    assert s["system"]["radius"] == 14.5
    assert s["base"]["amplitude"] == 0.348
    assert s["particle"]["restitution"] == 0.91
    assert s["wall"]["restitution"] == 0.68
    assert s["base"]["restitution"] == 0.88
    assert abs(sc.base_speed(s) - 1.57) < 0.01


def test_defaults_filled_in(tmp_path):
    s = sc.load(write(tmp_path, "[system]\nparticles = 10\n"))
    assert s["system"]["particles"] == 10
    assert s["soft"]["dt_fraction"] == 0.02
    assert s["bins"]["dz"] == 0.25
    assert isinstance(s["system"]["radius"], float)


def test_int_promoted_to_float(tmp_path):
    s = sc.load(write(tmp_path, "[system]\nradius = 5\n"))
    assert s["system"]["radius"] == 5.0 and isinstance(s["system"]["radius"], float)


@pytest.mark.parametrize("text,needle", [
    ("[system]\nparticle = 10\n", "system.particle"),
    ("[sytem]\nparticles = 10\n", "[sytem]"),
    ("[system]\nparticles = \"many\"\n", "system.particles"),
    ("[system]\nparticles = 1.5\n", "system.particles"),
    ("[system]\nradius = true\n", "system.radius"),
    ("[system]\nradius = 0.4\n", "system.radius"),
    ("[particle]\nrestitution = 1.5\n", "particle.restitution"),
    ("[wall]\nrestitution = -0.1\n", "wall.restitution"),
    ("[run]\naverage = -1.0\n", "run.average"),
    ("[run]\nequilibrate = -1.0\n", "run.equilibrate"),
    ("[base]\nwaveform = \"square\"\n", "base.waveform"),
    ("[soft]\ndt_fraction = 0.5\n", "soft.dt_fraction"),
    ("[soft]\nmaps = 1\n", "soft.maps"),
    ("[soft]\nnp = 0\n", "soft.np"),
    ("[bins]\ndr = 20.0\n", "bins.dr"),
])
def test_bad_scene_names_key_and_file(tmp_path, text, needle):
    p = write(tmp_path, text)
    with pytest.raises(sc.SceneError) as e:
        sc.load(p)
    msg = str(e.value)
    assert needle in msg, msg
    assert str(p) in msg, msg


def test_bad_toml_syntax(tmp_path):
    with pytest.raises(sc.SceneError, match="not valid TOML"):
        sc.load(write(tmp_path, "[system\n"))


def test_missing_file(tmp_path):
    with pytest.raises(sc.SceneError, match="no such scene"):
        sc.load(tmp_path / "nope.toml")


def test_overrides(tmp_path):
    p = write(tmp_path, "[system]\nparticles = 10\n")
    s = sc.load(p, ["system.particles=700", "base.waveform=sine", "soft.level=\"1e-3\"",
                    "soft.maps=false", "particle.restitution=0.8"])
    assert s["system"]["particles"] == 700
    assert s["base"]["waveform"] == "sine"
    assert s["soft"]["level"] == "1e-3"
    assert sc.load(p, ["soft.level=3e-4"])["soft"]["level"] == "3e-4"   # bare: kept as text
    assert s["soft"]["maps"] is False
    assert s["particle"]["restitution"] == 0.8
    assert s["_meta"]["overrides"][0] == "system.particles=700"


@pytest.mark.parametrize("ov,needle", [
    ("system.particle=3", "system.particle"),
    ("nosection.key=3", "[nosection]"),
    ("particles=3", "section.key"),
    ("system.particles", "section.key=value"),
    ("particle.restitution=2", "particle.restitution"),
])
def test_bad_overrides(tmp_path, ov, needle):
    p = write(tmp_path, "")
    with pytest.raises(sc.SceneError) as e:
        sc.load(p, [ov])
    assert needle in str(e.value)


def test_hard_scene_text_has_only_hard_sections_and_given_keys(tmp_path):
    p = write(tmp_path, "[system]\nparticles = 10\n[soft]\ntc = 0.001\n")
    s = sc.load(p, ["wall.restitution=0.5"])
    text = sc.hard_scene_text(s)
    data = tomllib.loads(text)
    assert "soft" not in data
    assert data == {"system": {"particles": 10}, "wall": {"restitution": 0.5}}


def test_full_scene_text_round_trips(tmp_path):
    s = sc.load(write(tmp_path, "[system]\nparticles = 10\n"))
    data = tomllib.loads(sc.full_scene_text(s))
    s2 = sc.validate(data)
    for section in sc.SCHEMA:
        assert s2[section] == s[section]


def test_describe_lists_every_key():
    text = sc.describe()
    for section, keys in sc.SCHEMA.items():
        assert f"[{section}]" in text
        for k in keys:
            assert k in text
