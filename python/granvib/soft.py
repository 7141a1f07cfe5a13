"""The soft-sphere engine: a scene -> a readable LAMMPS input in the run folder -> lmp_granvib ->
the output contract's summary.json and profile CSVs (output_contract.toml), as the hard engine.

Model (doc/granvib-command.md; rough and polydisperse beds: doc/rough.md): smooth spheres d = m = 1 with a linear spring-dashpot normal
contact (pair gran/hooke with no tangential force: xmu = 0, so no history and no rotation are
needed and plain fix nve integrates), the GRANVIB base (fix granvib/base), the cylinder wall (fix
granvib/wall; none in a periodic box), gravity. The pair contacts have the contact time t_c of
[soft] tc or [soft] level, the wall and base contacts the same unless [soft] tc_wall, tc_base give
them their own; with the exact linear spring-dashpot relations for the restitution c and the
effective mass m_eff (m/2 for a pair, m for the wall and the base):
    gamma_n = -2 ln(c) / t_c,    k_n = m_eff (pi^2 / t_c^2 + gamma_n^2 / 4)  (granvib.physics),
and the timestep is dt = dt_fraction * (the shortest contact time), shortened slightly so that a
base period is a whole number of steps (the averaging window and its blocks are whole base
periods, as in the hard engine: scene.averaging_window).

The jobs, one module each: soft_params (contact parameters), soft_plan (the run plan),
soft_input (the initial state and the LAMMPS input), soft_run (the process), soft_output (the
contract's summary and maps). Run layout: scene.toml (the full resolved scene), init.data (the
hard engine's initial state for the scene's seed: granvib-edmd --initial-data; with
--start-from HARD_RUN_DIR that hard run's final state, its final.data), in.granvib,
log.lammps, ledger.dat (the ledger fix, the global m<v_a^2> and the total z momentum every
sample), map_T.dat and map_P.dat (fix ave/chunk, one block per output) when maps are on; then
summary.json, profiles_rz.csv (profiles_xz.csv in a periodic box), profiles_z.csv.
"""
from __future__ import annotations

from pathlib import Path

from .soft_input import initial_data, input_script, ledger_columns  # noqa: F401
from .soft_output import collect, read_chunks, read_series, write_maps  # noqa: F401
from .soft_params import (SoftError, contact_parameters, level_file, potentials_dir,  # noqa: F401
                          read_potential, shipped_levels, spring_dashpot)
from .soft_plan import plan  # noqa: F401
from .soft_run import command, lmp_binary  # noqa: F401
from . import soft_input, soft_run


def prepare(scene: dict, out: Path, start_from: Path | None = None) -> dict:
    """Write scene.toml, init.data and in.granvib into out; returns the plan.

    start_from: a finished hard run's folder; the soft run starts from its final state
    (final.data, soft_input.start_state) with the base at the phase of that state's time, and
    its averaging window starts at the first block boundary (from the soft run's t = 0, when
    the base is at that phase) not before [run] equilibrate, which is then 0 unless the scene or
    --set gives it.
    """
    st = None
    if start_from is not None:
        st = soft_input.start_state(scene, Path(start_from))
        if "equilibrate" not in scene.get("_meta", {}).get("explicit", {}).get("run", {}):
            scene["run"]["equilibrate"] = 0.0
    p = plan(scene)
    p["start_from"] = st
    ext = soft_input.extended_model(scene, p)
    if ext is not None:            # friction or species (doc/rough.md); else the smooth input
        p["extended"] = ext
    soft_input.prepare(scene, Path(out), p)
    return p


def run(scene: dict, out: Path, np_: int | None = None, progress: bool = True,
        start_from: Path | None = None) -> dict:
    """Run the scene with LAMMPS in the folder out (from a hard run's final state: prepare);
    returns the summary."""
    out = Path(out)
    lmp = lmp_binary()
    if not lmp.exists():
        raise SoftError(f"{lmp}: lmp_granvib not built (run tools/build.sh, or set GRANVIB_LMP)")
    p = prepare(scene, out, start_from)
    np_ = np_ or scene["soft"]["np"]
    wall = soft_run.run_lammps(out, np_, p["neq"] + p["navg"], progress)
    return collect(scene, out, p, wall, np_)
