"""The hard-sphere engine: run build/bin/granvib-edmd on a resolved scene.

The scene (file + --set overrides, validated here) is written to DIR/scene.toml with only the
hard engine's sections and the keys the user gave, so the engine applies its own documented
defaults; the engine writes DIR/summary.json, profiles_rz.csv, profiles_z.csv.
$GRANVIB_EDMD overrides the binary (used by the tests with a fake engine).
"""
from __future__ import annotations

import os
import shlex
import subprocess
import time
from pathlib import Path

from . import die_with_parent, stop_process
from . import results as res
from . import scene as sc


class HardError(RuntimeError):
    pass


def binary() -> Path:
    env = os.environ.get("GRANVIB_EDMD")
    if env:
        return Path(env)
    from . import build_dir
    return build_dir() / "bin" / "granvib-edmd"


def run(scene: dict, out: Path, quiet: bool = False, resume: bool = False) -> dict:
    out = Path(out)
    exe = binary()
    if not exe.exists():
        raise HardError(f"{exe}: granvib-edmd not built (run tools/build.sh, or set GRANVIB_EDMD)")
    out.mkdir(parents=True, exist_ok=True)
    scene_path = out / "scene.toml"
    if not (resume and scene_path.exists()):
        scene_path.write_text(sc.hard_scene_text(scene))
    cmd = [str(exe), str(scene_path), "--out", str(out)]
    if quiet:
        cmd.append("--quiet")
    if resume:
        cmd += ["--resume", str(out)]
    (out / "command.txt").write_text(" ".join(shlex.quote(c) for c in cmd) + "\n")
    t0 = time.perf_counter()
    # stderr (progress, at most once a second) goes straight to the terminal
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True,
                            preexec_fn=die_with_parent)
    try:
        stdout, _ = proc.communicate()
    except BaseException:          # SIGTERM/SIGINT (see cli.main): the engine checkpoints and stops
        stop_process(proc, timeout=60)
        raise
    wall = time.perf_counter() - t0
    if stdout:
        (out / "stdout.txt").write_text(stdout)
    if proc.returncode != 0:
        raise HardError(f"granvib-edmd failed (exit {proc.returncode}) for {scene_path}"
                        + (f":\n{stdout.strip()[-2000:]}" if stdout.strip() else ""))
    summary = res.read_summary(out)
    perf = summary.setdefault("performance", {})
    perf.setdefault("wall_seconds", wall)
    return summary
