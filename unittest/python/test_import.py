"""Skeleton: the Python route registers GRANVIB styles in Debian's LAMMPS."""
import granvib


def test_styles_listed():
    names = {name for _, name in granvib.styles()}
    assert "granvib/base" in names, names


def test_lammps_instance_knows_granvib_styles():
    lmp = granvib.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        for kind, name in granvib.styles():
            if kind == "fix":
                assert lmp.has_style("fix", name), name
            elif kind == "compute":
                assert lmp.has_style("compute", name), name
        assert not lmp.has_style("fix", "granvib/does-not-exist")
    finally:
        lmp.close()


# --- the lmp_granvib route end to end: first real style, serial and under MPI -------------------
import os  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402

import pytest  # noqa: E402

LMP = granvib.build_dir() / "bin" / "lmp_granvib"

ROUTE_INPUT = """
units lj
atom_style sphere
dimension 3
boundary f f f
comm_modify vel yes
region box block -4 4 -4 4 -1 20
create_box 1 box
lattice sc 0.5
region fill block -2 2 -2 2 1 4
create_atoms 1 region fill
set type 1 diameter 1.0 density 1.909859317
velocity all create 1.0 4928 loop geom
pair_style gran/hooke 2.0e5 0.0 30.0 0.0 0.0 0
pair_coeff * *
neighbor 0.3 bin
neigh_modify delay 0
fix grav all gravity 1.0 vector 0 0 -1
fix nve all nve/sphere
fix base all granvib/base 0.1 1.0 0.88 2.0e5
fix_modify base energy no
timestep 1.0e-4
thermo_style custom step atoms f_base[1] f_base[2] f_base[3]
thermo 1000
run 4500
print "ROUTE-OK atoms=$(atoms) eb=$(f_base[1]:%.15g)"
"""


def _run_lmp(tmp_path, np=1):
    (tmp_path / "in.route").write_text(ROUTE_INPUT)
    cmd = [str(LMP), "-in", "in.route", "-log", "none", "-nocite"]
    if np > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    return subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env=clean_mpi_env())


def clean_mpi_env():
    """The environment without the OMPI_/PMIX_ variables that an in-process LAMMPS (singleton
    MPI_Init, e.g. granvib.lammps() in an earlier test) leaves behind: they break a child mpirun."""
    return {k: v for k, v in os.environ.items()
            if not k.startswith(("OMPI_", "PMIX_", "OPAL_", "PRTE_"))}


def test_lmp_granvib_help_lists_styles():
    out = subprocess.run([str(LMP), "-h"], capture_output=True, text=True, timeout=60,
                         env=dict(os.environ, PAGER="cat")).stdout
    head = out.split("Large-scale Atomic")[0]
    for kind, name in granvib.styles():
        assert f"{kind} {name}" in head
    assert "fix granvib/base" in head


@pytest.mark.parametrize("np", [1, 2])
def test_lmp_granvib_runs_granvib_base(tmp_path, np):
    if np > 1 and shutil.which("mpirun") is None:
        pytest.fail("mpirun missing: tools/setup.sh installs openmpi-bin")
    r = _run_lmp(tmp_path, np)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "ERROR" not in r.stdout
    assert "ROUTE-OK atoms=100 " in r.stdout, r.stdout[-2000:]
    eb = float(r.stdout.split("ROUTE-OK")[1].split("eb=")[1].split()[0])
    assert eb != 0.0    # particles reached the moving base within 4500 steps
    _EB[np] = eb
    if np > 1:
        assert "MPI processor grid" in r.stdout and "1 by 1 by 1 MPI" not in r.stdout
        if 1 in _EB:    # same trajectory up to summation order: ledger equal to 1e-8 relative
            assert eb == pytest.approx(_EB[1], rel=1e-8)


_EB = {}


def test_unknown_style_is_a_lammps_error(tmp_path):
    (tmp_path / "in.bad").write_text("units lj\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\n"
                                     "fix x all granvib/nope 1\n")
    r = subprocess.run([str(LMP), "-in", "in.bad", "-log", "none"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert "Unrecognized fix style 'granvib/nope'" in r.stdout + r.stderr
