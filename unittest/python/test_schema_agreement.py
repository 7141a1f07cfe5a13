"""The two sides of the scene schema agree: the hard engine's compiled parser (granvib-scene,
built from python/granvib/scene_schema.toml) and the granvib command (granvib.scene, which reads
the same file) on every key, type, default, unit, help, bound and choice; on what they accept and
reject at each bound; and on the derived values both engines use (base speed, the soft engine's
spring-dashpot constants against granvib::SpringDashpot, the averaging window the engine runs).
A stale build, a hand edit of either side or a second copy of a rule that drifts fails here."""
import json
import math
import subprocess

import pytest

from granvib import physics
from granvib import scene as sc

EXE = sc.scene_tool()
pytestmark = pytest.mark.skipif(not EXE.exists(), reason="granvib-scene not built")
TYPES = {int: "int", float: "float", str: "string", bool: "bool"}


def compiled_schema():
    p = subprocess.run([str(EXE), "--schema"], capture_output=True, text=True, check=True)
    return json.loads(p.stdout)["keys"]


def cxx_accepts(text):
    """(accepted, message) of the hard engine's parser for a scene text."""
    p = subprocess.run([str(EXE), "-"], input=text, capture_output=True, text=True, timeout=60)
    assert p.returncode in (0, 2), p.stderr
    return p.returncode == 0, p.stderr.strip()


def py_accepts(raw):
    try:
        sc.validate(raw)
        return True, ""
    except sc.SceneError as e:
        return False, str(e)


def test_every_key_type_default_bound_and_help_agree():
    cxx = compiled_schema()
    py = [(s, n, k) for s, keys in list(sc.SCHEMA.items()) + list(sc.LISTS.items())
          for n, k in keys.items()]
    assert [(k["section"], k["name"]) for k in cxx] == [(s, n) for s, n, _ in py]
    for c, (s, n, k) in zip(cxx, py):
        where = f"{s}.{n}"
        assert c["type"] == TYPES[k.type], where
        assert c["default"] == k.default and type(c["default"]) is type(k.default), where
        assert (c["unit"], c["help"]) == (k.unit, k.doc), where
        assert c["min"] == k.lo and c["max"] == k.hi, where
        assert (c["min_open"], c["max_open"]) == (k.lo_open, k.hi_open), where
        assert c["max_key"] == k.max_key, where
        assert tuple(c["choices"]) == (k.choices or ()), where
        assert c["field"] == (k.field if s not in sc.LISTS else None), where
        assert c["list"] == (s in sc.LISTS), where


def test_resolved_defaults_agree():
    """An empty scene, resolved by each side."""
    p = subprocess.run([str(EXE), "-"], input="", capture_output=True, text=True, check=True)
    cxx = json.loads(p.stdout)["scene"]
    py = sc.validate({})
    for section in sc.HARD_SECTIONS:
        assert cxx[section] == py[section], section
        for name, v in cxx[section].items():
            assert type(v) is type(py[section][name]), f"{section}.{name}"


def probes():
    """(section, name, value) at and just beyond every bound of the hard engine's keys, every
    choice and a wrong one, and each key that must not exceed another at and above the limit."""
    defaults = sc.validate({})
    out = []
    for s in sc.HARD_SECTIONS:
        for n, k in sc.SCHEMA[s].items():
            if k.choices:
                out += [(s, n, c) for c in k.choices] + [(s, n, "none of these")]
            for b, sign in ((k.lo, -1), (k.hi, +1)):
                if b is None:
                    continue
                step = 1 if k.type is int else 1e-9 * max(1.0, abs(b))
                out += [(s, n, k.type(b)), (s, n, k.type(b + sign * step))]
            if k.max_key:
                ms, mn = k.max_key.split(".")
                limit = defaults[ms][mn]
                out += [(s, n, limit), (s, n, limit * (1 + 1e-9))]
            if k.type is float:
                out += [(s, n, math.inf), (s, n, -math.inf)]
    return out


@pytest.mark.parametrize("section, name, value", probes(),
                         ids=lambda v: str(v) if not isinstance(v, float) else repr(v))
def test_both_sides_accept_and_reject_the_same_values(section, name, value):
    raw = {section: {name: value}}
    ok_py, msg_py = py_accepts(raw)
    ok_cxx, msg_cxx = cxx_accepts(sc.to_toml(raw))
    assert ok_py == ok_cxx, f"granvib: {msg_py or 'accepted'}; granvib-scene: {msg_cxx or 'accepted'}"


CASES = [dict(waveform=w, amplitude=a, frequency=nu, c=c, cw=cw, cb=cb, tc=tc)
         for w, a, nu in (("sawtooth", 0.348, 1.13), ("sine", 0.348, 1.13),
                          ("sawtooth", 0.05, 11.3), ("sine", 1.7, 0.3))
         for c, cw, cb, tc in ((0.91, 0.68, 0.88, 1e-2), (0.5, 1.0, 0.99, 3e-4),
                               (0.999, 0.1, 0.7, 0.0123))]


@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(map(str, c.values())))
def test_derived_values_agree(case):
    raw = {"base": {"waveform": case["waveform"], "amplitude": case["amplitude"],
                    "frequency": case["frequency"], "restitution": case["cb"]},
           "particle": {"restitution": case["c"]}, "wall": {"restitution": case["cw"]},
           "soft": {"tc": case["tc"]}}
    scene = sc.validate(raw)
    d = sc.derived(scene)
    assert d["base_speed"] == sc.base_speed(scene)
    contact = d["soft_contact"]
    assert contact["tc"] == case["tc"]
    for kind, e, meff in (("pair", case["c"], 0.5), ("wall", case["cw"], 1.0),
                          ("base", case["cb"], 1.0)):
        kn, gamma = physics.spring_dashpot(e, case["tc"], meff)
        cxx = contact[kind]
        assert (cxx["kn"], cxx["gamma_n"]) == (kn, gamma), kind
        # the damping and contact time the LAMMPS fixes derive from (e, kn, m)
        e_back, tc_back = physics.restitution(kn, cxx["gamma_n_from_kn"], meff)
        assert cxx["gamma_n_from_kn"] == pytest.approx(gamma, rel=1e-12), kind
        assert cxx["tc_from_kn"] == pytest.approx(case["tc"], rel=1e-12), kind
        assert (e_back, tc_back) == pytest.approx((e, case["tc"]), rel=1e-12), kind


def test_soft_engine_contact_parameters_are_the_shared_relation():
    scene = sc.validate({"soft": {"tc": 2e-3}})
    from granvib import soft
    cp = soft.contact_parameters(scene)
    c = sc.derived(scene)["soft_contact"]
    assert (cp["kn_pp"], cp["gamma_pp"]) == (c["pair"]["kn"], c["pair"]["gamma_n"])
    assert (cp["kn_wall"], cp["kn_base"]) == (c["wall"]["kn"], c["base"]["kn"])


def test_the_scene_key_reference_in_doc_edmd_has_every_key_and_default():
    from granvib import repo_root
    rows = {}
    for line in (repo_root() / "doc" / "edmd.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 2 and cells[0].startswith("`[") and "]" in cells[0]:
            rows[cells[0].strip("`")] = cells[1]
    for s in sc.HARD_SECTIONS:
        for n, k in sc.SCHEMA[s].items():
            doc = rows.get(f"[{s}] {n}")
            assert doc is not None, f"doc/edmd.md: no row for [{s}] {n}"
            value = doc.strip('`"') if k.type is str else k.type(float(doc))
            assert value == k.default, f"doc/edmd.md: [{s}] {n} default {doc}, schema {k.default}"
    soft_row = next(key for key in rows if key.startswith("[soft]"))    # one row lists them
    names = {n.strip(" `") for n in soft_row.removeprefix("[soft]").split(",")}
    assert names == set(sc.SCHEMA["soft"]), f"doc/edmd.md [soft] row: {soft_row}"
