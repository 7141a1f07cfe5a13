"""`granvib crosscheck`: running the user's script with the lines that capture the window's start
and its series, and reading what they wrote.

The modified copy, DIR/in.crosscheck, is the user's script line for line with one block of
commands (ids gvx_*) inserted right after the `fix ... granvib/ledger` command (which must be in
the script itself, not in an included file):

- `write_dump all custom DIR/start.dump id type x y z vx vy vz radius mass omegax omegay omegaz`
  (sorted by id, %.17g): the state at the ledger's definition, the window's start;
- a `print` of the step, the time, the timestep, the atom count, the counts of the ledger's,
  the base's, the wall's and the integrator's groups, and the base's z_b, v_b (its phase);
- the sums every sample: `compute reduce` of m v_a^2 (mean per atom), of m v_z (the total z
  momentum: the base force) and of I |omega|^2 / 2 (`compute erotate/sphere/atom`, mean per
  atom: T_rot = 2/3 of it), the same sums per atom type (with several types: its count, m v_a^2,
  I |omega|^2 / 2), and the smallest pair distance (`compute pair/local dist` +
  `compute reduce min`: the largest pair overlap);
- `fix gvx_series all print v_gvx_next ... file DIR/series.dat`: the ledger's vector and those
  sums at every sample step (every round(0.1 / dt) steps from the window's start) and at every
  block boundary (the step nearest to each whole number of blocks of whole base periods), the
  steps an equal-style variable gvx_next gives;
- a z profile: `compute chunk/atom bin/1d z` on the contract's z bins (from the base's mean
  height z0) and `fix ave/chunk` of m v_a^2, of each atom's volume and of I |omega|^2 / 2
  every sample
  (DIR/profile_z.dat), and of the ledger's
  power compute's per-atom contact power (c_POWER[1], c_POWER[2]) averaged over each sample
  interval, sampled every power_every steps (DIR/profile_P.dat; a second, identical binning).

None of these changes the dynamics (a write_dump, computes and output fixes); nothing else in the
script is changed. LAMMPS runs in the script's folder (its includes and outputs are where they
are when the script runs from there), with --var NAME VALUE as `-var NAME VALUE`.
"""
from __future__ import annotations

import math
import re
import shlex
import subprocess
import time
from pathlib import Path

import numpy as np

from . import contract
from . import die_with_parent, stop_process
from .crosscheck_script import Refusal
from .soft_output import read_chunks, read_series  # noqa: F401 (read_series: crosscheck)
from .soft_run import lmp_binary

SAMPLE_INTERVAL = 0.1       # time between samples (the scene default [run] sample_interval)
MAX_BLOCKS = 10


def window_plan(spec: dict) -> dict:
    """The compared window: the largest whole number of base periods M within the ledger's window
    (run_total steps), as B blocks of kb periods (B = min(10, M), kb = M // B); block boundaries
    at the steps nearest to whole blocks; samples every ns steps."""
    dt = spec["dt"]
    nu = spec["base"]["frequency"]
    L = spec["run_total"] * dt
    M = int(math.floor(L * nu + 1e-9))
    if M < 2:
        raise Refusal(f"the ledger's window is {spec['run_total']} steps = {L:.6g} time units, "
                      f"{L * nu:.4g} base periods (nu = {nu:g}): the crosscheck needs at least 2 "
                      "whole base periods (blocks of whole periods give the errors)")
    B = min(MAX_BLOCKS, M)
    kb = M // B
    per_block = kb / (nu * dt)           # steps per block (not a whole number in general)
    ns = max(1, round(SAMPLE_INTERVAL / dt))
    bounds = [int(math.floor(k * per_block + 0.5)) for k in range(B + 1)]
    offsets = [b * dt - k * kb / nu for k, b in enumerate(bounds)]
    # the contact power's cadence: ~10 samples per contact where t_c is known (exact contacts),
    # else every ns / 100 steps; a divisor of ns (fix ave/chunk's Nrepeat * Nevery = Nfreq)
    pr = spec["pair"]
    if pr.get("exact"):
        from . import physics
        target = 0.1 * physics.restitution(pr["kn"], pr["gamma_n"], 0.5)[1] / dt
    else:
        target = ns / 100.0
    pe = max(d for d in range(1, ns + 1) if ns % d == 0 and d <= max(1.0, target))
    return {"periods": B * kb, "blocks": B, "periods_per_block": kb, "steps_per_block": per_block,
            "sample_every": ns, "power_every": pe, "bounds": bounds, "bound_offsets": offsets,
            "window": B * kb / nu, "ledger_window": L, "unused_periods": L * nu - B * kb}


def _ledger_print(ledger_id: str, ncols: int) -> str:
    return " ".join(f"$(f_{ledger_id}[{k}]:%.17g)" for k in range(1, ncols + 1))


def type_count(spec: dict) -> int:
    """The atom types sampled one by one (several types: create_box's or the data file's
    count; else none)."""
    n = spec.get("ntypes")
    return n if n and n > 1 else 0


def _type_sums(spec: dict) -> list[str]:
    """Per atom type: the count, m v_a^2 and I |omega|^2 / 2 summed over its atoms."""
    L = []
    for t in range(1, type_count(spec) + 1):
        L += [f'variable gvx_t{t}n atom "type=={t}"',
              f'variable gvx_t{t}x atom "(type=={t})*mass*vx*vx"',
              f'variable gvx_t{t}y atom "(type=={t})*mass*vy*vy"',
              f'variable gvx_t{t}z atom "(type=={t})*mass*vz*vz"',
              f'variable gvx_t{t}r atom "(type=={t})*c_gvx_erot_atom"',
              f"compute gvx_t{t} all reduce sum v_gvx_t{t}n v_gvx_t{t}x v_gvx_t{t}y "
              f"v_gvx_t{t}z v_gvx_t{t}r"]
    return L


def _type_print(spec: dict) -> str:
    return "".join(f"$(c_gvx_t{t}[{k}]:%.17g) " for t in range(1, type_count(spec) + 1)
                   for k in range(1, 6))


def inserted_block(spec: dict, plan: dict, out: Path, bins: dict) -> list[str]:
    led = spec["ledger"]
    base = spec["base"]
    groups = spec["groups"]
    ncols = len(contract.ledger_columns())
    o = str(out.resolve())
    counts = " ".join(f"n_{k} $(count({g}))" for k, g in groups.items() if g)
    ztop = base["z0"] + (bins["nz"] - 0.5) * bins["dz"]
    L = [
        "",
        "# ---- granvib crosscheck: inserted after the ledger's definition (the window's start);",
        "# ---- a dump, computes and output fixes only: the dynamics are the script's",
        f"write_dump all custom {o}/start.dump id type x y z vx vy vz radius mass omegax omegay "
        "omegaz modify sort id format float %.17g",
        f'print "GVX_START step $(step) time $(time:%.17g) dt $(dt:%.17g) atoms $(atoms) '
        f'zb $(f_{base["id"]}[2]:%.17g) vb $(f_{base["id"]}[3]:%.17g) {counts}"',
        "variable gvx_s0 equal $(step)",
        f"variable gvx_ns equal {plan['sample_every']}",
        f"variable gvx_pb equal {plan['steps_per_block']!r}",
        'variable gvx_nexts equal "v_gvx_s0+v_gvx_ns*(floor((step-v_gvx_s0)/v_gvx_ns)+1)"',
        'variable gvx_nextb equal '
        '"v_gvx_s0+floor(v_gvx_pb*(floor((step-v_gvx_s0+0.5)/v_gvx_pb)+1)+0.5)"',
        'variable gvx_next equal "(v_gvx_nexts+v_gvx_nextb-abs(v_gvx_nexts-v_gvx_nextb))/2"',
        "variable gvx_mvx2 atom mass*vx*vx",
        "variable gvx_mvy2 atom mass*vy*vy",
        "variable gvx_mvz2 atom mass*vz*vz",
        "variable gvx_mvz atom mass*vz",
        "compute gvx_rad all property/atom radius",
        "variable gvx_vol atom 4.0/3.0*PI*c_gvx_rad^3",
        "compute gvx_mv2 all reduce ave v_gvx_mvx2 v_gvx_mvy2 v_gvx_mvz2",
        "compute gvx_pz all reduce sum v_gvx_mvz",
        "compute gvx_erot_atom all erotate/sphere/atom",
        "compute gvx_erot all reduce ave c_gvx_erot_atom",
    ] + _type_sums(spec) + [
        "compute gvx_pl all pair/local dist",
        "compute gvx_dmin all reduce min c_gvx_pl",
        f'fix gvx_series all print v_gvx_next "$(step) $(time:%.17g) '
        f'{_ledger_print(led["id"], ncols)} $(c_gvx_mv2[1]:%.17g) $(c_gvx_mv2[2]:%.17g) '
        f'$(c_gvx_mv2[3]:%.17g) $(c_gvx_pz:%.17g) $(c_gvx_erot:%.17g) {_type_print(spec)}'
        f'$(c_gvx_dmin:%.17g)" file {o}/series.dat screen no title "# step time ledger[1..] '
        'mv2_x mv2_y mv2_z P_z erot [n mv2_x mv2_y mv2_z erot of each type] dmin"',
        f"compute gvx_bins all chunk/atom bin/1d z {base['z0']!r} {bins['dz']!r} bound z "
        f"{base['z0']!r} {ztop!r} discard yes units box",
        f"fix gvx_prof all ave/chunk {plan['sample_every']} 1 {plan['sample_every']} gvx_bins "
        f'v_gvx_mvx2 v_gvx_mvy2 v_gvx_mvz2 v_gvx_vol c_gvx_erot_atom norm none file '
        f'{o}/profile_z.dat format " %.17g"',
        f"compute gvx_binsP all chunk/atom bin/1d z {base['z0']!r} {bins['dz']!r} bound z "
        f"{base['z0']!r} {ztop!r} discard yes units box",
        f"fix gvx_profP all ave/chunk {plan['power_every']} "
        f"{plan['sample_every'] // plan['power_every']} {plan['sample_every']} gvx_binsP "
        f"c_{led['power']}[1] c_{led['power']}[2] norm none file {o}/profile_P.dat "
        'format " %.17g"',
        "# ---- end of the crosscheck's lines",
        "",
    ]
    return L


def modified_script(script: Path, cmds, spec: dict, plan: dict, out: Path, bins: dict) -> Path:
    lc = cmds[spec["ledger_index"]]
    if Path(lc.file).resolve() != Path(script).resolve():
        raise Refusal(f"{lc.where()}: the ledger is defined in an included file; the crosscheck "
                      "inserts its lines after the ledger's definition in the script itself")
    lines = Path(script).read_text(errors="replace").splitlines()
    new = lines[:lc.end] + inserted_block(spec, plan, out, bins) + lines[lc.end:]
    path = out / "in.crosscheck"
    path.write_text("\n".join(new) + "\n")
    return path


def command(path: Path, variables: dict, np_: int, out: Path) -> list[str]:
    base = [str(lmp_binary()), "-in", str(path.resolve()), "-log",
            str((out / "log.lammps").resolve()),
            "-nocite"]
    for k, v in variables.items():
        base += ["-var", k, str(v)]
    if np_ > 1:
        return ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np_)] + base
    return base


def run(script: Path, path: Path, variables: dict, np_: int, out: Path) -> float:
    """Run the modified copy in the script's folder; screen output to DIR/screen.txt."""
    cmd = command(path, variables, np_, out)
    (out / "command.txt").write_text(" ".join(shlex.quote(c) for c in cmd) + "\n")
    t0 = time.perf_counter()
    with open(out / "screen.txt", "w") as screen:
        proc = subprocess.Popen(cmd, cwd=Path(script).resolve().parent, stdout=screen,
                                stderr=subprocess.STDOUT, preexec_fn=die_with_parent)
        try:
            rc = proc.wait()
        except BaseException:
            stop_process(proc, timeout=30)
            raise
    wall = time.perf_counter() - t0
    if rc != 0:
        text = (out / "screen.txt").read_text(errors="replace").splitlines()
        msg = "\n".join(l for l in text if "ERROR" in l) or "\n".join(text[-12:])
        raise RuntimeError(f"lmp_granvib failed (exit {rc}) on {path}; see {out}/screen.txt:\n"
                           + msg.strip())
    return wall


def read_start_line(out: Path) -> dict:
    for line in (out / "screen.txt").read_text(errors="replace").splitlines():
        if line.startswith("GVX_START"):
            t = line.split()[1:]
            return {t[k]: float(t[k + 1]) for k in range(0, len(t) - 1, 2)}
    raise RuntimeError(f"{out}/screen.txt: no GVX_START line (the crosscheck's print after the "
                       "ledger's definition did not run)")


def read_dump(path: Path) -> dict:
    """A text dump of one frame -> {column: array}, sorted by id."""
    lines = path.read_text().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[k].split()[2:]
    data = np.array([[float(x) for x in l.split()] for l in lines[k + 1:] if l.strip()])
    d = {c: data[:, i] for i, c in enumerate(cols)}
    order = np.argsort(d["id"])
    return {c: v[order] for c, v in d.items()}


def read_profile(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """fix ave/chunk output -> (steps, array (samples, chunks, columns)): the soft engine's
    reader (soft_output.read_chunks)."""
    steps, blocks, _ = read_chunks(path)
    return np.array(steps), blocks


def parse_number(s: str) -> float:
    m = re.match(r"[-+0-9.eE]+", s)
    return float(m.group(0)) if m else math.nan
