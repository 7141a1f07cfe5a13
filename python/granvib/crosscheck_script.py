"""`granvib crosscheck`: reading the user's LAMMPS script, and refusing what the hard engine cannot
follow (each with its own message naming the command, exit code 2).

The script is read as LAMMPS reads it, in order: comments (# outside quotes), continuation
lines (&), quotes, `include` files (relative to the script's folder), and variable substitution
(${name}, $x, $(expression)) for `index`, `string`, `equal` and `loop`-free scripts: `-var NAME
VALUE` (--var) sets index variables first, as on LAMMPS' command line; an `equal` variable is
evaluated when it is used if its formula is plain arithmetic of numbers and other such variables
(anything else, e.g. thermo keywords, stays unknown: a command whose arguments the crosscheck
needs then is refused by name). Control flow (`jump`, `label`, `next`, `if`) is refused: the
commands must be read in the order they run.

analyze(commands) returns the bed's description (the spec) or raises Refusal.
"""
from __future__ import annotations

import math
import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path


class Refusal(ValueError):
    """A script the crosscheck cannot follow exactly; the message names the command and why."""


@dataclass
class Command:
    file: str
    line: int
    words: list            # after substitution (None where a value is unknown)
    text: str              # the line after substitution, for messages
    end: int = 0           # its last line (continuation lines)

    @property
    def name(self) -> str:
        return self.words[0] if self.words else ""

    def where(self) -> str:
        return f"{self.file}:{self.line}: `{self.text}`"


# ------------------------------------------------------------------------------------------
# reading
# ------------------------------------------------------------------------------------------
def _strip_comment(line: str) -> str:
    q = None
    for i, ch in enumerate(line):
        if q:
            if ch == q:
                q = None
        elif ch in "\"'":
            q = ch
        elif ch == "#":
            return line[:i]
    return line


_SAFE = re.compile(r"^[0-9eE+\-*/^().\s]*$")
_FUNCS = {"sqrt": math.sqrt, "exp": math.exp, "ln": math.log, "log": math.log10,
          "abs": abs, "sin": math.sin, "cos": math.cos, "tan": math.tan, "floor": math.floor,
          "ceil": math.ceil, "round": round, "PI": math.pi}


def _evaluate(expr: str):
    """An `equal` formula of numbers, + - * / ^ ( ) and a few math functions -> float, or None."""
    e = expr.strip()
    if not e:
        return None
    check = re.sub(r"\b(sqrt|exp|ln|log|abs|sin|cos|tan|floor|ceil|round|PI)\b", "", e)
    if not _SAFE.match(check):
        return None
    try:
        v = eval(e.replace("^", "**"), {"__builtins__": {}}, _FUNCS)   # noqa: S307 (checked)
        return float(v)
    except Exception:      # noqa: BLE001 (a formula LAMMPS may accept and we do not)
        return None


def _num(v: float) -> str:
    if float(v).is_integer() and abs(v) < 1e15:
        return str(int(v))
    return repr(float(v))


class Reader:
    def __init__(self, variables: dict[str, str] | None = None):
        self.vars: dict[str, tuple[str, str]] = {}     # name -> (style, value or formula)
        for k, v in (variables or {}).items():
            self.vars[k] = ("index", str(v))
        self.commands: list[Command] = []

    def value(self, name: str):
        if name not in self.vars:
            return None
        style, v = self.vars[name]
        if style == "equal":
            sub = self.substitute(v, formula=True)
            if sub is None:
                return None
            x = _evaluate(sub)
            return None if x is None else _num(x)
        return v

    def substitute(self, s: str, formula: bool = False):
        """${name}, $x and $(expr) outside quotes; v_name in a formula. None if unknown."""
        out, i, q = [], 0, None
        while i < len(s):
            ch = s[i]
            if q:
                out.append(ch)
                if ch == q:
                    q = None
                i += 1
                continue
            if ch in "\"'":
                q = ch
                out.append(ch)
                i += 1
                continue
            if ch == "$" and i + 1 < len(s):
                if s[i + 1] == "{":
                    j = s.find("}", i)
                    name = s[i + 2:j]
                    v = self.value(name)
                    i = j + 1
                elif s[i + 1] == "(":
                    depth, j = 0, i + 1
                    while j < len(s):
                        depth += {"(": 1, ")": -1}.get(s[j], 0)
                        if depth == 0:
                            break
                        j += 1
                    inner = s[i + 2:j].split(":")[0]
                    sub = self.substitute(inner, formula=True)
                    x = None if sub is None else _evaluate(sub)
                    v = None if x is None else _num(x)
                    i = j + 1
                else:
                    v = self.value(s[i + 1])
                    i += 2
                if v is None:
                    return None
                out.append(v)
                continue
            out.append(ch)
            i += 1
        r = "".join(out)
        if formula:
            def rep(m):
                v = self.value(m.group(1))
                if v is None:
                    raise KeyError(m.group(1))
                return f"({v})"
            try:
                r = re.sub(r"\bv_(\w+)", rep, r)
            except KeyError:
                return None
        return r

    def read(self, path: Path, base: Path) -> None:
        text = Path(path).read_text(errors="replace").splitlines()
        i = 0
        while i < len(text):
            lineno = i + 1
            line = text[i]
            i += 1
            while line.rstrip().endswith("&") and i < len(text):
                line = line.rstrip()[:-1] + " " + text[i]
                i += 1
            line = _strip_comment(line).strip()
            if not line:
                continue
            sub = self.substitute(line)
            shown = sub if sub is not None else line
            try:
                words = shlex.split(shown, posix=True)
            except ValueError:
                words = shown.split()
            if sub is None:     # keep the words we can; unknown ones as None
                words = []
                for w in line.split():
                    ws = self.substitute(w)
                    words.append(ws)
            cmd = Command(str(path), lineno, words, shown, i)
            self.commands.append(cmd)
            name = words[0] if words else ""
            if name == "variable" and len(words) >= 3 and words[1] is not None:
                vname, style = words[1], words[2]
                rest = line.split(None, 3)[3] if len(line.split(None, 3)) > 3 else ""
                if style == "index":
                    if vname not in self.vars:
                        self.vars[vname] = ("index", words[3] if len(words) > 3 else "")
                elif style == "string":
                    self.vars[vname] = ("string", words[3] if len(words) > 3 else "")
                elif style == "equal":
                    formula = rest.strip()
                    if len(formula) >= 2 and formula[0] == formula[-1] and formula[0] in "\"'":
                        formula = formula[1:-1]
                    self.vars[vname] = ("equal", formula)
                elif style == "delete":
                    self.vars.pop(vname, None)
                else:
                    self.vars[vname] = (style, "")      # unknown value
            elif name in ("jump", "label", "next", "if"):
                raise Refusal(f"{cmd.where()}: `{name}` (control flow): the crosscheck reads the "
                              "script's commands in the order they run and does not follow "
                              "loops or conditions; unroll them")
            elif name == "include":
                if len(words) < 2 or words[1] is None:
                    raise Refusal(f"{cmd.where()}: include of a file whose name is not known "
                                  "before the run")
                f = Path(words[1])
                f = f if f.is_absolute() else base / f
                if not f.exists():
                    raise Refusal(f"{cmd.where()}: included file {f} does not exist (give "
                                  "its folder with --var, e.g. --var potdir ...)")
                self.read(f, base)


def read_script(path: str | Path, variables: dict[str, str] | None = None) -> list[Command]:
    """The script's commands in order, includes expanded, variables substituted."""
    path = Path(path)
    r = Reader(variables)
    r.read(path, path.resolve().parent)
    return r.commands


# ------------------------------------------------------------------------------------------
# what the hard engine can follow
# ------------------------------------------------------------------------------------------
INTEGRATORS = {"nve", "nve/sphere"}
HARMLESS_FIXES = {"ave/time", "ave/chunk", "ave/histo", "ave/histo/weight", "ave/atom",
                  "ave/correlate", "ave/correlate/long", "print", "vector", "store/state",
                  "balance", "halt", "GRANVIB_PAIRFORCE"}
FORCE_FIXES = {"addforce", "aveforce", "setforce", "viscous", "spring", "spring/self",
               "spring/chunk", "spring/couple", "spring/rg", "langevin", "efield", "lineforce",
               "planeforce", "momentum", "recenter", "drag", "heat", "smd", "tmd", "external",
               "nvt", "npt", "nph", "temp/berendsen", "temp/rescale", "temp/csvr", "temp/csld",
               "freeze", "move", "rigid", "rigid/small", "nve/limit", "nve/noforce", "dt/reset",
               "gld", "gle", "shake", "rattle", "oneway", "restrain", "nvt/sphere",
               "npt/sphere", "nph/sphere", "langevin/spin", "wall/gran", "wall/gran/region"}
INSERT_FIXES = {"pour", "deposit", "evaporate", "gcmc"}
GRAN_PAIRS = {"gran/hooke", "gran/hooke/history", "gran/hertz/history", "granular"}
BOND_COMMANDS = {"bond_style", "bond_coeff", "angle_style", "angle_coeff", "dihedral_style",
                 "improper_style", "create_bonds", "special_bonds"}
WINDOW_CHANGES = {"velocity", "set", "displace_atoms", "create_atoms", "delete_atoms",
                  "change_box", "timestep", "minimize", "read_data", "read_dump", "read_restart",
                  "replicate", "region_move", "reset_timestep", "fix_modify", "pair_style",
                  "pair_coeff", "atom_modify", "create_box"}


def _f(cmd: Command, k: int, what: str) -> float:
    try:
        w = cmd.words[k]
    except IndexError:
        raise Refusal(f"{cmd.where()}: no {what} (argument {k})") from None
    if w is None:
        raise Refusal(f"{cmd.where()}: {what} is not known before the run (a variable the "
                      "crosscheck cannot evaluate); give it as a number or an index/equal "
                      "variable of numbers")
    try:
        return float(w)
    except ValueError:
        raise Refusal(f"{cmd.where()}: {what} = {w!r} is not a number") from None


def _keywords(cmd: Command, start: int) -> dict[str, list]:
    kw, k = {}, start
    while k < len(cmd.words):
        kw.setdefault(cmd.words[k], []).append(k)
        k += 1
    return kw


def parse_base(cmd: Command) -> dict:
    w = cmd.words
    b = {"id": w[1], "group": w[2], "amplitude": _f(cmd, 4, "the amplitude A"),
         "frequency": _f(cmd, 5, "the frequency nu"), "restitution": _f(cmd, 6, "c_b"),
         "kn": _f(cmd, 7, "k_n of the base"), "waveform": "sawtooth", "z0": 0.0, "phase": 0.0}
    k = 8
    while k < len(w):
        key = w[k]
        if k + 1 >= len(w):
            raise Refusal(f"{cmd.where()}: keyword {key} without a value")
        if key == "waveform":
            b["waveform"] = w[k + 1]
        elif key == "z0":
            b["z0"] = _f(cmd, k + 1, "z0")
        elif key == "phase":
            b["phase"] = _f(cmd, k + 1, "the phase")
        elif key == "tangential":
            b["tangential"] = _tangential_keyword(cmd, k, "fix granvib/base")
            k += 4
            continue
        else:
            raise Refusal(f"{cmd.where()}: keyword {key} of fix granvib/base: the crosscheck "
                          "knows waveform, z0, phase and tangential")
        k += 2
    if b["waveform"] not in ("sawtooth", "sine"):
        raise Refusal(f"{cmd.where()}: waveform {b['waveform']}: the hard engine's base is "
                      "sawtooth or sine")
    return b


def _tangential_keyword(cmd: Command, k: int, what: str) -> dict:
    """`tangential kt gamma_t mu` of fix granvib/base or granvib/wall (F_t = -(k_t xi +
    m_i gamma_t u), capped at mu |F_n|)."""
    if k + 3 >= len(cmd.words):
        raise Refusal(f"{cmd.where()}: keyword tangential of {what} needs kt gamma_t mu")
    return {"kt": _f(cmd, k + 1, "kt of keyword tangential"),
            "gamma_t": _f(cmd, k + 2, "gamma_t of keyword tangential"),
            "mu": _f(cmd, k + 3, "mu of keyword tangential")}


def parse_wall(cmd: Command) -> dict:
    w = cmd.words
    d = {"id": w[1], "group": w[2], "radius": _f(cmd, 4, "the radius R"),
         "restitution": _f(cmd, 5, "c_w"), "kn": _f(cmd, 6, "k_n of the wall"),
         "center": (0.0, 0.0)}
    k = 7
    while k < len(w):
        if w[k] == "center":
            d["center"] = (_f(cmd, k + 1, "the centre x"), _f(cmd, k + 2, "the centre y"))
            k += 3
        elif w[k] == "tangential":
            d["tangential"] = _tangential_keyword(cmd, k, "fix granvib/wall")
            k += 4
        else:
            raise Refusal(f"{cmd.where()}: keyword {w[k]} of fix granvib/wall: the scene "
                          "schema's wall is a cylinder of radius R about a vertical axis")
    return d


def parse_gravity(cmd: Command) -> float:
    w = cmd.words
    if len(w) < 6:
        raise Refusal(f"{cmd.where()}: fix gravity needs a magnitude and a direction")
    if w[4] is None or str(w[4]).startswith("v_"):
        raise Refusal(f"{cmd.where()}: fix gravity with a variable magnitude {w[4]}: "
                      "time-dependent gravity; the hard engine's gravity is constant")
    g = _f(cmd, 4, "the gravity magnitude")
    style = w[5]
    if any(x is None or str(x).startswith("v_") for x in w[6:]):
        raise Refusal(f"{cmd.where()}: fix gravity with a variable direction: time-dependent "
                      "gravity; the hard engine's gravity is constant along -z")
    if style == "vector":
        x, y, z = (_f(cmd, k, "the direction") for k in (6, 7, 8))
        n = math.sqrt(x * x + y * y + z * z)
        if n == 0 or abs(x) > 1e-12 * n or abs(y) > 1e-12 * n or z > 0:
            raise Refusal(f"{cmd.where()}: gravity along ({x:g}, {y:g}, {z:g}): the hard "
                          "engine's gravity points along -z")
    elif style == "spherical":
        theta = _f(cmd, 7, "theta")
        if abs(theta - 180.0) > 1e-12:
            raise Refusal(f"{cmd.where()}: gravity spherical with theta = {theta:g}: the hard "
                          "engine's gravity points along -z (theta = 180)")
    else:
        raise Refusal(f"{cmd.where()}: gravity style {style}: the hard engine's gravity points "
                      "along -z (use vector 0 0 -1)")
    return g


def parse_ledger(cmd: Command) -> dict:
    w = cmd.words
    d = {"id": w[1], "group": w[2], "base": None, "wall": None, "power": None}
    k = 4
    while k + 1 < len(w):
        if w[k] in ("base", "wall", "power"):
            d[w[k]] = w[k + 1]
        k += 2
    return d


def _null(cmd: Command, k: int, what: str):
    """A number, or None for NULL (LAMMPS' default)."""
    if k < len(cmd.words) and cmd.words[k] == "NULL":
        return None
    return _f(cmd, k, what)


def type_matches(pattern: str, t: int) -> bool:
    """Whether atom type t is in a pair_coeff type pattern (n, *, n*, *m, n*m)."""
    pattern = str(pattern)
    if "*" not in pattern:
        return int(pattern) == t
    lo, hi = pattern.split("*", 1)
    return (not lo or t >= int(lo)) and (not hi or t <= int(hi))


def parse_pair(style_cmd: Command, coeff_cmds: list[Command]) -> dict:
    """The pair contact, per pair_coeff line: its normal model, whether the spring-dashpot
    relation gives its restitution exactly (k_n, gamma_n), its tangential model (k_t, gamma_t
    and mu: F_t = -(k_t xi + m_eff gamma_t u) capped at mu |F_n|) and whether the tangential
    relation gives its beta_0 exactly; the lines to reproduce it; the refusals (rolling and
    twisting resistance, cohesion). The top-level kn, gamma_n, exact are those of the first
    line (for the sampling cadence); crosscheck_contact evaluates each pair of types."""
    w = style_cmd.words
    style = w[1]
    if style not in GRAN_PAIRS:
        if style.startswith("gran") or style == "hybrid" or style.startswith("hybrid"):
            raise Refusal(f"{style_cmd.where()}: pair_style {style}: the crosscheck knows "
                          "gran/hooke, gran/hooke/history, gran/hertz/history and granular")
        raise Refusal(f"{style_cmd.where()}: pair_style {style}: not a granular contact; the "
                      "hard engine's spheres interact only by collisions")
    if not coeff_cmds:
        raise Refusal(f"{style_cmd.where()}: no pair_coeff line")
    out = {"style": style, "lines": [style_cmd.text] + [c.text for c in coeff_cmds],
           "exact": False}
    if style in ("gran/hooke", "gran/hooke/history", "gran/hertz/history"):
        if len(coeff_cmds) != 1 or len(coeff_cmds[0].words) > 3:
            raise Refusal(f"{coeff_cmds[-1].where()}: pair_style {style} takes one pair_coeff "
                          "* * (its coefficients are the pair_style's)")
        kn = _f(style_cmd, 2, "kn")
        kt = _null(style_cmd, 3, "kt")
        gn = _f(style_cmd, 4, "gamma_n")
        gt = _null(style_cmd, 5, "gamma_t")
        xmu = _f(style_cmd, 6, "xmu")
        dampflag = _f(style_cmd, 7, "dampflag")
        kt = 2.0 / 7.0 * kn if kt is None else kt
        gt = 0.5 * gn if gt is None else gt
        if dampflag == 0:
            gt = 0.0
        if style == "gran/hooke":      # no tangential history: a viscous tangential force only
            kt = 0.0
        limit = "limit_damping" in w[8:]
        hertz = "hertz" in style
        entry = {"I": "*", "J": "*", "line": coeff_cmds[0].where(), "model": style,
                 "kn": kn, "gamma_n": gn, "gamma_n_per_mass": True,
                 "normal_exact": not hertz and not limit,
                 "kt": kt, "gamma_t": gt, "mu": xmu,
                 "tangential": "history" if style != "gran/hooke" else "viscous",
                 "tangential_exact": not hertz and not limit}
        out.update(kn=kn, gamma_n=gn, model="hertz" if hertz else "hooke", limit_damping=limit,
                   exact=entry["normal_exact"], entries=[entry])
        return out
    # pair granular: pair_coeff I J MODEL args [damping D] [tangential T args] [rolling ...]
    entries = [_granular_coeff(c) for c in coeff_cmds]
    first = entries[0]
    out.update(model=first["model"], params=first["params"], damping=first["damping"],
               tangential=first["tangential"], limit_damping=first["limit_damping"],
               entries=entries)
    if first["normal_exact"]:
        out.update(kn=first["kn"], gamma_n=first["gamma_n"] if first["gamma_n_per_mass"]
                   else first["gamma_n"] / 0.5, exact=True)
    return out


def _granular_coeff(c: Command) -> dict:
    """One pair_coeff line of pair granular."""
    cw = c.words
    if len(cw) < 4:
        raise Refusal(f"{c.where()}: pair_coeff of pair granular needs I J and a normal model")
    k = 3
    model = cw[k]
    if model in ("jkr", "dmt"):
        raise Refusal(f"{c.where()}: pair granular normal model {model}: a cohesive contact; "
                      "the hard engine's collisions are not cohesive")
    nargs = {"hooke": 2, "hertz": 2, "hertz/material": 3}.get(model)
    if nargs is None:
        raise Refusal(f"{c.where()}: pair granular normal model {model}: the crosscheck knows "
                      "hooke, hertz and hertz/material")
    params = [_f(c, k + 1 + i, f"{model} parameter {i + 1}") for i in range(nargs)]
    k += 1 + nargs
    damping, tangential, targs, mu = "viscoelastic", None, [], 0.0
    limit = False
    while k < len(cw):
        key = cw[k]
        if key == "damping":
            damping = cw[k + 1]
            k += 2
        elif key == "tangential":
            tmodel = cw[k + 1]
            n = {"linear_nohistory": 2, "linear_history": 3, "mindlin": 3,
                 "mindlin_rescale": 3, "mindlin/force": 3,
                 "mindlin_rescale/force": 3}.get(tmodel, 3)
            targs = cw[k + 2:k + 1 + n]
            mu = _f(c, k + 1 + n, "the tangential friction mu")
            tangential = tmodel
            k += 2 + n
        elif key in ("rolling", "twisting"):
            raise Refusal(f"{c.where()}: pair granular {key} {cw[k + 1]}: {key} resistance; "
                          f"the hard engine's rough spheres have no {key} resistance (Walton's "
                          "rule: normal and tangential restitution and Coulomb friction)")
        elif key == "limit_damping":
            limit = True
            k += 1
        elif key in ("cutoff",):
            k += 2
        else:
            raise Refusal(f"{c.where()}: pair granular keyword {key}: not known to the "
                          "crosscheck")
    e = {"I": cw[1], "J": cw[2], "line": c.where(), "model": model, "params": params,
         "damping": damping, "tangential": tangential, "limit_damping": limit, "mu": mu,
         "kt": 0.0, "gamma_t": 0.0, "normal_exact": False, "tangential_exact": False,
         "gamma_n_per_mass": damping == "mass_velocity"}
    if model == "hooke" and damping in ("mass_velocity", "velocity") and not limit:
        kn, damp = params
        e.update(kn=kn, gamma_n=damp, normal_exact=True)
    if tangential in ("linear_history", "linear_nohistory") and e["normal_exact"]:
        vals = [_f(c, cw.index("tangential") + 2 + i, f"{tangential} parameter {i + 1}")
                for i in range(len(targs))]
        kt, xgt = (vals if tangential == "linear_history" else [0.0] + vals)
        # pair granular: damp_tangential = x_gamma_t damp_normal_prefactor, i.e. gamma_t =
        # x_gamma_t gamma_n in m_eff units (mass_velocity; velocity: both divided by m_eff)
        e.update(kt=kt, x_gamma_t=xgt, tangential_exact=True)
    elif tangential is None:
        e.update(tangential_exact=True)      # no tangential force
    return e


def _data_types(path: Path):
    """The atom type count in a data file's header (None when it cannot be read)."""
    try:
        with open(path, errors="replace") as f:
            for k, line in enumerate(f):
                t = line.split("#")[0].split()
                if len(t) == 3 and t[1:] == ["atom", "types"]:
                    return int(t[0])
                if k > 50:
                    break
    except OSError:
        pass
    return None


def analyze(cmds: list[Command]) -> dict:
    """The bed described by the script, or Refusal. The ledger window: from its definition to the
    end of the runs after it."""
    fixes: dict[str, Command] = {}       # active fixes by id
    spec = {"units": "lj", "pair_style": None, "pair_coeff": [], "timestep": None,
            "ledger": None, "ledger_index": None, "runs_after": 0, "run_steps": [],
            "boundary": ["p", "p", "p"], "atom_style": "atomic", "dimension": 3,
            "ntypes": None}
    ledgers = []
    for i, c in enumerate(cmds):
        n = c.name
        w = c.words
        in_window = spec["ledger"] is not None
        if n in BOND_COMMANDS:
            raise Refusal(f"{c.where()}: {n}: bonds; the hard engine's spheres are free")
        if n == "kspace_style":
            raise Refusal(f"{c.where()}: kspace_style: long-range forces; the hard engine's "
                          "spheres interact only by collisions")
        if n == "units":
            spec["units"] = w[1]
            if w[1] != "lj":
                raise Refusal(f"{c.where()}: units {w[1]}: the hard engine works in units of "
                              "d = m = 1 (units lj, diameter 1, mass 1)")
        elif n == "dimension":
            if w[1] != "3":
                raise Refusal(f"{c.where()}: dimension {w[1]}: the hard engine is 3d")
        elif n == "atom_style":
            style = w[1]
            if style in ("ellipsoid", "line", "tri", "body", "dipole"):
                raise Refusal(f"{c.where()}: atom_style {style}: non-spherical particles; the "
                              "hard engine's particles are spheres")
            if style in ("bond", "angle", "molecular", "full", "template"):
                raise Refusal(f"{c.where()}: atom_style {style}: bonds; the hard engine's "
                              "spheres are free")
            if style != "sphere":
                raise Refusal(f"{c.where()}: atom_style {style}: the GRANVIB fixes and the "
                              "crosscheck need atom_style sphere")
            spec["atom_style"] = style
        elif n == "boundary":
            spec["boundary"] = w[1:4]
        elif n == "create_box" and len(w) > 1 and w[1] is not None:
            spec["ntypes"] = int(float(w[1]))
        elif n == "read_data" and len(w) > 1 and w[1] is not None and not in_window:
            spec["ntypes"] = _data_types(Path(c.file).parent / w[1])
        elif n == "pair_style":
            if in_window:
                raise Refusal(f"{c.where()}: pair_style changed inside the ledger's window")
            spec["pair_style"] = c
            spec["pair_coeff"] = []
        elif n == "pair_coeff":
            if in_window:
                raise Refusal(f"{c.where()}: pair_coeff changed inside the ledger's window")
            spec["pair_coeff"].append(c)
        elif n == "timestep":
            if in_window:
                raise Refusal(f"{c.where()}: timestep changed inside the ledger's window")
            spec["timestep"] = c
        elif n == "fix":
            if len(w) < 4:
                raise Refusal(f"{c.where()}: a fix without a style")
            fid, style = w[1], w[3]
            if style.startswith("wall/") or style == "wall":
                raise Refusal(f"{c.where()}: fix {style}: another wall; the hard engine's "
                              "walls are fix granvib/wall and fix granvib/base only")
            if style == "deform":
                raise Refusal(f"{c.where()}: fix deform: a deforming box; the hard engine's "
                              "box is fixed")
            if style in FORCE_FIXES:
                raise Refusal(f"{c.where()}: fix {style}: another force on the particles; the "
                              "hard engine has only gravity, the base and the wall")
            if style in INSERT_FIXES:
                raise Refusal(f"{c.where()}: fix {style}: inserts or removes particles; the "
                              "hard engine's particles are fixed in number")
            if style == "adapt" or style.startswith("adapt"):
                raise Refusal(f"{c.where()}: fix {style}: changes parameters during the run")
            if style == "granvib/ledger":
                ledgers.append(c)
                if len(ledgers) > 1:
                    raise Refusal(f"{c.where()}: a second fix granvib/ledger (the first: "
                                  f"{ledgers[0].where()}): the crosscheck compares one window")
                spec["ledger"] = parse_ledger(c)
                spec["ledger_index"] = i
            elif style == "gravity":
                spec["gravity_cmd"] = c
            elif style not in INTEGRATORS | HARMLESS_FIXES | {"granvib/base", "granvib/wall"}:
                raise Refusal(f"{c.where()}: fix {style}: not a fix the crosscheck knows to "
                              "leave the dynamics alone (integrators nve, nve/sphere; gravity; "
                              "granvib/base, granvib/wall, granvib/ledger; output fixes)")
            if style in ("nve/sphere",) and "disc" in w[4:]:
                raise Refusal(f"{c.where()}: fix nve/sphere disc: 2d discs")
            fixes[fid] = c
        elif n == "unfix":
            if in_window and w[1] == spec["ledger"]["id"]:
                raise Refusal(f"{c.where()}: unfix of the ledger inside its window")
            if in_window and w[1] in fixes and fixes[w[1]].words[3] in (
                    "granvib/base", "granvib/wall", "gravity", "nve", "nve/sphere"):
                raise Refusal(f"{c.where()}: unfix {w[1]} ({fixes[w[1]].words[3]}) inside the "
                              "ledger's window: the bed changes within it")
            fixes.pop(w[1], None)
        elif n == "run":
            if in_window:
                spec["run_steps"].append(c)
        elif n == "neigh_modify" and "exclude" in w[1:]:
            raise Refusal(f"{c.where()}: neigh_modify exclude: pairs excluded from the contacts; "
                          "the hard engine's spheres all collide")
        elif n == "rerun":
            raise Refusal(f"{c.where()}: rerun: the crosscheck follows a run")
        elif in_window and n in WINDOW_CHANGES:
            raise Refusal(f"{c.where()}: {n} inside the ledger's window (after its definition): "
                          "the hard engine follows the bed from the window's start unchanged")
        elif n == "run_style" and w[1] != "verlet":
            raise Refusal(f"{c.where()}: run_style {w[1]}: the GRANVIB fixes need verlet")
    if not ledgers:
        raise Refusal("no fix granvib/ledger in the script: the crosscheck compares the window "
                      "of the ledger (define one where the window starts)")
    led = spec["ledger"]
    lc = cmds[spec["ledger_index"]]
    if not spec["run_steps"]:
        raise Refusal(f"{lc.where()}: no run after the ledger's definition: an empty window")
    spec["run_total"] = 0
    for r in spec["run_steps"]:
        steps = _f(r, 1, "the number of steps")
        if "upto" in r.words[2:]:
            raise Refusal(f"{r.where()}: run ... upto: give the number of steps")
        if "every" in r.words[2:]:
            raise Refusal(f"{r.where()}: run ... every: commands between the run's chunks, "
                          "which the crosscheck does not read; split the run")
        spec["run_total"] += int(steps)
    active = {fid: c for fid, c in fixes.items()}
    by_style: dict[str, list[Command]] = {}
    for c in active.values():
        by_style.setdefault(c.words[3], []).append(c)
    base_id, wall_id = led["base"], led["wall"]
    if base_id not in active or active[base_id].words[3] != "granvib/base":
        raise Refusal(f"{lc.where()}: its base {base_id} is not a fix granvib/base of the script")
    spec["base"] = parse_base(active[base_id])
    if wall_id is not None:
        if wall_id not in active or active[wall_id].words[3] != "granvib/wall":
            raise Refusal(f"{lc.where()}: its wall {wall_id} is not a fix granvib/wall of the "
                          "script")
        spec["wall"] = parse_wall(active[wall_id])
    else:
        if by_style.get("granvib/wall"):
            raise Refusal(f"{lc.where()}: a fix granvib/wall is defined but the ledger has no "
                          "wall keyword")
        spec["wall"] = None
        if spec["boundary"][:2] != ["p", "p"]:
            raise Refusal(f"{lc.where()}: no wall and the box is not periodic in x and y "
                          f"(boundary {' '.join(spec['boundary'])}): the hard engine has no "
                          "flat side walls")
    grav = by_style.get("gravity", [])
    if len(grav) > 1:
        raise Refusal(f"{grav[1].where()}: a second fix gravity")
    spec["gravity"] = parse_gravity(grav[0]) if grav else 0.0
    integ = [c for s in INTEGRATORS for c in by_style.get(s, [])]
    if len(integ) != 1:
        raise Refusal(f"{lc.where()}: {len(integ)} time integrators (nve, nve/sphere) active "
                      "in the window: the crosscheck needs exactly one, over all atoms")
    spec["integrator"] = integ[0]
    spec["groups"] = {"ledger": led["group"], "base": spec["base"]["group"],
                      "wall": spec["wall"]["group"] if spec["wall"] else None,
                      "integrator": integ[0].words[2],
                      "gravity": grav[0].words[2] if grav else None}
    if spec["pair_style"] is None:
        raise Refusal("no pair_style: the spheres need a granular contact")
    if spec["timestep"] is None:
        raise Refusal("no timestep: the crosscheck needs the timestep (the lj default 0.005 is "
                      "far too long for granular contacts)")
    spec["dt"] = _f(spec["timestep"], 1, "the timestep")
    spec["pair"] = parse_pair(spec["pair_style"], spec["pair_coeff"])
    rough = [e["line"] for e in spec["pair"]["entries"] if e["mu"] > 0 and (
        e["kt"] > 0 or e["gamma_t"] > 0 or e.get("x_gamma_t", 0) > 0
        or not e["tangential_exact"])]
    rough += [spec[k]["id"] for k in ("base", "wall") if spec[k] and spec[k].get("tangential")]
    if rough and spec["integrator"].words[3] == "nve":
        raise Refusal(f"{spec['integrator'].where()}: fix nve with tangential friction ("
                      f"{rough[0]}): fix nve does not turn the spheres, the hard engine's rough "
                      "spheres spin (solid spheres, I = 2/5 m r^2: fix nve/sphere)")
    if spec["boundary"][2] == "p":
        raise Refusal(f"boundary {' '.join(spec['boundary'])}: periodic in z; the base needs a "
                      "non-periodic z")
    return spec
