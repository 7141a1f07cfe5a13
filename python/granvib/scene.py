"""Scenes: small TOML files describing one vibrofluidized bed, read by both engines.

A scene has the sections and keys of the hard-sphere engine (issue 3) plus a ``[soft]`` section
for the LAMMPS (soft-sphere) engine. Units: d = m = g = 1 (lengths in d, times in sqrt(d/g),
energies in m g d). Every key, its type, default, range and unit is in ``SCHEMA``;
``granvib scene --help-keys`` (``describe()``) prints them.

    scene = load("examples/scenes/headline.toml", overrides=["system.particles=700"])
    scene["system"]["particles"]  -> 700

Errors (unknown section or key, wrong type, out of range, impossible scene) raise
``SceneError`` with a message naming the file, the key and the value.
"""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any


class SceneError(ValueError):
    """A scene (or an override) that cannot be run; the message names file, key and value."""


@dataclass(frozen=True)
class Key:
    type: type | tuple            # int, float, str, bool (float accepts int)
    default: Any                  # None = optional, no default
    unit: str
    doc: str
    lo: float | None = None       # inclusive lower bound
    hi: float | None = None       # inclusive upper bound
    lo_open: bool = False         # lower bound exclusive
    choices: tuple | None = None


# Sections shared with the hard-sphere engine (issue 3). Defaults: the paper's headline scene.
SCHEMA: dict[str, dict[str, Key]] = {
    "system": {
        "particles": Key(int, 2100, "-", "number of spheres N", lo=1),
        "radius": Key(float, 14.5, "d", "cylinder radius R (a centre touches the wall at R - d/2)",
                      lo=0.5, lo_open=True),
        "gravity": Key(float, 1.0, "g", "gravitational acceleration (along -z)", lo=0.0,
                       lo_open=True),
    },
    "base": {
        "waveform": Key(str, "sawtooth", "-", "base motion: symmetric triangle wave or sine",
                        choices=("sawtooth", "sine")),
        "amplitude": Key(float, 0.348, "d", "base amplitude A", lo=0.0),
        "frequency": Key(float, 1.13, "sqrt(g/d)", "base frequency nu (sawtooth speed 4 A nu)",
                         lo=0.0, lo_open=True),
        "restitution": Key(float, 0.88, "-", "particle-base restitution c_b", lo=0.0, hi=1.0),
    },
    "particle": {
        "restitution": Key(float, 0.91, "-", "particle-particle restitution c", lo=0.0, hi=1.0),
    },
    "wall": {
        "restitution": Key(float, 0.68, "-", "particle-wall restitution c_w", lo=0.0, hi=1.0),
    },
    "run": {
        "seed": Key(int, 1, "-", "random seed (positions and Maxwell velocities)", lo=0),
        "temperature": Key(float, 1.0, "m g d", "temperature of the initial Maxwell velocities",
                           lo=0.0, hi=1e8),
        "equilibrate": Key(float, 100.0, "sqrt(d/g)", "transient before averaging starts", lo=0.0),
        "average": Key(float, 200.0, "sqrt(d/g)", "averaging window t", lo=0.0, lo_open=True),
        "sample_interval": Key(float, 0.1, "sqrt(d/g)",
                               "interval of the uniform-time samples of T and eta",
                               lo=0.0, lo_open=True),
        "blocks": Key(int, 10, "-", "blocks for the statistical errors (beta, maps)",
                      lo=1, hi=100000),
        "checkpoint_interval": Key(float, 600.0, "s (wall clock)",
                                   "hard engine: seconds between checkpoints, 0 = off", lo=0.0),
        "init_height": Key(float, 0.0, "d",
                           "top of the initial fill region, 0 = automatic", lo=0.0),
    },
    "bins": {
        "dr": Key(float, 0.5, "d", "radial bin width of the (r, z) maps", lo=0.0, lo_open=True),
        "dz": Key(float, 0.25, "d", "height bin width of the (r, z) maps", lo=0.0, lo_open=True),
        "zmax": Key(float, 30.0, "d", "top of the maps, z from the mean base height",
                    lo=0.0, lo_open=True),
        "attribution": Key(str, "contact", "-",
                           "hard engine: pair energy binned at the contact point ('contact') or "
                           "half at each centre ('particles', as the soft engine's per-atom power)",
                           choices=("contact", "particles")),
    },
    "hard": {
        "tc": Key(float, 0.0, "sqrt(d/g)", "TC model duration (Luding & McNamara), 0 = off",
                  lo=0.0),
        "tc_clocks": Key(str, "per-kind", "-",
                         "TC clocks: 'per-kind' (a pair collision is elastic after a recent pair "
                         "collision, a wall/base one after a recent wall/base one) or 'shared' "
                         "(any recent collision, the original model)",
                         choices=("per-kind", "shared")),
    },
    # Soft-sphere (LAMMPS) engine only; the hard engine never sees this section.
    "soft": {
        "level": Key(str, None, "-",
                     "stiffness level from potentials/ (overrides tc); see doc/granvib-command.md"),
        "tc": Key(float, 0.01, "sqrt(d/g)",
                  "contact time t_c of every contact (pair, wall, base); sets kn and damping",
                  lo=0.0, lo_open=True),
        "dt_fraction": Key(float, 0.02, "t_c", "timestep dt = dt_fraction * t_c",
                           lo=0.0, hi=0.2, lo_open=True),
        "np": Key(int, 1, "-", "MPI ranks for lmp_granvib", lo=1),
        "maps": Key(bool, True, "-", "bin the (r, z) maps (compute chunk/atom + fix ave/chunk)"),
        "skin": Key(float, 0.3, "d", "neighbour-list skin", lo=0.0, lo_open=True),
        "power_every": Key(int, 0, "steps",
                           "sample the contact power for the maps every this many steps "
                           "(0 = about 10 samples per contact time)", lo=0),
        "fill": Key(float, 0.15, "-", "packing fraction of the random initial placement",
                    lo=0.0, hi=0.3, lo_open=True),
    },
}

HARD_SECTIONS = ("system", "base", "particle", "wall", "run", "bins", "hard")


def _fmt(v: Any) -> str:
    return repr(v) if isinstance(v, str) else str(v).lower() if isinstance(v, bool) else str(v)


def _check_value(where: str, name: str, key: Key, value: Any) -> Any:
    """Type and range check of one value; returns it (ints promoted to float for float keys)."""
    t = key.type
    if t is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{where}: key {name} = {_fmt(value)}: expected a number (float)")
        value = float(value)
        if not math.isfinite(value):
            raise SceneError(f"{where}: key {name} = {value}: must be finite")
    elif t is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise SceneError(f"{where}: key {name} = {_fmt(value)}: expected an integer")
    elif t is bool:
        if not isinstance(value, bool):
            raise SceneError(f"{where}: key {name} = {_fmt(value)}: expected true or false")
    elif t is str:
        if not isinstance(value, str):
            raise SceneError(f"{where}: key {name} = {_fmt(value)}: expected a string")
    if key.choices and value not in key.choices:
        raise SceneError(f"{where}: key {name} = {_fmt(value)}: must be one of "
                         + ", ".join(map(str, key.choices)))
    if t in (int, float):
        if key.lo is not None and (value < key.lo or (key.lo_open and value == key.lo)):
            op = ">" if key.lo_open else ">="
            raise SceneError(f"{where}: key {name} = {value}: must be {op} {key.lo} ({key.doc})")
        if key.hi is not None and value > key.hi:
            raise SceneError(f"{where}: key {name} = {value}: must be <= {key.hi} ({key.doc})")
    return value


def parse_override(text: str) -> tuple[str, str, Any]:
    """'section.key=value' -> (section, key, value); value parsed as a TOML value, else string."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected section.key=value")
    lhs, rhs = text.split("=", 1)
    lhs, rhs = lhs.strip(), rhs.strip()
    if lhs.count(".") != 1:
        raise SceneError(f"--set {text!r}: key must be section.key (e.g. system.particles)")
    section, name = lhs.split(".")
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs  # bare word: a string (e.g. waveform=sine)
    return section, name, value


def validate(raw: dict, where: str = "<scene>") -> dict:
    """Check a raw scene dict and return the full scene (every key, defaults filled in)."""
    full: dict[str, dict[str, Any]] = {}
    for section, value in raw.items():
        if section not in SCHEMA:
            raise SceneError(f"{where}: unknown section [{section}] (known: "
                             + ", ".join(SCHEMA) + ")")
        if not isinstance(value, dict):
            raise SceneError(f"{where}: {section} = {_fmt(value)}: expected a [{section}] table")
    for section, keys in SCHEMA.items():
        given = raw.get(section, {})
        for name in given:
            if name not in keys:
                raise SceneError(f"{where}: unknown key {section}.{name} (known in [{section}]: "
                                 + ", ".join(keys) + ")")
        full[section] = {}
        for name, key in keys.items():
            if name in given:
                full[section][name] = _check_value(where, f"{section}.{name}", key, given[name])
            else:
                full[section][name] = key.default
    _check_scene(full, where)
    return full


def _check_scene(s: dict, where: str) -> None:
    """Cross-key checks: impossible scenes."""
    R = s["system"]["radius"]
    N = s["system"]["particles"]
    zmax = s["bins"]["zmax"]
    if s["bins"]["dr"] > R:
        raise SceneError(f"{where}: key bins.dr = {s['bins']['dr']}: larger than the cylinder "
                         f"radius system.radius = {R}")
    if s["bins"]["dz"] > zmax:
        raise SceneError(f"{where}: key bins.dz = {s['bins']['dz']}: larger than bins.zmax = "
                         f"{zmax}")
    if s["run"]["sample_interval"] > s["run"]["average"]:
        raise SceneError(f"{where}: key run.sample_interval = {s['run']['sample_interval']}: "
                         f"longer than the averaging window run.average = {s['run']['average']}")
    # a cross-section that cannot hold one sphere in a plane is fine (tall cylinder), but the
    # spheres must fit side by side at least once: R - d/2 >= 0 is checked by the schema.
    if N > 10_000_000:
        raise SceneError(f"{where}: key system.particles = {N}: more than 1e7 spheres")
    level = s["soft"]["level"]
    if level is not None and not level.strip():
        raise SceneError(f"{where}: key soft.level = '': empty level name")


def read_toml(path: Path, what: str, error: type) -> dict:
    """A TOML file as a dict; a missing file or bad TOML raises `error` naming the file."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise error(f"{path}: no such {what} file") from None
    except tomllib.TOMLDecodeError as e:
        raise error(f"{path}: not valid TOML: {e}") from None


def load(path: str | Path, overrides: list[str] | tuple = ()) -> dict:
    """Read and validate a scene file, applying 'section.key=value' overrides in order."""
    path = Path(path)
    where = str(path)
    raw = read_toml(path, "scene", SceneError)
    raw = apply_overrides(raw, overrides, where)
    scene = validate(raw, where)
    scene["_meta"] = {"file": str(path.resolve()), "overrides": list(overrides),
                      "explicit": explicit_keys(raw)}
    return scene


def apply_overrides(raw: dict, overrides, where: str = "<scene>") -> dict:
    raw = copy.deepcopy(raw)
    for text in overrides:
        section, name, value = parse_override(text)
        if section not in SCHEMA:
            raise SceneError(f"{where}: --set {text}: unknown section [{section}]")
        if name not in SCHEMA[section]:
            raise SceneError(f"{where}: --set {text}: unknown key {section}.{name} "
                             f"(known in [{section}]: " + ", ".join(SCHEMA[section]) + ")")
        if SCHEMA[section][name].type is str and not isinstance(value, str):
            value = text.split("=", 1)[1].strip()   # e.g. --set soft.level=1e-3 -> "1e-3"
        raw.setdefault(section, {})[name] = value
    return raw


def explicit_keys(raw: dict) -> dict:
    return {s: dict(v) for s, v in raw.items() if isinstance(v, dict)}


def to_toml(sections: dict, header: str = "") -> str:
    """Serialise a {section: {key: scalar}} dict as TOML (scalars only; None values skipped)."""
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for section, keys in sections.items():
        if section.startswith("_"):
            continue
        items = [(k, v) for k, v in keys.items() if v is not None]
        if not items:
            continue
        lines.append(f"[{section}]")
        for k, v in items:
            if isinstance(v, bool):
                lines.append(f"{k} = {'true' if v else 'false'}")
            elif isinstance(v, str):
                lines.append(f'{k} = "{v}"')
            elif isinstance(v, float):
                lines.append(f"{k} = {v!r}")
            else:
                lines.append(f"{k} = {v}")
        lines.append("")
    return "\n".join(lines) + "\n"


def hard_scene_text(scene: dict) -> str:
    """The scene as the hard engine reads it: only its sections, only the keys the user gave
    (file + overrides), so the engine applies its own documented defaults for the rest."""
    explicit = scene.get("_meta", {}).get("explicit")
    src = explicit if explicit is not None else scene
    sections = {s: {k: scene[s][k] for k in src.get(s, {})} for s in HARD_SECTIONS if s in src}
    meta = scene.get("_meta", {})
    head = (f"resolved by granvib from {meta.get('file', '?')}"
            + (f" with --set {' '.join(meta['overrides'])}" if meta.get("overrides") else ""))
    return to_toml(sections, head)


def full_scene_text(scene: dict) -> str:
    meta = scene.get("_meta", {})
    head = (f"full resolved scene (defaults filled in) from {meta.get('file', '?')}"
            + (f" with --set {' '.join(meta['overrides'])}" if meta.get("overrides") else ""))
    return to_toml({s: scene[s] for s in SCHEMA}, head)


def get(scene: dict, dotted: str) -> Any:
    section, name = dotted.split(".")
    return scene[section][name]


def averaging_window(scene: dict) -> dict:
    """The averaging window both engines use: whole base periods.

    The energy flows are locked to the base phase (the pair transfer par -> perp happens mostly
    while the base drives the bed, and reverses higher up in free flight), so a window or block
    that ends mid-period biases beta and aliases the block errors. The window is `blocks' blocks
    of kb = round(average nu / blocks') whole periods (blocks' = min(blocks, round(average nu)),
    at least 1 period each), starting at the first block boundary (a multiple of the block length
    from t = 0) not before `equilibrate`. The same rule is in tools/edmd/scene.cpp
    (Scene::window); the hard engine's summary.json reports t_start, t_end and block.
    """
    nu = scene["base"]["frequency"]
    run = scene["run"]
    n = run["average"] * nu
    half_up = lambda x: math.floor(x + 0.5)    # as C++ llround for x >= 0 (not round-half-even)
    blocks = min(run["blocks"], max(1, half_up(n)))
    kb = max(1, half_up(n / blocks))
    block = kb / nu
    j0 = math.ceil(run["equilibrate"] / block - 1e-9)
    return {"start": j0 * block, "end": (j0 + blocks) * block, "block": block, "blocks": blocks,
            "periods_per_block": kb, "start_blocks": j0, "period": 1.0 / nu}


def base_speed(scene: dict) -> float:
    """|v_b| = 4 A nu for the sawtooth, 2 pi A nu (peak) for the sine."""
    b = scene["base"]
    k = 4.0 if b["waveform"] == "sawtooth" else 2.0 * math.pi
    return k * b["amplitude"] * b["frequency"]


def describe() -> str:
    out = []
    for section, keys in SCHEMA.items():
        out.append(f"[{section}]" + ("   (soft engine only)" if section == "soft" else ""))
        for name, k in keys.items():
            rng = []
            if k.lo is not None:
                rng.append(f"{'>' if k.lo_open else '>='} {k.lo}")
            if k.hi is not None:
                rng.append(f"<= {k.hi}")
            if k.choices:
                rng.append("|".join(k.choices))
            d = "none" if k.default is None else _fmt(k.default)
            out.append(f"  {name:16s} {k.type.__name__:5s} default {d:10s} [{k.unit}] "
                       f"{k.doc}" + (f" ({', '.join(rng)})" if rng else ""))
    return "\n".join(out)
