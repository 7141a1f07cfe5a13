"""GRANVIB styles on a subset group, and stock walls beside them. A base or wall whose group
leaves out atoms that a time integrator moves stops with an error naming the integrator, the
count and the first atom IDs (instead of LAMMPS' "Lost atoms" after they fall through the base);
on a group that holds every moving atom the styles work and the ledger closes. A stock wall
(wall/gran, wall/gran/region, wall/reflect) beside fix granvib/ledger is refused by name: its
work would be booked as pair work."""
import pytest

from conftest import run_lmp, tagged
from test_guard_rails import (BASE_HIGH, EB, LEDGER_PRINT, RPAR, RPERP, bed, expect_error)

# the bed's lattice atoms below z = 2 (IDs 1-45) and the rest (46-90)
LOWER = "region low block INF INF INF INF INF 2.0 units box\ngroup lower region low\n"
UPPER_IDS = "46, 47, 48, 49, 50"
N_UPPER = 45


def styles(group, base_group=None, wall_group=None):
    bg = base_group or group
    wg = wall_group or group
    return (BASE_HIGH.replace("fix base all", f"fix base {bg}")
            + f"fix wall {wg} granvib/wall 5.0 ${{gv_c_wall}} ${{gv_kn_wall}}\n"
            + f"compute pow {group} granvib/power\n"
            + f"fix ledger {group} granvib/ledger base base wall wall power pow\n")


def test_lower_group_count(tmp_path, lmp_exists):
    """The split the error cases below rely on: 45 atoms below z = 2, 45 above."""
    _, out = run_lmp(bed() + LOWER + 'print "COUNT $(count(lower)) $(count(all))"\n', tmp_path)
    assert tagged(out, "COUNT") == [45.0, 45.0 + N_UPPER]


SUBSET = [
    ("all_styles_on_lower", styles("lower") + "run 10\n",
     f"Fix granvib/base: {N_UPPER} atoms integrated by fix integ (group all) are outside its group "
     f"lower (atom IDs {UPPER_IDS}, ...); the base holds only the atoms of its group, these would "
     "fall through the base: use a group that holds every integrated atom"),
    ("wall_on_lower", styles("all", wall_group="lower").replace("fix ledger all",
                                                                "fix ledger all") + "run 10\n",
     f"Fix granvib/wall: {N_UPPER} atoms integrated by fix integ (group all) are outside its group "
     f"lower (atom IDs {UPPER_IDS}, ...); the wall holds only the atoms of its group, these would "
     "pass through the wall"),
]


@pytest.mark.parametrize("np", [1, 2])
@pytest.mark.parametrize("name,cmds,msg", SUBSET, ids=[c[0] for c in SUBSET])
def test_subset_group_error(tmp_path, lmp_exists, name, cmds, msg, np):
    expect_error(tmp_path, bed() + LOWER + cmds, msg, np=np)


def test_subset_group_works(tmp_path, lmp_exists):
    """The bed on group bed, integrated by its own fix, beside atoms outside every GRANVIB group
    that nothing integrates (held at z = 20, out of reach): the styles work for their group and
    the ledger closes."""
    text = bed().replace("atom_style sphere", "atom_style sphere\natom_modify map array")
    text = text.replace("fix integ all nve/sphere", "fix integ bed nve/sphere")
    text = text.replace("velocity all create", "group bed region fill\nvelocity bed create")
    text += ("create_atoms 1 single 0 0 20 units box\ncreate_atoms 1 single 2 0 20 units box\n"
             "set group all diameter 1.0\nset group all density 1.909859317102744\n"
             'print "COUNT $(count(bed)) $(count(all))"\n'
             + styles("bed") + "run 1500\n" + 'print "HIGH $(z[91]) $(z[92])"\n'
             + LEDGER_PRINT)
    _, out = run_lmp(text, tmp_path)
    assert tagged(out, "COUNT") == [90.0, 92.0]
    assert tagged(out, "HIGH") == [20.0, 20.0]
    led = tagged(out, "LEDGER")
    assert led[EB] > 1.0
    assert abs(led[RPAR]) < 1e-9 * abs(led[EB]) + 1e-9
    assert abs(led[RPERP]) < 1e-9 * abs(led[EB]) + 1e-9


WALLS = [
    ("wall_gran_lid", "fix lid all wall/gran hooke 2000.0 NULL 50.0 NULL 0.5 0 zplane NULL 25.0\n",
     "wall/gran"),
    ("wall_gran_region", "region lidr plane 0 0 25 0 0 -1 units box\n"
     "fix lid all wall/gran/region hooke 2000.0 NULL 50.0 NULL 0.5 0 region lidr\n",
     "wall/gran/region"),
    ("wall_reflect", "fix lid all wall/reflect zhi EDGE\n", "wall/reflect"),
]


@pytest.mark.parametrize("name,lid,style", WALLS, ids=[c[0] for c in WALLS])
def test_stock_wall_refused(tmp_path, lmp_exists, name, lid, style):
    expect_error(tmp_path, bed() + lid + styles("all") + "run 10\n",
                 f"Fix granvib/ledger: fix lid (style {style}) is a wall the ledger cannot book "
                 "(its work would be counted as pair work and beta would be wrong); a side wall "
                 "the ledger books is fix granvib/wall (keyword wall): unfix lid or the ledger")


def test_stock_wall_without_ledger_runs(tmp_path, lmp_exists):
    """Without a ledger nothing is booked: a wall/gran lid beside the base and wall runs."""
    text = (bed() + WALLS[0][1] + BASE_HIGH + "fix wall all granvib/wall 5.0 ${gv_c_wall} "
            "${gv_kn_wall}\nrun 200\n" + 'print "WORK $(f_base[1])"\n')
    _, out = run_lmp(text, tmp_path)
    assert tagged(out, "WORK")[0] != 0.0
