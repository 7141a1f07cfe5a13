"""[bins] attribution: the hard engine bins pair-collision energy at the contact point
("contact", the paper's D(r, z)) or half at each centre ("particles", as LAMMPS' per-atom power of
compute granvib/power), so that hard and soft maps can be compared bin by bin. Either way the maps
integrate to the ledger: sum_z D(z) dz = D_pp_par (resp. perp), to round-off when every collision
falls inside the bins."""
import json
import subprocess

import numpy as np
import pytest

import granvib

EDMD = granvib.build_dir() / "bin" / "granvib-edmd"
SCENE = granvib.repo_root() / "examples" / "scenes" / "small.toml"


def _run(tmp_path, attribution):
    out = tmp_path / attribution
    r = subprocess.run([str(EDMD), str(SCENE), "--quiet", "--out", str(out),
                        "--set", "run.equilibrate=5", "--set", "run.average=20",
                        "--set", "bins.zmax=200", "--set", f"bins.attribution={attribution}"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    prof = np.genfromtxt(out / "profiles_z.csv", delimiter=",", names=True, comments="#")
    return summary, prof


@pytest.mark.parametrize("attribution", ["contact", "particles"])
def test_reduced_profiles_integrate_to_the_ledger(tmp_path, attribution):
    s, prof = _run(tmp_path, attribution)
    assert s["scene"]["bins"]["attribution"] == attribution
    dz = s["scene"]["bins"]["dz"]
    for col, key in (("D_pp_par", "D_pp_par"), ("D_pp_perp", "D_pp_perp")):
        total = float(np.sum(prof[col]) * dz)
        assert total == pytest.approx(s[key], rel=1e-9, abs=1e-9 * abs(s["D_pp_par"]))


def test_particles_attribution_moves_energy_not_totals(tmp_path):
    a, pa = _run(tmp_path, "contact")
    b, pb = _run(tmp_path, "particles")
    assert a["D_pp_par"] == b["D_pp_par"] and a["beta"] == b["beta"]    # same trajectory
    # half of each collision's energy moves by +-n_z/2 from the contact point: profiles differ
    assert np.max(np.abs(pa["D_pp_par"] - pb["D_pp_par"])) > 1e-3 * np.max(np.abs(pa["D_pp_par"]))
