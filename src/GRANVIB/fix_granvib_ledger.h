/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: energy ledger of a vibrofluidized bed (base, wall, pair
   contacts by direction, gravity, kinetic energy by direction) that closes
   to round-off under velocity Verlet.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(granvib/ledger,FixGranvibLedger);
// clang-format on
#else

#ifndef LMP_FIX_GRANVIB_LEDGER_H
#define LMP_FIX_GRANVIB_LEDGER_H

#include "fix.h"
#include "granvib_tally.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixGranvibLedger : public Fix {
 public:
  FixGranvibLedger(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  void post_run() override;
  void reset_dt() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  enum {
    TIME, EBASE, EWALL, EPP_PAR, EPP_PERP, DPHI, DK_PAR, DK_PERP, DELASTIC,
    RES_PAR, RES_PERP, BETA, BETA_WALL, DK_ROT, EPP_ROT, RES_ROT, EBASE_PERP, EBASE_ROT,
    EWALL_PAR, EWALL_ROT, NVALUES
  };

 private:
  std::string id_base, id_wall, id_power;
  class FixGranvibBase *base;
  class FixGranvibWall *wall;
  class ComputeGranvibPower *power;
  std::vector<class Fix *> gravity;
  std::vector<double *> gvec;
  std::vector<double> gvec_run;    // the gravity vectors at setup (constant during a run)

  // the state at the end of the last run (or at write_restart): what the next run must start
  // from; a difference is a change the ledger cannot book (delete_atoms, velocity, ...)
  enum { S_COUNT, S_MASS, S_KPAR, S_KPERP, S_GRAV, S_EBASE, S_EWALL, S_GZ, S_KROT, NSNAP };
  int snap_valid;
  double snap[NSNAP];
  bigint natoms_run, count_run;

  int started, segment_open;
  int rot_pending;    // restart record without the rotational state: start it at the next setup
  double t_ref, dt_ref;
  bigint step_ref;

  // reference values at the start (global); the base's x-y and spin work, the wall's z and
  // spin work (keyword tangential of those fixes)
  double eb0, ew0, k0[3], g0, u0;
  double ech0[4];
  // end-point corrections of the Verlet identity (global): par, perp, rot
  double corr_closed[3], c_start[3], dt_seg;
  // pair work on this rank: par, perp, and the work of the torques on the spin (rot)
  granvib_tally::Trapezoid epp[3];

  bigint reduced_step;
  double vector_all[NVALUES];

  // numerical-safety warnings given (once per ledger); pair work, base and wall work at setup
  enum { WARN_OVERLAP = 1, WARN_WORK = 2 };
  int warned;
  double run_start[3];

  // granvib_ledger_guards.cpp
  void resolve(bool strict);
  void take_snapshot(double *s) const;
  void check_snapshot() const;
  void check_during_run();
  void check_gravity_direction() const;
  void check_integrator() const;
  void check_overlaps();
  void check_pair_work();
  // granvib_ledger_restart.cpp: the older record format (no rotational state)
  void restart_norot(const double *list);
  // the base's and wall's channel work on this rank: base perp, base rot, wall par, wall rot
  void channel_energy_local(double *e) const;
  // fix_granvib_ledger.cpp
  double wall_energy_local() const;
  double elapsed() const;
  void pp_power_local(double *p) const;
  // global values (one MPI_Allreduce each, for setup, post_run, restart) and their local parts
  void kinetic(double *k) const;
  void kinetic_local(double *loc) const;
  double gravity_sum() const;
  double gravity_local() const;
  double elastic_all() const;
  double elastic_here() const;
  void correction_now(double *c) const;
  void correction_local(double *loc) const;
  void gravity_force(int i, double *fg) const;
};

}    // namespace LAMMPS_NS

#endif
#endif
