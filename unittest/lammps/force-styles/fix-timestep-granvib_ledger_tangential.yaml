---
lammps_version: 4 Jul 2026
tags: no_respa
date_generated: Thu Dec 24 03:09:47 2026
epsilon: 1e-12
timestep: 0.0001
skip_tests:
prerequisites: |
  atom sphere
  pair gran/hooke
  fix nve/sphere
  fix gravity
  fix granvib/base
  fix granvib/wall
  compute granvib/power
  fix granvib/ledger
pre_commands: ""
post_commands: |
  pair_style gran/hooke ${gv_kn_pp} 0.0 ${gv_gamma_pp} 0.0 0.0 0
  pair_coeff * *
  fix integ all nve/sphere
  fix grav all gravity 1.0 vector 0 0 -1
  fix base all granvib/base 0.05 1.13 ${gv_c_base} ${gv_kn_base} tangential $(2.0/7.0*v_gv_kn_base) 20.0 0.4
  fix wall all granvib/wall 2.5 ${gv_c_wall} ${gv_kn_wall} tangential $(2.0/7.0*v_gv_kn_wall) 20.0 0.02
  compute pow all granvib/power
  fix test all granvib/ledger base base wall wall power pow
input_file: in.granvib
input_coeffs: coeffs.granvib
natoms: 6
...
