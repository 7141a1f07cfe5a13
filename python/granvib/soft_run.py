"""The soft engine's process runner: lmp_granvib (or mpirun -np K lmp_granvib) on in.granvib in
the run folder, with a progress bar from its thermo lines; a failed run raises SoftError with
LAMMPS' error lines."""
from __future__ import annotations

import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

from . import die_with_parent, stop_process
from .soft_params import SoftError


def lmp_binary() -> Path:
    env = os.environ.get("GRANVIB_LMP")
    if env:
        return Path(env)
    from . import build_dir
    return build_dir() / "bin" / "lmp_granvib"


def command(np_: int) -> list[str]:
    lmp = str(lmp_binary())
    base = [lmp, "-in", "in.granvib", "-log", "log.lammps", "-nocite"]
    if np_ > 1:
        return ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np_)] + base
    return base


def run_lammps(out: Path, np_: int, total_steps: int, progress: bool = True) -> float:
    """Run LAMMPS in out (screen output to screen.txt); returns the wall-clock seconds."""
    cmd = command(np_)
    (out / "command.txt").write_text(" ".join(shlex.quote(c) for c in cmd) + "\n")
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=total_steps, unit="step", desc="lammps", file=sys.stderr,
                       mininterval=1.0, smoothing=0.1)
        except ImportError:
            bar = None
    t0 = time.perf_counter()
    tail: list[str] = []
    with open(out / "screen.txt", "w") as screen:
        proc = subprocess.Popen(cmd, cwd=out, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, bufsize=1, preexec_fn=die_with_parent)
        try:
            last = 0
            for line in proc.stdout:
                screen.write(line)
                tail.append(line)
                if len(tail) > 40:
                    tail.pop(0)
                tok = line.split()
                if bar is not None and tok and tok[0].isdigit() and len(tok) >= 3:
                    try:
                        step = int(tok[0])
                        float(tok[1])
                    except ValueError:
                        continue
                    if step > last:
                        bar.update(step - last)
                        last = step
                        if len(tok) >= 7:
                            bar.set_postfix_str(f"beta {tok[5]}", refresh=False)
            rc = proc.wait()
        except BaseException:      # SIGTERM/SIGINT (see cli.main): stop LAMMPS (mpirun) too
            stop_process(proc, timeout=30)
            raise
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    if rc != 0:
        msg = "".join(line for line in tail if "ERROR" in line) or "".join(tail[-12:])
        raise SoftError(f"lmp_granvib failed (exit {rc}) in {out}; see {out}/log.lammps:\n"
                        + msg.strip())
    return wall
