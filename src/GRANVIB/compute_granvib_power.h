/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: power that pair contacts put into the z (par) and the
   x, y (perp) kinetic energy, per atom and in total.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(granvib/power,ComputeGranvibPower);
// clang-format on
#else

#ifndef LMP_COMPUTE_GRANVIB_POWER_H
#define LMP_COMPUTE_GRANVIB_POWER_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeGranvibPower : public Compute {
 public:
  ComputeGranvibPower(class LAMMPS *, int, char **);
  ~ComputeGranvibPower() override;
  void init() override;
  void init_list(int, class NeighList *) override;
  void compute_vector() override;
  void compute_peratom() override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  // for fix granvib/ledger: stored elastic energy of the pair contacts on this rank
  double elastic_local();

 private:
  class NeighList *list;
  double kn, gamman;
  int limit_damping, freeze_group_bit;

  int nmax;
  double **power;    // per-atom (par, perp)
  double **vel;      // per owned+ghost atom: full-step v (0..2) and force-step v (3..5)

  // the last evaluation: this rank's totals, its step, whether in setup, whether per atom
  double tot_local[2];
  bigint eval_step;
  int eval_setup, eval_peratom;

  void check_pair();
  bool evaluated(int peratom) const;
  void evaluate(int peratom);
};

}    // namespace LAMMPS_NS

#endif
#endif
