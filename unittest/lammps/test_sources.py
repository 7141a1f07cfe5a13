"""The LAMMPS sources the API test compiles against come from the set-up, never from the test:
tools/lammps_sources.sh --cached reads only what tools/setup.sh fetched (no network, no apt), and
tools/check_lammps_api.sh skips (exit status 77, CTest: skipped) with the reason when they are
missing."""
import os
import subprocess

from conftest import ROOT

SOURCES = os.path.join(ROOT, "tools", "lammps_sources.sh")
CHECK = os.path.join(ROOT, "tools", "check_lammps_api.sh")


def run(cmd, env=None):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, timeout=120,
                          env=dict(os.environ, **(env or {})))


def test_cached_sources_missing(tmp_path):
    p = run([SOURCES, "--build", str(tmp_path), "--cached", "trixie", "sid"])
    assert p.returncode == 1
    assert f"no cached LAMMPS source of trixie in {tmp_path}/current-src" in p.stdout
    assert f"no cached LAMMPS source of sid in {tmp_path}/current-src" in p.stdout
    # nothing fetched, nothing made
    assert not (tmp_path / "apt-current").exists()


def test_cached_sources_from_manifest(tmp_path):
    tree = tmp_path / "current-src" / "20260704"
    (tree / "src").mkdir(parents=True)
    (tree / "src" / "lammps.h").write_text("")
    (tmp_path / "current-src" / "suites").write_text(f"sid 20260704+dfsg-2 {tree}\n")
    p = run([SOURCES, "--build", str(tmp_path), "--cached", "sid"])
    assert p.returncode == 0, p.stdout
    assert p.stdout.strip() == f"sid 20260704+dfsg-2 {tree}"
    # a manifest line whose tree is gone is missing
    (tree / "src" / "lammps.h").unlink()
    assert run([SOURCES, "--build", str(tmp_path), "--cached", "sid"]).returncode == 1


def test_api_check_skips_without_sources(tmp_path):
    p = run([CHECK, str(tmp_path)])
    assert p.returncode == 77, p.stdout
    assert ("check_lammps_api: SKIPPED: the LAMMPS sources of trixie and sid are not in "
            f"{tmp_path}/current-src (tools/setup.sh fetches them") in p.stdout
    assert not (tmp_path / "apt-current").exists()
