/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: what the three source files of fix granvib/ledger share
   (fix_granvib_ledger.cpp: the balance; granvib_ledger_guards.cpp: the
   checks of the other styles and the continuity guards between runs;
   granvib_ledger_restart.cpp: the restart record). Not a style of its own.
------------------------------------------------------------------------- */

#ifndef LMP_GRANVIB_LEDGER_GUARDS_H
#define LMP_GRANVIB_LEDGER_GUARDS_H

#include <cmath>

namespace LAMMPS_NS {
namespace granvib_ledger {

  // moment of inertia prefactor of fix nve/sphere (and nve/sphere/omp) in 3d
  constexpr double INERTIA = 0.4;

  // the numerical-safety warnings: an overlap of two atoms above this fraction of r_i + r_j
  // (checked at setup, every OVERLAP_EVERY steps and at the end of a run); positive pair work
  // above this fraction of the base and wall work and of the kinetic energy (plus the elastic
  // energy the contacts hold)
  constexpr double OVERLAP_WARN = 0.05;
  constexpr int OVERLAP_EVERY = 100;
  constexpr double WORK_FRACTION = 0.01;

  // two states of the ledger's continuity guards differ (relative to scale)
  inline bool differs(double a, double b, double scale)
  {
    return std::fabs(a - b) > 1.0e-9 * scale + 1.0e-300;
  }

}    // namespace granvib_ledger
}    // namespace LAMMPS_NS

#endif
