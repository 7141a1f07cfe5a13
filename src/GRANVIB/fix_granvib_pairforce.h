/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: per-atom pair force and torque of the current step
   (internal; created by compute granvib/power for pair styles whose
   contact forces it does not re-evaluate). Right after the pair style has
   computed (pre_reverse, before LAMMPS sums ghost forces and before any
   fix adds its force) f and torque hold exactly the pair contributions;
   they are copied and, with newton_pair on, their ghost parts summed back
   to the owners by a reverse communication of their own.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(GRANVIB/PAIRFORCE,FixGranvibPairForce);
// clang-format on
#else

#ifndef LMP_FIX_GRANVIB_PAIRFORCE_H
#define LMP_FIX_GRANVIB_PAIRFORCE_H

#include "fix.h"

namespace LAMMPS_NS {

class FixGranvibPairForce : public Fix {
 public:
  FixGranvibPairForce(class LAMMPS *, int, char **);
  ~FixGranvibPairForce() override;
  int setmask() override;
  void setup_pre_reverse(int, int) override;
  void pre_reverse(int, int) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  int active;          // set by the compute: take snapshots
  bigint step;         // step of the last snapshot (-1: none)
  double **fpair;      // per owned atom (ghosts summed in): pair force (0..2), torque (3..5)

 private:
  int nmax;
  void snapshot();
};

}    // namespace LAMMPS_NS

#endif
#endif
