/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: vibrating planar base (sawtooth or sine) with a linear
   spring-dashpot contact of exact restitution c_b.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(granvib/base,FixGranvibBase);
// clang-format on
#else

#ifndef LMP_FIX_GRANVIB_BASE_H
#define LMP_FIX_GRANVIB_BASE_H

#include "fix_granvib_contact.h"
#include "granvib_physics.h"

namespace LAMMPS_NS {

class FixGranvibBase : public FixGranvibContact {
 public:
  FixGranvibBase(class LAMMPS *, int, char **);
  void setup(int) override;
  void reset_dt() override;

  double current_time() const;
  // for fix granvib/ledger
  double frequency() const { return motion.frequency; }
  double amplitude() const { return motion.amplitude; }

 private:
  granvib::BaseMotion motion;
  double t_ref, dt_ref;
  bigint step_ref;

  void contact_forces() override;
  void contact_forces_tangential(double zb, double vb);
  double local_power() const override;
  void init_geometry() override;
  void check_atoms() override;
  void vector_values(const double *sum, double *out) override;
  int pack_restart_head(double *) override;
  int unpack_restart_head(const double *) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
