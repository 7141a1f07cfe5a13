/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: inelastic cylinder wall about an axis parallel to z with a
   linear spring-dashpot contact of exact restitution c_w.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(granvib/wall,FixGranvibWall);
// clang-format on
#else

#ifndef LMP_FIX_GRANVIB_WALL_H
#define LMP_FIX_GRANVIB_WALL_H

#include "fix_granvib_contact.h"

namespace LAMMPS_NS {

class FixGranvibWall : public FixGranvibContact {
 public:
  FixGranvibWall(class LAMMPS *, int, char **);

 private:
  double radius_wall, xc, yc;

  void contact_forces() override;
  double local_power() const override;
  void init_sizes() override;
  void init_geometry() override;
  void check_atoms() override;
  int pack_restart_head(double *) override;
  int unpack_restart_head(const double *) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
