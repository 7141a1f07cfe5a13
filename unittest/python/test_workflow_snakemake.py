"""The Snakefile that `granvib sweep` writes runs the same points as the built-in runner.

Runs Snakemake (Debian package `snakemake`, not part of tools/setup.sh: 200+ packages) on the
generated workflow of a two-point sweep with the real hard engine, then checks that
`granvib sweep --plot-only` collects it and that every point is bit-identical (counts, beta) to
the built-in runner's. Skipped when snakemake is not installed (`apt-get install snakemake`).
"""
import json
import os
import shutil
import subprocess

import pytest

from granvib import build_dir, cli

pytestmark = pytest.mark.skipif(shutil.which("snakemake") is None,
                                reason="snakemake not installed (apt-get install snakemake)")


def sweep_file(tmp_path, out):
    scene = tmp_path / "scene.toml"
    scene.write_text("[system]\nparticles = 60\nradius = 3.0\n[run]\nequilibrate = 2.0\n"
                     "average = 4.0\n[hard]\ntc = 1e-4\n")
    sw = tmp_path / f"{out}.toml"
    sw.write_text(f'[sweep]\nname = "{out}"\nscene = "scene.toml"\nengine = "hard"\n'
                  f'out = "{tmp_path / out}"\n[vary]\n"base.frequency" = [1.13, 2.26]\n'
                  '[figure]\nkind = "beta"\nx = "v_b"\nfile = "fig.png"\ndata = "data.csv"\n')
    return sw


def summaries(d):
    return {p.name: json.loads((p / "summary.json").read_text())
            for p in sorted(d.iterdir()) if (p / "summary.json").exists()}


def test_snakefile_runs_the_same_points(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    env.setdefault("GRANVIB_EDMD", str(build_dir() / "bin" / "granvib-edmd"))
    # built-in runner
    assert cli.main(["sweep", str(sweep_file(tmp_path, "native")), "--quiet", "--jobs", "1"]) == 0
    # the same sweep through Snakemake
    sw = sweep_file(tmp_path, "snake")
    assert cli.main(["sweep", str(sw), "--dry-run"]) == 0
    out = tmp_path / "snake"
    p = subprocess.run(["snakemake", "-s", str(out / "Snakefile"), "-d", str(out), "-j", "2"],
                       env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stdout[-3000:]
    assert not list(out.glob("*.partial"))
    assert cli.main(["sweep", str(sw), "--plot-only"]) == 0
    assert (tmp_path / "fig.png").exists()
    a, b = summaries(tmp_path / "native"), summaries(out)
    assert sorted(a) == sorted(b) and len(a) == 2
    for name in a:
        assert a[name]["counts"] == b[name]["counts"], name
        assert a[name]["beta"] == b[name]["beta"], name
    # resumable: a second Snakemake call has nothing to do
    p = subprocess.run(["snakemake", "-s", str(out / "Snakefile"), "-d", str(out), "-j", "2"],
                       env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=600)
    assert p.returncode == 0 and "Nothing to be done" in p.stdout, p.stdout[-3000:]
