#!/usr/bin/python3
"""The soft engine's pair restitution as integrated: two spheres head-on in LAMMPS.

The pair style and contact parameters are the soft engine's (gran/hooke, k_n and gamma_n from
granvib.physics.spring_dashpot for c and t_c, fix nve); the contact starts at a phase within
the timestep that is varied over PHASES values. Prints e / c - 1 (mean, min, max) for each
dt / t_c.

  examples/paper/strong/pair_restitution.py [--c 0.91] [--tc 2e-3] [--fractions 0.02 0.01 0.005]
"""
import argparse
import math
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "python"))
from granvib import physics  # noqa: E402

LMP = str(ROOT / "build/bin/lmp_granvib")


def rebound(c, tc, frac, gap, v=1.0):
    """e of a head-on collision at relative speed 2 v from a gap of `gap`"""
    kn, g = physics.spring_dashpot(c, tc, 0.5)
    dt, x = frac * tc, 0.5 + gap
    nrun = int(math.ceil((gap / v + 3.0 * tc) / dt)) + 5
    inp = f"""units lj
atom_style sphere
atom_modify map array
boundary f f f
region box block -5 5 -5 5 -2 6 units box
create_box 1 box
create_atoms 1 single {-x:.17g} 0 2 units box
create_atoms 1 single {x:.17g} 0 2 units box
pair_style gran/hooke {kn:.17g} 0.0 {g:.17g} 0.0 0.0 0
pair_coeff * *
comm_modify vel yes
set group all diameter 1.0
set group all density 1.909859317102744
timestep {dt:.17g}
fix integ all nve
velocity all set {v} 0 0
group right id 2
velocity right set {-v} 0 0
thermo 100000000
run {nrun}
print "RESULT $(vx[1]:%.15g) $(vx[2]:%.15g)"
"""
    r = subprocess.run([LMP, "-log", "none", "-nocite"], input=inp, text=True,
                       capture_output=True, check=True)
    m = re.search(r"^RESULT (\S+) (\S+)", r.stdout, re.M)
    return (float(m.group(2)) - float(m.group(1))) / (2 * v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--c", type=float, default=0.91)
    ap.add_argument("--tc", type=float, default=2e-3)
    ap.add_argument("--fractions", type=float, nargs="*", default=[0.02, 0.01, 0.005])
    ap.add_argument("--phases", type=int, default=12)
    a = ap.parse_args()
    for frac in a.fractions:
        # the gap closes by 2 v dt per step: PHASES start gaps spread over one step, none at a
        # step boundary
        es = [rebound(a.c, a.tc, frac, 0.01 + (k + 0.37) / a.phases * 2 * frac * a.tc) / a.c - 1
              for k in range(a.phases)]
        print(f"t_c = {a.tc:g}, dt = {frac:g} t_c: e / c - 1 = {sum(es) / len(es):+.2e} "
              f"(min {min(es):+.2e}, max {max(es):+.2e}, {len(es)} contact phases)")


if __name__ == "__main__":
    main()
