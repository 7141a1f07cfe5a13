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


def test_setup_says_what_it_could_not_fetch(tmp_path):
    """tools/setup.sh where apt-get fails (a stand-in on PATH: a mirror that refuses its
    Release file): it finishes, names the sources it could not fetch, and does not retry on the
    next call within a day (the default suite must not wait for the network each time)."""
    stub = tmp_path / "stub"
    stub.mkdir()
    (stub / "apt-get").write_text("#!/bin/sh\necho 'E: the mirror refuses the Release file' >&2\n"
                                  "exit 100\n")
    (stub / "apt-get").chmod(0o755)
    build = tmp_path / "build"
    (build / "lammps-src").mkdir(parents=True)
    ver = subprocess.run(["dpkg-query", "-W", "-f=${source:Version}", "lammps"],
                         stdout=subprocess.PIPE, universal_newlines=True).stdout
    (build / "lammps-src" / ".version").write_text(ver + "\n")    # Debian's source: "fetched"
    env = {"PATH": f"{stub}:{os.environ['PATH']}"}
    setup = os.path.join(ROOT, "tools", "setup.sh")
    first = run([setup, str(build)], env=env)
    assert first.returncode == 0, first.stdout
    assert "E: the mirror refuses the Release file" in first.stdout
    assert ("[setup] WARNING: could not fetch the LAMMPS sources of trixie sid (see the messages "
            "above); the test lammps_api_current is skipped until tools/setup.sh fetches them"
            ) in first.stdout
    second = run([setup, str(build)], env=env)
    assert second.returncode == 0, second.stdout
    assert "the mirror refuses" not in second.stdout
    assert ("[setup] WARNING: the LAMMPS sources of trixie and sid could not be fetched at "
            in second.stdout)
    assert run([CHECK, str(build)]).returncode == 77
