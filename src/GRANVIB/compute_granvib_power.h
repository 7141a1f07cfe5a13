/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: power that pair contacts put into the z (par) and the
   x, y (perp) kinetic energy and into the rotational kinetic energy (rot),
   per atom and in total.
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(granvib/power,ComputeGranvibPower);
// clang-format on
#else

#ifndef LMP_COMPUTE_GRANVIB_POWER_H
#define LMP_COMPUTE_GRANVIB_POWER_H

#include "compute.h"

#include <string>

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
  // for fix granvib/ledger: whether the current pair style can exert contact torques
  // (tangential friction, rolling or twisting); pair style granular counts as one that can
  bool pair_torques() const;
  // for fix granvib/ledger: the largest overlap of two atoms of the group over their contact
  // distance r_i + r_j (global), and the IDs of that pair
  double max_overlap(tagint *ti, tagint *tj);

 private:
  void grow_peratom();
  class NeighList *list;
  double kn, gamman;
  int limit_damping, freeze_group_bit;
  enum { LAW_HOOKE, LAW_HERTZ, LAW_OTHER };
  int pair_law;                     // the force law of the pair style, for the timestep check
  double kn_pair, gamman_pair;      // its coefficients (gran/hooke, gran/hooke/history, hertz)
  int hooke_normal;    // gran/hooke(/history) with normal forces only: pair re-evaluation
  int contact_mode;    // 1: per contact, half to each atom; 0: per atom from the pair forces
  std::string id_fix;
  class FixGranvibPairForce *fixpair;

  int nmax;
  double **power;    // per-atom (par, perp, rot)
  double **vel;      // per owned+ghost atom: full-step v (0..2) and force-step v (3..5)

  // the last evaluation: this rank's totals, its step, whether in setup, whether per atom
  double tot_local[3];
  bigint eval_step;
  int eval_setup, eval_peratom;

  void check_pair();
  void check_pair_timestep();
  bool evaluated(int peratom) const;
  void evaluate(int peratom);
  void evaluate_atoms(int peratom);
};

}    // namespace LAMMPS_NS

#endif
#endif
