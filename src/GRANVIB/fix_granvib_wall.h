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

#include "fix.h"
#include "granvib_physics.h"
#include "granvib_tally.h"

namespace LAMMPS_NS {

class FixGranvibWall : public Fix {
 public:
  FixGranvibWall(class LAMMPS *, int, char **);
  ~FixGranvibWall() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void end_of_step() override;
  void post_run() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  double memory_usage() override;

  // for fix granvib/ledger: this rank's tallies
  double energy_local() const { return tally.value(); }    // cumulative work on my atoms
  double power_local() const { return power_now; }         // sum f_w . v at the last step
  double elastic_local() const { return elastic_now; }     // sum kn delta^2 / 2 now

 private:
  double radius_wall, xc, yc;
  double kn, cw, gamma1;    // damping rate of a unit mass (gamma = gamma1 / sqrt(m))

  int nmax, ncontact;
  int *clist;         // local indices of atoms touching the wall (post_force -> end_of_step)
  double **cforce;    // their wall force (x, y)
  double power_now, elastic_now;
  granvib_tally::Trapezoid tally;

  bigint reduced_step;
  double vector_all[2];

  void contact_forces();
  double local_power() const;
};

}    // namespace LAMMPS_NS

#endif
#endif
