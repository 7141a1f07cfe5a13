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

#include "fix.h"
#include "granvib_physics.h"
#include "granvib_tally.h"

namespace LAMMPS_NS {

class FixGranvibBase : public Fix {
 public:
  FixGranvibBase(class LAMMPS *, int, char **);
  ~FixGranvibBase() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void end_of_step() override;
  void post_run() override;
  void reset_dt() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  double memory_usage() override;

  // for fix granvib/ledger: this rank's tallies
  double energy_local() const { return tally.value(); }    // cumulative work on my atoms
  double power_local() const { return power_now; }         // sum f_b . v at the last step
  double elastic_local() const { return elastic_now; }     // sum kn delta^2 / 2 now
  double current_time() const;

 private:
  granvib::BaseMotion motion;
  double kn, cb, gamma1;    // damping rate of a unit mass (gamma = gamma1 / sqrt(m))
  double t_ref, dt_ref;
  bigint step_ref;

  int nmax, ncontact;
  int *clist;       // local indices of atoms touching the base (post_force -> end_of_step)
  double *cforce;   // their base force (z)
  double power_now, elastic_now;
  granvib_tally::Trapezoid tally;

  bigint reduced_step;
  double vector_all[4];

  void contact_forces();
  double local_power() const;
};

}    // namespace LAMMPS_NS

#endif
#endif
