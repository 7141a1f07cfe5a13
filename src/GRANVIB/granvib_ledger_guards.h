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

  // two states of the ledger's continuity guards differ (relative to scale)
  inline bool differs(double a, double b, double scale)
  {
    return std::fabs(a - b) > 1.0e-9 * scale + 1.0e-300;
  }

}    // namespace granvib_ledger
}    // namespace LAMMPS_NS

#endif
