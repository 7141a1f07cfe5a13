"""The README's LAMMPS sections against the code: every style it lists is registered by a
FixStyle/ComputeStyle macro (and every registered user style is listed), the overlap threshold it
states is the one the ledger uses, the LAMMPS versions it names as tested are the ones
granvib_compat.h names, and the page it points each style to exists."""
import os
import re

from conftest import ROOT

README = open(os.path.join(ROOT, "README.md")).read()
PKG = os.path.join(ROOT, "src", "GRANVIB")


def registered():
    styles = set()
    for f in os.listdir(PKG):
        if f.endswith(".h"):
            text = open(os.path.join(PKG, f)).read()
            styles |= {m.group(2) for m in
                       re.finditer(r"^(FixStyle|ComputeStyle)\(([^,]+),", text, re.M)}
    return styles


def section(title):
    return README.split(f"## {title}\n", 1)[1].split("\n## ", 1)[0]


def test_style_table_matches_registered_styles():
    table = section("The LAMMPS styles")
    listed = set(re.findall(r"`(?:fix|compute) ID group (granvib/\w+)", table))
    # GRANVIB/PAIRFORCE: the internal fix compute granvib/power defines for itself
    assert listed == {s for s in registered() if s.startswith("granvib/")}
    assert registered() - listed == {"GRANVIB/PAIRFORCE"}
    for page in re.findall(r"`(doc/src/\w+\.rst)`", table):
        assert os.path.exists(os.path.join(ROOT, page)), page


def test_overlap_threshold_as_stated():
    m = re.search(r"overlaps above (\d+) % of\s+r_i \+ r_j", README)
    assert m, "the README states no overlap threshold"
    hdr = open(os.path.join(PKG, "granvib_ledger_guards.h")).read()
    value = float(re.search(r"OVERLAP_WARN = ([0-9.]+);", hdr).group(1))
    assert float(m.group(1)) / 100.0 == value


def test_tested_versions_as_in_compat_header():
    m = re.search(r"Your own LAMMPS \(tested: ([^;]+);", README)
    assert m
    readme_versions = [v.strip() for v in m.group(1).split(",")]
    compat = open(os.path.join(PKG, "granvib_compat.h")).read()
    c = re.search(r"\(tested: ([^)]+)\)", compat.replace("\n   ", " "))
    assert c
    assert readme_versions == [v.strip() for v in c.group(1).split(",")]
