#!/usr/bin/python3
"""The soft model's tangential restitution, measured with LAMMPS: isolated collisions (no
gravity), each with the contact parameters of granvib.physics (spring_dashpot for the normal
contact, tangential_spring_dashpot for the tangential one) at one normal contact time t_c, over a
range of impact angles psi = atan(|u_t| / v_n) (u_t: the contact point's relative tangential
velocity, spin included; v_n: the normal approach speed), against Walton's rule
(granvib.physics.walton_beta).

Each LAMMPS run holds one collision per angle, far apart; after the last contact it writes the
final velocities and spins, from which beta_eff = -(u_t' . u_t) / |u_t|^2 and the normal
restitution -v_n' / v_n of every collision follow. The contacts:
  pair      two equal spheres (d = m = 1), pair gran/hooke/history
  granular  the same with pair granular (hooke, damping mass_velocity, tangential linear_history)
  bidisperse  spheres of d = 1, m = 1 and d = 2, m = 8 with pair granular, m_eff = 8/9 in the
            relation (the contact time held at t_c)
  wall      a sphere against a plane, LAMMPS' fix wall/gran hooke/history (m_eff = m)
  granvib-wall  a sphere against fix granvib/wall with its `tangential kt gamma_t mu` keyword
            (when the LAMMPS build accepts it; granvib.soft_input.tangential_keyword)

Usage: /usr/bin/python3 tools/tangential_restitution.py [--out doc/figures]
       [--tc 1e-2,1e-3,1e-4] [--mu 0.25] [--beta0 0.4] [--c 0.91] [--dt-fraction 0.02]
Writes OUT/tangential_restitution.csv (one row per contact kind, t_c and angle) and
OUT/tangential_restitution.png (beta_eff against psi and against Walton's reduced variable
tan(psi) / (mu (1 + c) (1 + 1/q)), with Walton's rule), and prints the departures.
"""
from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))

from granvib import physics  # noqa: E402

Q = 0.4        # LAMMPS' fix nve/sphere: solid spheres, I = 0.4 m r^2
SPACING = 10.0


def lmp_binary() -> Path:
    from granvib import soft_run
    return soft_run.lmp_binary()


def _run(script: str, workdir: Path) -> list[dict]:
    (workdir / "in.collide").write_text(script)
    p = subprocess.run([str(lmp_binary()), "-in", "in.collide", "-log", "none", "-nocite"], cwd=workdir, capture_output=True, text=True,
                       timeout=600)
    out = workdir / "final.dump"
    if p.returncode != 0 or not out.exists():
        log = "".join(x + "\n" for x in (p.stdout + p.stderr).splitlines() if "ERROR" in x)
        log = log or (p.stdout + p.stderr).strip()[-2000:]
        raise RuntimeError(f"lmp_granvib failed (exit {p.returncode}):\n{log}")
    lines = out.read_text().splitlines()
    i = lines.index(next(x for x in lines if x.startswith("ITEM: ATOMS")))
    names = lines[i].split()[2:]
    rows = []
    for line in lines[i + 1:]:
        if line.strip():
            rows.append(dict(zip(names, (float(x) for x in line.split()))))
    rows.sort(key=lambda r: r["id"])
    return rows


def _write_data(path: Path, atoms: list, box) -> None:
    """The collisions' atoms (type, x, y, z, diameter, mass, velocity) as a LAMMPS data file
    (atom_style sphere: density = mass / (pi d^3 / 6))."""
    L = ["collisions", "", f"{len(atoms)} atoms", "2 atom types", ""]
    L += [f"{lo!r} {hi!r} {a}lo {a}hi" for (lo, hi), a in zip(box, "xyz")]
    L += ["", "Atoms # sphere", ""]
    for i, (t, x, y, z, d, m, _) in enumerate(atoms, 1):
        L.append(f"{i} {t} {d!r} {m / (math.pi * d ** 3 / 6.0)!r} {x!r} {y!r} {z!r}")
    L += ["", "Velocities", ""]
    for i, (*_, v) in enumerate(atoms, 1):
        L.append(f"{i} {v[0]!r} {v[1]!r} {v[2]!r} 0 0 0")
    path.write_text("\n".join(L) + "\n")


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def collide(kind: str, psis_deg: list[float], tc: float, c: float, beta0: float, mu: float,
            dt_fraction: float = 0.02, workdir: Path | None = None) -> list[dict]:
    """One LAMMPS run of isolated collisions of the given kind, one per angle; returns per angle
    psi (deg), tan_psi, beta_eff, e_eff (normal restitution), walton."""
    dt = dt_fraction * tc
    n = len(psis_deg)
    if kind in ("pair", "granular"):
        d2, m2 = 1.0, 1.0
    elif kind == "bidisperse":
        d2, m2 = 2.0, 8.0
    else:
        d2, m2 = None, None
    r1 = 0.5
    if d2 is not None:
        meff = m2 / (1.0 + m2)
        kn, gn = physics.spring_dashpot(c, tc, meff)
        kt, gt = physics.tangential_spring_dashpot(beta0, tc, meff, Q)
    else:
        meff = 1.0
        kn, gn = physics.spring_dashpot(c, tc, 1.0)
        kt, gt = physics.tangential_spring_dashpot(beta0, tc, 1.0, Q)
    L = []
    a = L.append
    a("units lj\natom_style sphere\ndimension 3\nnewton on\ncomm_modify vel yes")
    a("boundary f f f")
    R = 5.0
    if kind == "granvib-wall":
        box = ((-R - 1, R + 1), (-R - 1, R + 1), (-1.0, n * SPACING + 1))
    else:
        box = ((-5.0, n * SPACING + 5), (-5.0, 5.0), (-5.0, 5.0))
    gap = 0.25 * math.cos(math.radians(max(psis_deg))) * dt   # contact within the first step
    atoms = []
    for k, psi in enumerate(psis_deg):
        # relative speed 1 at every angle: the spheres move by at most t_c (in d) in a contact
        vn, vt = math.cos(math.radians(psi)), math.sin(math.radians(psi))
        if d2 is not None:         # two spheres along z, the tangential motion along x
            x = k * SPACING
            # centre of mass at rest: v1 = +m2/(1+m2) * rel, v2 = -1/(1+m2) * rel
            w1, w2 = m2 / (1.0 + m2), 1.0 / (1.0 + m2)
            atoms.append((1, x, 0.0, -r1, 1.0, 1.0, (w1 * vt, 0.0, w1 * vn)))
            atoms.append((2, x, 0.0, 0.5 * d2 + gap, d2, m2, (-w2 * vt, 0.0, -w2 * vn)))
        elif kind == "wall":       # a sphere onto the plane z = 0, tangential along x
            atoms.append((1, k * SPACING, 0.0, r1 + gap, 1.0, 1.0, (vt, 0.0, -vn)))
        else:                      # a sphere onto the cylinder x^2 + y^2 = R^2 along +x
            atoms.append((1, R - r1 - gap, 0.0, k * SPACING, 1.0, 1.0, (vn, 0.0, vt)))
    a("read_data collide.data")
    if kind == "pair":
        a(f"pair_style gran/hooke/history {kn!r} {kt!r} {gn!r} {gt!r} {mu!r} 1")
        a("pair_coeff * *")
    elif kind in ("granular", "bidisperse"):
        a("pair_style granular")
        a(f"pair_coeff * * hooke {kn!r} {gn!r} damping mass_velocity tangential linear_history "
          f"{kt!r} {gt / gn if gn else 0.0!r} {mu!r}")
    else:
        a(f"pair_style gran/hooke 1.0 0.0 0.0 0.0 0.0 0")     # no pairs meet: spacing
        a("pair_coeff * *")
        if kind == "wall":
            a(f"fix w all wall/gran hooke/history {kn!r} {kt!r} {gn!r} {gt!r} {mu!r} 1 "
              "zplane 0.0 NULL")
        else:
            a(f"fix w all granvib/wall {R!r} {c!r} {kn!r} center 0.0 0.0 tangential {kt!r} "
              f"{gt!r} {mu!r}")
    a("neighbor 0.3 bin\nneigh_modify delay 0 every 1 check yes")
    a("fix integrate all nve/sphere")
    a(f"timestep {dt!r}")
    steps = int(math.ceil(1.5 * tc / dt)) + 5
    a(f"run {steps}")
    a("write_dump all custom final.dump id x y z vx vy vz omegax omegay omegaz radius mass "
      "modify format float %.17g")
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="granvib-beta-")
        workdir = Path(tmp.name)
    try:
        _write_data(workdir / "collide.data", atoms, box)
        rows = _run("\n".join(L) + "\n", workdir)
    finally:
        if tmp is not None:
            tmp.cleanup()
    out = []
    per = 2 if d2 is not None else 1
    for k, psi in enumerate(psis_deg):
        v0 = atoms[per * k:per * k + per]
        v1 = rows[per * k:per * k + per]
        if per == 2:
            nrm = (0.0, 0.0, 1.0)           # from sphere 1 to sphere 2

            def rel(r1_, r2_, v1_, v2_, w1_, w2_):
                wsum = tuple(r1_ * p + r2_ * s for p, s in zip(w1_, w2_))
                spin = _cross(wsum, nrm)
                return tuple(a_ - b_ + s for a_, b_, s in zip(v1_, v2_, spin))
            u0 = rel(0.5, 0.5 * d2, v0[0][6], v0[1][6], (0, 0, 0), (0, 0, 0))
            f = [(r["vx"], r["vy"], r["vz"]) for r in v1]
            w = [(r["omegax"], r["omegay"], r["omegaz"]) for r in v1]
            u1 = rel(v1[0]["radius"], v1[1]["radius"], f[0], f[1], w[0], w[1])
        else:
            nrm = (0.0, 0.0, -1.0) if kind == "wall" else (1.0, 0.0, 0.0)   # toward the wall
            u0 = v0[0][6]
            r = v1[0]
            spin = _cross((r["omegax"], r["omegay"], r["omegaz"]),
                          tuple(r["radius"] * x for x in nrm))
            u1 = (r["vx"] + spin[0], r["vy"] + spin[1], r["vz"] + spin[2])
        un0 = sum(x * y for x, y in zip(u0, nrm))
        un1 = sum(x * y for x, y in zip(u1, nrm))
        t0 = tuple(x - un0 * y for x, y in zip(u0, nrm))
        t1 = tuple(x - un1 * y for x, y in zip(u1, nrm))
        tt = sum(x * x for x in t0)
        beta = -sum(x * y for x, y in zip(t1, t0)) / tt if tt > 0 else float("nan")
        tan_psi = math.sqrt(tt) / abs(un0)
        out.append({"kind": kind, "tc": tc, "psi_deg": psi, "tan_psi": tan_psi,
                    "reduced": tan_psi / (mu * (1.0 + c) * (1.0 + 1.0 / Q)),
                    "beta_eff": beta, "e_eff": -un1 / un0,
                    "walton": physics.walton_beta(tan_psi, beta0, mu, c, Q)})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(HERE.parent / "doc" / "figures"))
    ap.add_argument("--tc", default="1e-2,1e-3,1e-4")
    ap.add_argument("--mu", type=float, default=0.25)
    ap.add_argument("--beta0", type=float, default=0.4)
    ap.add_argument("--c", type=float, default=0.91)
    ap.add_argument("--dt-fraction", type=float, default=0.02)
    ap.add_argument("--kinds", default="pair,granular,bidisperse,wall,granvib-wall")
    a = ap.parse_args(argv)
    from granvib import soft_input
    tcs = [float(x) for x in a.tc.split(",")]
    psis = [0.5, 1, 2, 4, 6, 8, 10, 12.5, 15, 17.5, 20, 22.5, 25, 27.5, 30, 32.5, 35, 37.5, 40,
            42.5, 45, 47.5, 50, 52.5, 55, 57.5, 60, 62.5, 65, 67.5, 70, 72.5, 75, 77.5, 80, 82.5,
            85, 87.5, 89]
    kinds = a.kinds.split(",")
    if "granvib-wall" in kinds and not soft_input.tangential_keyword(lmp_binary()):
        print("granvib-wall: this lmp_granvib's fix granvib/wall has no `tangential` keyword: "
              "skipped", file=sys.stderr)
        kinds.remove("granvib-wall")
    rows = []
    for kind in kinds:
        for tc in (tcs if kind in ("pair", "granular") else tcs[1:2] or tcs):
            rows += collide(kind, psis, tc, a.c, a.beta0, a.mu, a.dt_fraction)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["kind", "tc", "psi_deg", "tan_psi", "reduced", "beta_eff", "e_eff", "walton"]
    with open(out / "tangential_restitution.csv", "w") as f:
        f.write(f"# beta_eff of the soft model (granvib.physics) in LAMMPS, c = {a.c}, "
                f"beta0 = {a.beta0}, mu = {a.mu}, q = {Q}, dt = {a.dt_fraction} t_c; "
                "tools/tangential_restitution.py\n")
        f.write(",".join(cols) + "\n")
        for r in rows:
            f.write(",".join(r[c] if c == "kind" else f"{r[c]:.10g}" for c in cols) + "\n")
    # departures
    for kind in kinds:
        for tc in sorted({r["tc"] for r in rows if r["kind"] == kind}, reverse=True):
            rr = [r for r in rows if r["kind"] == kind and r["tc"] == tc]
            dev = max(rr, key=lambda r: abs(r["beta_eff"] - r["walton"]))
            e = sum(r["e_eff"] for r in rr) / len(rr)
            print(f"{kind:12s} t_c = {tc:g}: max |beta_eff - walton| = "
                  f"{abs(dev['beta_eff'] - dev['walton']):.4f} at psi = {dev['psi_deg']:g} deg "
                  f"(beta_eff {dev['beta_eff']:.4f}, walton {dev['walton']:.4f}); "
                  f"psi = 0.5 deg: {rr[0]['beta_eff']:.4f}; mean e_eff {e:.5f}")
    plot(rows, out / "tangential_restitution.png", a)
    return 0


def plot(rows, path: Path, a) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.3))
    style = {"pair": "-", "granular": "--", "bidisperse": ":", "wall": "-.", "granvib-wall": "-."}
    for kind in dict.fromkeys(r["kind"] for r in rows):
        for tc in sorted({r["tc"] for r in rows if r["kind"] == kind}, reverse=True):
            rr = [r for r in rows if r["kind"] == kind and r["tc"] == tc]
            lab = f"{kind}, t_c = {tc:g}"
            mk = {1e-2: "o", 1e-3: "s", 1e-4: "^"}.get(tc, "x")
            ax[0].plot([r["psi_deg"] for r in rr], [r["beta_eff"] for r in rr], style[kind],
                       marker=mk, ms=3, lw=1, label=lab)
            ax[1].plot([r["reduced"] for r in rr], [r["beta_eff"] for r in rr], style[kind],
                       marker=mk, ms=3, lw=1, label=lab)
    psi = np.linspace(0.05, 89.9, 600)
    tp = np.tan(np.radians(psi))
    w = [physics.walton_beta(t, a.beta0, a.mu, a.c, Q) for t in tp]
    red = tp / (a.mu * (1 + a.c) * (1 + 1 / Q))
    ax[0].plot(psi, w, "k-", lw=2, alpha=0.5, label="Walton's rule")
    ax[1].plot(red, w, "k-", lw=2, alpha=0.5, label="Walton's rule")
    ax[0].set_xlabel("impact angle psi = atan(|u_t| / v_n) (deg)")
    ax[1].set_xlabel("tan(psi) / (mu (1 + c) (1 + 1/q))")
    ax[1].set_xscale("log")
    for x in ax:
        x.set_ylabel("tangential restitution beta")
        x.axhline(0, color="0.8", lw=0.5)
        x.set_ylim(-1.05, 1.0)
    ax[0].legend(fontsize=7)
    fig.suptitle(f"soft contact (LAMMPS, granvib.physics) against Walton's rule: c = {a.c}, "
                 f"beta0 = {a.beta0}, mu = {a.mu}, q = {Q}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    sys.exit(main())
