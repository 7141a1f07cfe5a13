/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: every LAMMPS-version-specific call in one place.

   Built and tested against LAMMPS 29 Sep 2021 (Debian). Newer LAMMPS (from the
   2022 stable release on) define LAMMPS_VERSION_NUMBER in version.h and use
   neighbor->add_request(), comm->forward_comm(this) / reverse_comm(this) and
   modify->get_fix_by_id(); the 2021 API uses neighbor->request() +
   neighbor->requests[], comm->forward_comm_compute() and modify->find_fix().
   Define GRANVIB_LAMMPS_NEW_API to force the new branch.
------------------------------------------------------------------------- */

#ifndef LMP_GRANVIB_COMPAT_H
#define LMP_GRANVIB_COMPAT_H

#include "comm.h"
#include "compute.h"
#include "error.h"
#include "fix.h"
#include "lammps.h"
#include "modify.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "pair.h"
#include "utils.h"
#include "version.h"

#include <string>

#if defined(LAMMPS_VERSION_NUMBER) && (LAMMPS_VERSION_NUMBER >= 20220324)
#ifndef GRANVIB_LAMMPS_NEW_API
#define GRANVIB_LAMMPS_NEW_API
#endif
#endif

// the gran/hooke coefficients are protected members of PairGranHookeHistory
#if defined(__has_include)
#if __has_include("GRANULAR/pair_gran_hooke_history.h")
#include "GRANULAR/pair_gran_hooke_history.h"
#else
#include "pair_gran_hooke_history.h"
#endif
#else
#include "pair_gran_hooke_history.h"
#endif

namespace LAMMPS_NS {
namespace granvib_compat {

  // a perpetual half neighbor list with per-particle (size) cutoffs for a compute
  // instance_me is protected in Compute: the caller passes it
  inline void request_size_list(LAMMPS *lmp, Compute *c, int instance_me)
  {
#ifdef GRANVIB_LAMMPS_NEW_API
    lmp->neighbor->add_request(c, NeighConst::REQ_SIZE);
#else
    int irequest = lmp->neighbor->request(c, instance_me);
    lmp->neighbor->requests[irequest]->pair = 0;
    lmp->neighbor->requests[irequest]->compute = 1;
    lmp->neighbor->requests[irequest]->size = 1;
#endif
  }

  inline void forward_comm(LAMMPS *lmp, Compute *c)
  {
#ifdef GRANVIB_LAMMPS_NEW_API
    lmp->comm->forward_comm(c);
#else
    lmp->comm->forward_comm_compute(c);
#endif
  }

  inline void reverse_comm(LAMMPS *lmp, Compute *c)
  {
#ifdef GRANVIB_LAMMPS_NEW_API
    lmp->comm->reverse_comm(c);
#else
    lmp->comm->reverse_comm_compute(c);
#endif
  }

  inline Fix *fix_by_id(LAMMPS *lmp, const std::string &id)
  {
#ifdef GRANVIB_LAMMPS_NEW_API
    return lmp->modify->get_fix_by_id(id);
#else
    int i = lmp->modify->find_fix(id);
    return (i < 0) ? nullptr : lmp->modify->fix[i];
#endif
  }

  inline int fix_index(LAMMPS *lmp, const Fix *f)
  {
    for (int i = 0; i < lmp->modify->nfix; i++)
      if (lmp->modify->fix[i] == f) return i;
    return -1;
  }

  inline Compute *compute_by_id(LAMMPS *lmp, const std::string &id)
  {
#ifdef GRANVIB_LAMMPS_NEW_API
    return lmp->modify->get_compute_by_id(id);
#else
    int i = lmp->modify->find_compute(id);
    return (i < 0) ? nullptr : lmp->modify->compute[i];
#endif
  }

  // number parsing with a style-specific message for each argument
  inline double numeric(LAMMPS *lmp, const char *style, const char *what, const char *str)
  {
    if (!utils::is_double(str))
      lmp->error->all(FLERR, "{} {} must be a number, got '{}'", style, what, str);
    return utils::numeric(FLERR, str, false, lmp);
  }

  // read-only access to the protected gran/hooke(/history) coefficients (legal through a
  // pointer-to-member formed in a derived class)
  struct GranHookeCoeffs {
    double kn, kt, gamman, gammat, xmu;
    int dampflag, limit_damping, freeze_group_bit;
  };
  struct GranHookeAccess : public PairGranHookeHistory {
    static GranHookeCoeffs get(Pair *p)
    {
      auto *q = static_cast<PairGranHookeHistory *>(p);
      GranHookeCoeffs c;
      c.kn = q->*(&GranHookeAccess::kn);
      c.kt = q->*(&GranHookeAccess::kt);
      c.gamman = q->*(&GranHookeAccess::gamman);
      c.gammat = q->*(&GranHookeAccess::gammat);
      c.xmu = q->*(&GranHookeAccess::xmu);
      c.dampflag = q->*(&GranHookeAccess::dampflag);
      c.limit_damping = q->*(&GranHookeAccess::limit_damping);
      c.freeze_group_bit = q->*(&GranHookeAccess::freeze_group_bit);
      return c;
    }
  };

}    // namespace granvib_compat
}    // namespace LAMMPS_NS

#endif
