"""Scenes: small TOML files describing one vibrofluidized bed, read by both engines.

A scene has the sections and keys of the hard-sphere engine plus a ``[soft]`` section for the
LAMMPS (soft-sphere) engine. Units: d = m = g = 1 (lengths in d, times in sqrt(d/g), energies in
m g d). Every key, its type, default, bounds, unit and help is in ``scene_schema.toml`` (next to
this file), the one schema the hard engine's parser is also generated from; ``SCHEMA`` is that
file read here, and ``granvib keys`` (``describe()``) prints it.

    scene = load("examples/scenes/headline.toml", overrides=["system.particles=700"])
    scene["system"]["particles"]  -> 700

Errors (unknown section or key, wrong type, out of range, impossible scene) raise
``SceneError`` with a message naming the file, the key and the value. The hard engine also
checks its own limits across keys (base speed, initial fill, number of bins) when it runs.
"""
from __future__ import annotations

import copy
import functools
import json
import math
import os
import subprocess
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SCHEMA_FILE = Path(__file__).with_name("scene_schema.toml")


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
    hi_open: bool = False         # upper bound exclusive
    max_key: str | None = None    # "section.key" whose value this one must not exceed
    field: str | None = None      # the hard engine's Scene member (None for [soft])


_TYPES = {"int": int, "float": float, "string": str, "bool": bool}


def read_schema(path: Path = SCHEMA_FILE, lists: bool = False) -> dict[str, dict[str, Key]]:
    """The scene schema file as {section: {name: Key}}, in its order: the scalar sections, or
    with `lists` the arrays of tables ([[species]], [[species_pair]]: their entries' fields)."""
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    out: dict[str, dict[str, Key]] = {}
    for section, keys in raw.items():
        if any(k.get("list", False) for k in keys.values()) != lists:
            continue
        out[section] = {}
        for name, k in keys.items():
            out[section][name] = Key(
                type=_TYPES[k["type"]], default=k.get("default"), unit=k["unit"], doc=k["help"],
                lo=k.get("min"), hi=k.get("max"), lo_open=k.get("min_open", False),
                choices=tuple(k["choices"]) if "choices" in k else None,
                hi_open=k.get("max_open", False), max_key=k.get("max_key"),
                field=None if section == "soft" else k.get("field", name))
    return out


SCHEMA: dict[str, dict[str, Key]] = read_schema()
# the arrays of tables: [[species]] (name, count, diameter, mass) and [[species_pair]]
LISTS: dict[str, dict[str, Key]] = read_schema(lists=True)
_REQUIRED = {"species": ("name", "count"), "species_pair": ("a", "b")}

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
        if key.hi is not None and (value > key.hi or (key.hi_open and value == key.hi)):
            op = "<" if key.hi_open else "<="
            raise SceneError(f"{where}: key {name} = {value}: must be {op} {key.hi} ({key.doc})")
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
    full: dict[str, Any] = {}
    for section, value in raw.items():
        if section in LISTS:
            if not isinstance(value, list) or not all(isinstance(e, dict) for e in value):
                raise SceneError(f"{where}: [{section}] must be an array of tables, "
                                 f"[[{section}]]")
            continue
        if section not in SCHEMA:
            raise SceneError(f"{where}: unknown section [{section}] (known: "
                             + ", ".join(list(SCHEMA) + list(LISTS)) + ")")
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
    for section, fields in LISTS.items():
        full[section] = []
        for n, entry in enumerate(raw.get(section, []), 1):
            at = f"[[{section}]] {n}"
            out = {}
            for name in entry:
                if name not in fields:
                    raise SceneError(f"{where}: {at}: unknown field {name} (known: "
                                     + ", ".join(fields) + ")")
            for name, key in fields.items():
                if name in entry:
                    out[name] = _check_value(where, f"{at}: {name}", key, entry[name])
                elif name in _REQUIRED[section]:
                    raise SceneError(f"{where}: {at}: {name} missing ({key.doc})")
                else:
                    out[name] = key.default
            full[section].append(out)
    _check_species(full, raw, where)
    _check_scene(full, where)
    return full


def _check_species(s: dict, raw: dict, where: str) -> None:
    """[[species]] and [[species_pair]]: names, units, counts (the hard engine's rules,
    tools/edmd/scene.cpp); the defaults filled in (mass = diameter^3)."""
    names = []
    for n, e in enumerate(s["species"], 1):
        at = f"{where}: [[species]] {n}: "
        if not e["name"] or not all(c.isalnum() or c in "_-" for c in e["name"]):
            raise SceneError(at + f"name = {e['name']!r}: letters, digits, _ and - only "
                             "(it names output keys and files)")
        if e["name"] in names:
            raise SceneError(at + f"name = {e['name']!r}: given twice")
        names.append(e["name"])
        if e["mass"] is None:
            e["mass"] = e["diameter"] ** 3
        if n == 1 and (e["diameter"] != 1.0 or e["mass"] != 1.0):
            raise SceneError(at + f"diameter = {e['diameter']}, mass = {e['mass']}: the first "
                             "species sets the units d = m = 1 (give it diameter = 1 and "
                             "mass = 1, and the others relative to it)")
    if s["species"]:
        total = sum(e["count"] for e in s["species"])
        if "particles" not in raw.get("system", {}):
            s["system"]["particles"] = total
        elif s["system"]["particles"] != total:
            raise SceneError(f"{where}: key system.particles = {s['system']['particles']}: must "
                             f"equal the [[species]] counts' sum {total} (or be left out)")
    seen = []
    for n, e in enumerate(s["species_pair"], 1):
        at = f"{where}: [[species_pair]] {n}: "
        for f in ("a", "b"):
            if e[f] not in names:
                raise SceneError(at + f"{f} = {e[f]!r}: not a [[species]] name")
        pair = frozenset((e["a"], e["b"]))
        if pair in seen:
            raise SceneError(at + f"the pair {e['a']}, {e['b']} given twice")
        seen.append(pair)


def is_rough(scene: dict) -> bool:
    """Any rough contact (friction > 0 and tangential restitution > -1): pairs, wall or base."""
    def rough(mu, b0):
        return mu is not None and b0 is not None and mu > 0.0 and b0 > -1.0
    p = scene["particle"]
    if rough(p["friction"], p["tangential_restitution"]):
        return True
    for e in scene.get("species_pair", []):
        if rough(p["friction"] if e["friction"] is None else e["friction"],
                 p["tangential_restitution"] if e["tangential_restitution"] is None
                 else e["tangential_restitution"]):
            return True
    w = scene["wall"]
    if scene["system"]["geometry"] != "periodic" and rough(w["friction"],
                                                           w["tangential_restitution"]):
        return True
    b = scene["base"]
    return rough(b["friction"], b["tangential_restitution"])


def is_polydisperse(scene: dict) -> bool:
    return any(e["diameter"] != 1.0 or e["mass"] != 1.0 for e in scene.get("species", []))


def _check_scene(s: dict, where: str) -> None:
    """Checks across keys: a key that must not exceed another (schema max_key)."""
    for section, keys in SCHEMA.items():
        for name, key in keys.items():
            if key.max_key is None:
                continue
            other_section, other = key.max_key.split(".")
            limit = s[other_section][other]
            if s[section][name] > limit:
                raise SceneError(f"{where}: key {section}.{name} = {s[section][name]}: must not "
                                 f"exceed {key.max_key} = {limit}")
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


def flatten(d: dict, prefix: str = "") -> dict:
    """{section: {key: v}} (or nested deeper) -> {"section.key": v}."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def value_text(v) -> str:
    """A value as the right-hand side of an override (section.key=TEXT)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return v
    return repr(v) if isinstance(v, float) else str(v)


def overrides(values: dict) -> list[str]:
    """{"section.key": v} -> ["section.key=v", ...], the form load() applies."""
    return [f"{k}={value_text(v)}" for k, v in values.items()]


def apply_overrides(raw: dict, overrides, where: str = "<scene>") -> dict:
    raw = copy.deepcopy(raw)
    for text in overrides:
        section, name, value = parse_override(text)
        if section in LISTS:
            raise SceneError(f"{where}: --set {text}: [[{section}]] entries are given in the "
                             "scene file, not by --set")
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
        if isinstance(keys, list):    # an array of tables
            for entry in keys:
                lines.append(f"[[{section}]]")
                lines += [f"{k} = {_literal(v)}" for k, v in entry.items() if v is not None]
                lines.append("")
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


def _literal(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v) if isinstance(v, float) else str(v)


def hard_scene_text(scene: dict) -> str:
    """The scene as the hard engine reads it: only its sections, only the keys the user gave
    (file + overrides), so the engine applies its own documented defaults for the rest."""
    explicit = scene.get("_meta", {}).get("explicit")
    src = explicit if explicit is not None else scene
    sections = {s: {k: scene[s][k] for k in src.get(s, {})} for s in HARD_SECTIONS if s in src}
    sections.update({s: scene[s] for s in LISTS if scene.get(s)})
    meta = scene.get("_meta", {})
    head = (f"resolved by granvib from {meta.get('file', '?')}"
            + (f" with --set {' '.join(meta['overrides'])}" if meta.get("overrides") else ""))
    return to_toml(sections, head)


def full_scene_text(scene: dict) -> str:
    meta = scene.get("_meta", {})
    head = (f"full resolved scene (defaults filled in) from {meta.get('file', '?')}"
            + (f" with --set {' '.join(meta['overrides'])}" if meta.get("overrides") else ""))
    return to_toml({s: scene[s] for s in list(SCHEMA) + list(LISTS) if s in scene}, head)


def get(scene: dict, dotted: str) -> Any:
    section, name = dotted.split(".")
    return scene[section][name]


def scene_tool() -> Path:
    """granvib-scene (the hard engine's scene parser as a command): $GRANVIB_SCENE, else
    <build>/bin/granvib-scene."""
    env = os.environ.get("GRANVIB_SCENE")
    if env:
        return Path(env)
    from . import build_dir
    return build_dir() / "bin" / "granvib-scene"


@functools.lru_cache(maxsize=256)
def _derived(text: str) -> dict:
    exe = scene_tool()
    if not exe.exists():
        raise SceneError(f"{exe}: granvib-scene not built (run tools/build.sh, or set "
                         "GRANVIB_SCENE)")
    p = subprocess.run([str(exe), "-"], input=text, capture_output=True, text=True, timeout=60)
    if p.returncode != 0:
        raise SceneError(p.stderr.strip() or f"{exe}: exit {p.returncode}")
    return json.loads(p.stdout)


def derived(scene: dict, keys: dict[str, tuple[str, ...]] | None = None) -> dict:
    """What the hard engine's parser derives from the scene (granvib-scene): "window",
    "base_speed", "soft_contact". With `keys` ({section: names}), only those keys are passed
    (the rest at their defaults)."""
    sections = keys if keys is not None else {s: tuple(SCHEMA[s]) for s in SCHEMA}
    chosen = {s: {k: scene[s][k] for k in names} for s, names in sections.items()}
    if keys is None:
        chosen.update({s: scene[s] for s in LISTS if scene.get(s)})
    return copy.deepcopy(_derived(to_toml(chosen)))


def averaging_window(scene: dict) -> dict:
    """The averaging window both engines use: whole base periods, the hard engine's rule
    (Scene::window in tools/edmd/scene.cpp, asked of granvib-scene).

    The energy flows are locked to the base phase (the pair transfer par -> perp happens mostly
    while the base drives the bed, and reverses higher up in free flight), so a window or block
    that ends mid-period biases beta and aliases the block errors. The window is `blocks' blocks
    of kb = round(average nu / blocks') whole periods (blocks' = min(blocks, round(average nu)),
    at least 1 period each), starting at the first block boundary (a multiple of the block length
    from t = 0) not before `equilibrate`; the hard engine's summary.json reports t_start, t_end
    and block. Keys: start, end, block, blocks, periods_per_block, start_blocks, period.
    """
    return derived(scene, {"base": ("waveform", "amplitude", "frequency"),
                           "run": ("equilibrate", "average", "blocks", "sample_interval")}
                   )["window"]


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
                rng.append(f"{'<' if k.hi_open else '<='} {k.hi}")
            if k.max_key:
                rng.append(f"<= {k.max_key}")
            if k.choices:
                rng.append("|".join(k.choices))
            d = "none" if k.default is None else _fmt(k.default)
            out.append(f"  {name:16s} {k.type.__name__:5s} default {d:10s} [{k.unit}] "
                       f"{k.doc}" + (f" ({', '.join(rng)})" if rng else ""))
    for section, keys in LISTS.items():
        out.append(f"[[{section}]]   (an array of tables: one entry per {section.replace('_', ' ')})")
        for name, k in keys.items():
            d = "none" if k.default is None else _fmt(k.default)
            out.append(f"  {name:16s} {k.type.__name__:5s} default {d:10s} [{k.unit}] {k.doc}")
    return "\n".join(out)
