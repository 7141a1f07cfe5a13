"""The soft engine's generated LAMMPS input keeps its safety settings through every run (strong
driving must never lose atoms silently). Pure Python: the input text only, no LAMMPS."""
import os
import sys

from conftest import ROOT, SCENES

sys.path.insert(0, os.path.join(ROOT, "python"))

from granvib import scene as sc    # noqa: E402
from granvib import soft    # noqa: E402


def _runs_and_settings(text):
    """For each `run` line: the thermo_modify settings in force (LAMMPS resets them at every
    new thermo_style command)."""
    active, out = None, []
    for line in text.splitlines():
        t = line.split("#")[0].split()
        if not t:
            continue
        if t[0] == "thermo_style":
            active = {}
        elif t[0] == "thermo_modify":
            active = dict(zip(t[1::2], t[2::2]))
        elif t[0] == "run":
            out.append(dict(active or {}))
    return out


def test_thermo_modify_survives_the_second_thermo_style():
    """`thermo_modify lost error norm no flush yes` must follow every thermo_style of
    python/granvib/soft.py input_script(): a new thermo_style resets it (LAMMPS: "WARNING: New
    thermo_style command, previous thermo_modify settings will be lost"), and the averaging
    run's thermo ke would be per atom (norm yes in lj units) with flush off."""
    scene = sc.load(os.path.join(SCENES, "small.toml"), ["soft.maps=false"])
    text = soft.input_script(scene, soft.plan(scene))
    runs = _runs_and_settings(text)
    assert len(runs) == 2, text
    for k, r in enumerate(runs):
        assert r.get("lost") == "error" and r.get("norm") == "no", (k, r)
