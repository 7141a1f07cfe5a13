"""LAMMPS' coding-standard scripts (tools/coding_standard of the current LAMMPS sources that
tools/setup.sh fetches: whitespace, permissions, homepage, errordocs, versiontags, fmtlib) find
nothing in src/GRANVIB and doc/src, laid out as in a LAMMPS tree. Each script is also shown a
copy with one planted defect of its kind and must report it. Skipped, with the reason, where the
set-up could not fetch the sources."""
import os
import shutil
import stat
import subprocess

import pytest

from conftest import ROOT

SCRIPTS = ["whitespace", "permissions", "homepage", "errordocs", "versiontags", "fmtlib"]


def lammps_tree():
    p = subprocess.run([os.path.join(ROOT, "tools", "lammps_sources.sh"), "--cached", "sid"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                       env=dict(os.environ, GRANVIB_BUILD=os.environ.get(
                           "GRANVIB_BUILD", os.path.join(ROOT, "build"))))
    if p.returncode != 0:
        return None, p.stdout.strip()
    return p.stdout.split()[-1], ""


TREE, WHY = lammps_tree()
pytestmark = pytest.mark.skipif(TREE is None, reason=f"no LAMMPS sources: {WHY}")


def layout(dest):
    """src/GRANVIB and doc/src as in a LAMMPS tree."""
    shutil.copytree(os.path.join(ROOT, "src", "GRANVIB"), os.path.join(dest, "src", "GRANVIB"))
    os.makedirs(os.path.join(dest, "doc", "src"))
    for f in os.listdir(os.path.join(ROOT, "doc", "src")):
        if f.endswith(".rst"):
            shutil.copy(os.path.join(ROOT, "doc", "src", f), os.path.join(dest, "doc", "src", f))
    return dest


def check(script, where):
    p = subprocess.run(["/usr/bin/python3",
                        os.path.join(TREE, "tools", "coding_standard", script + ".py"), str(where)],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                       timeout=120)
    return p.returncode, p.stdout


@pytest.mark.parametrize("script", SCRIPTS)
def test_lammps_coding_standard(tmp_path, script):
    rc, out = check(script, layout(str(tmp_path / "tree")))
    assert rc == 0 and out.strip() == "", out


# one defect per script, planted in a copy: (script, file, how)
PLANTED = {
    "whitespace": ("src/GRANVIB/fix_granvib_base.cpp", lambda t: t.replace(";\n", "; \n", 1)),
    "homepage": ("doc/src/fix_granvib_base.rst",
                 lambda t: t + "\nSee https://lammps.sandia.gov/doc/fix.html\n"),
    "errordocs": ("src/GRANVIB/fix_granvib_base.h",
                  lambda t: t + "\n/* ERROR/WARNING messages:\n\nE: Illegal ...\n\n*/\n"),
    "versiontags": ("doc/src/fix_granvib_base.rst",
                    lambda t: t.replace("Description\n", ".. versionadded:: TBD\n\nDescription\n", 1)),
    "fmtlib": ("src/GRANVIB/fix_granvib_base.cpp",
               lambda t: t.replace("  dt_ref = update->dt;\n", "  dt_ref = update->dt;\n"
                                   "  fmt::print(\"dt {}\\n\", dt_ref);\n", 1)),
}


@pytest.mark.parametrize("script", SCRIPTS)
def test_planted_defect_is_found(tmp_path, script):
    tree = layout(str(tmp_path / "tree"))
    if script == "permissions":
        f = os.path.join(tree, "src", "GRANVIB", "fix_granvib_base.cpp")
        os.chmod(f, os.stat(f).st_mode | stat.S_IXUSR)
    else:
        rel, how = PLANTED[script]
        f = os.path.join(tree, rel)
        with open(f) as fh:
            text = fh.read()
        new = how(text)
        assert new != text
        with open(f, "w") as fh:
            fh.write(new)
    rc, out = check(script, tree)
    assert rc != 0 or out.strip() != "", f"{script} found nothing in a planted copy"
