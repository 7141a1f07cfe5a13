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
