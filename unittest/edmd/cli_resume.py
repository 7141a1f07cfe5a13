"""CLI check: --stop-at + --resume gives the same summary numbers as an uninterrupted run,
and a bad scene exits with code 2 naming the key. Usage: cli_resume.py BINARY SCENE WORKDIR BAD"""
import json
import os
import shutil
import subprocess
import sys

exe, scene, work, bad = sys.argv[1:5]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
common = ["--quiet", "--set", "run.equilibrate=4", "--set", "run.average=6"]
subprocess.run([exe, scene, "--out", work + "/full"] + common, check=True)
subprocess.run([exe, scene, "--out", work + "/split", "--stop-at", "5"] + common, check=True)
assert os.path.exists(work + "/split/checkpoint.bin")
assert not os.path.exists(work + "/split/summary.json")
subprocess.run([exe, "--resume", work + "/split", "--quiet"], check=True)
a = json.load(open(work + "/full/summary.json"))
b = json.load(open(work + "/split/summary.json"))
for d in (a, b):
    d.pop("performance")
assert a == b, "resumed run differs"
for f in ("profiles_rz.csv", "profiles_z.csv"):
    assert open(work + "/full/" + f).read() == open(work + "/split/" + f).read(), f
r = subprocess.run([exe, bad, "--out", work + "/bad"], capture_output=True, text=True)
assert r.returncode == 2, r.returncode
assert "[particle] restitution" in r.stderr and "1.5" in r.stderr and "bad_restitution" in r.stderr, r.stderr
r = subprocess.run([exe, scene, "--set", "wall.restitution=7", "--out", work + "/bad"],
                   capture_output=True, text=True)
assert r.returncode == 2 and "[wall] restitution" in r.stderr, r.stderr
# a pair collapse (c = 0.3, no TC model) stops the run with exit code 3 and names the remedy
# (the wall's collapse is not one: grazing particles slide)
r = subprocess.run([exe, scene, "--set", "hard.tc=0", "--set", "particle.restitution=0.3",
                    "--set", "run.equilibrate=50", "--quiet", "--out", work + "/collapse"],
                   capture_output=True, text=True, timeout=120)
assert r.returncode == 3 and "[hard] tc" in r.stderr, (r.returncode, r.stderr)
for v in ("-5", "nan", "soon"):
    r = subprocess.run([exe, scene, "--stop-at", v, "--out", work + "/bad"], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "--stop-at " + v in r.stderr and ">= 0" in r.stderr, r.stderr
print("cli ok")
# --initial-data: the scene's initial state (with its overrides) as a LAMMPS data file, and exit
data = work + "/initial.data"
r = subprocess.run([exe, scene, "--set", "system.particles=50", "--initial-data", data, "--quiet"],
                   capture_output=True, text=True)
assert r.returncode == 0, (r.returncode, r.stderr)
text = open(data).read()
assert "\n50 atoms\n" in text and "\nAtoms # sphere\n" in text and "\nVelocities\n" in text, text[:400]
assert not os.path.exists(work + "/initial.data.out"), "no run"
r = subprocess.run([exe, "--resume", work + "/split", "--initial-data", data],
                   capture_output=True, text=True)
assert r.returncode == 2 and "--initial-data cannot be combined with --resume" in r.stderr, r.stderr
r = subprocess.run([exe, scene, "--initial-data", work + "/no/such/dir/x.data"],
                   capture_output=True, text=True)
assert r.returncode == 1 and "cannot write the initial state" in r.stderr, r.stderr
r = subprocess.run([exe, scene, "--set", "system.particles=-3", "--initial-data", data],
                   capture_output=True, text=True)
assert r.returncode == 2 and "[system] particles" in r.stderr, r.stderr
