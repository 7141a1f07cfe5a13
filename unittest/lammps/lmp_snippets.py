"""Input fragments shared by the LAMMPS error tests (unittest/lammps/test_errors.py and
unittest/extremes/test_bad_input.py): a one-atom box with the shipped contact parameters."""

SETUP = """
include {pot}
units lj
atom_style {style}
boundary {bnd}
comm_modify vel yes
region box block -6 6 -6 6 -1 10 units box
create_box 1 box
create_atoms 1 single 0 0 2 units box
"""
SPHERE = """
set group all diameter 1.0
set group all density 1.909859317102744
pair_style gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0
pair_coeff * *
fix integ all nve/sphere
timestep ${gv_dt}
"""
BASE = "fix base all granvib/base 0.348 1.13 ${gv_c_base} ${gv_kn_base}\n"
WALL = "fix wall all granvib/wall 5.0 ${gv_c_wall} ${gv_kn_wall}\n"
POW = "compute pow all granvib/power\n"
