/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: every LAMMPS-version-specific call in one place.

   The LAMMPS API in use is detected by the compiler from the headers it is
   given, so the same sources build inside and against any LAMMPS from
   29 Sep 2021 on (tested: 29 Sep 2021, 4 Feb 2025, 4 Jul 2026) with nothing
   to configure. LAMMPS' version.h carries no number that could be compared,
   so each call is chosen by whether the API it needs exists (a C++11
   detection of a member function; the branch not taken is a template that
   is never instantiated):
     neighbor->add_request(Compute *, flags)       else neighbor->request()
                                                         + requests[] fields
     comm->forward_comm(Compute *) / reverse_comm   else *_comm_compute()
     comm->reverse_comm(Fix *)                      else reverse_comm_fix()
     modify->get_fix_by_id() / get_compute_by_id()  else find_fix() / fix[]
   What needs no detection, being the same in every version from 2021 to
   2026: the per-atom arrays of a fix (the tangential history of fix
   granvib/base and granvib/wall): atom->add_callback(Atom::GROW) and
   (Atom::RESTART), delete_callback(id, ...), the Fix members grow_arrays,
   copy_arrays, set_arrays, pack_exchange, unpack_exchange, pack_restart,
   unpack_restart, size_restart, maxsize_restart, the atom->extra layout of
   per-atom restart data (a count, then the values) and update->setupflag.
   tools/check_lammps_api.sh compiles every source against the three trees.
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

#include <cstring>
#include <string>
#include <type_traits>
#include <utility>

// the gran/hooke coefficients are protected members of PairGranHookeHistory: on the include
// path in a LAMMPS build (CMake: src/GRANULAR; make: copied into src/), under src/GRANULAR in a
// bare source tree (the lmp_granvib and syntax-check builds have only src/ on the path)
#if defined(__has_include)
#if __has_include("pair_gran_hooke_history.h")
#include "pair_gran_hooke_history.h"
#else
#include "GRANULAR/pair_gran_hooke_history.h"
#endif
#else
#include "pair_gran_hooke_history.h"
#endif

// NeighConst::REQ_SIZE exists only where add_request() does. Qualified lookup consults a
// namespace's using-directives only when the namespace itself has no such member, so this
// placeholder is seen only by LAMMPS versions without the flag (which never use it).
namespace granvib_compat_fallback {
enum { REQ_SIZE = 0 };
}
namespace LAMMPS_NS {
namespace NeighConst {
  using namespace ::granvib_compat_fallback;
}
}    // namespace LAMMPS_NS

namespace LAMMPS_NS {
namespace granvib_compat {

  // a fix style or its OPENMP variant (-sf omp): "gravity" matches gravity and gravity/omp
  inline bool style_or_omp(const char *style, const char *name)
  {
    const std::size_t n = std::strlen(name);
    return std::strncmp(style, name, n) == 0 &&
        (style[n] == '\0' || std::strcmp(style + n, "/omp") == 0);
  }

  namespace detail {
    template <class...> struct voider {
      using type = void;
    };
    template <class... T> using void_t = typename voider<T...>::type;

    template <class N, class = void> struct has_add_request : std::false_type {};
    template <class N>
    struct has_add_request<
        N, void_t<decltype(std::declval<N &>().add_request(std::declval<Compute *>(), 0))>>
        : std::true_type {};

    template <class C, class = void> struct has_comm_compute : std::false_type {};
    template <class C>
    struct has_comm_compute<
        C, void_t<decltype(std::declval<C &>().forward_comm_compute(std::declval<Compute *>()))>>
        : std::true_type {};

    template <class M, class = void> struct has_get_by_id : std::false_type {};
    template <class M>
    struct has_get_by_id<M,
                         void_t<decltype(std::declval<M &>().get_fix_by_id(std::string()))>>
        : std::true_type {};

    template <class N> void request_size_list(N *nb, Compute *c, int, std::true_type)
    {
      nb->add_request(c, NeighConst::REQ_SIZE);
    }
    template <class N> void request_size_list(N *nb, Compute *c, int instance, std::false_type)
    {
      int irequest = nb->request(c, instance);
      nb->requests[irequest]->pair = 0;
      nb->requests[irequest]->compute = 1;
      nb->requests[irequest]->size = 1;
    }

    template <class C> void forward_comm(C *comm, Compute *c, std::false_type)
    {
      comm->forward_comm(c);
    }
    template <class C> void forward_comm(C *comm, Compute *c, std::true_type)
    {
      comm->forward_comm_compute(c);
    }
    template <class C> void reverse_comm(C *comm, Compute *c, std::false_type)
    {
      comm->reverse_comm(c);
    }
    template <class C> void reverse_comm(C *comm, Compute *c, std::true_type)
    {
      comm->reverse_comm_compute(c);
    }

    template <class C> void reverse_comm_fix(C *comm, Fix *f, std::false_type)
    {
      comm->reverse_comm(f);
    }
    template <class C> void reverse_comm_fix(C *comm, Fix *f, std::true_type)
    {
      comm->reverse_comm_fix(f);
    }

    template <class M> Fix *fix_by_id(M *modify, const std::string &id, std::true_type)
    {
      return modify->get_fix_by_id(id);
    }
    template <class M> Fix *fix_by_id(M *modify, const std::string &id, std::false_type)
    {
      int i = modify->find_fix(id);
      return (i < 0) ? nullptr : modify->fix[i];
    }
    template <class M> Compute *compute_by_id(M *modify, const std::string &id, std::true_type)
    {
      return modify->get_compute_by_id(id);
    }
    template <class M>
    Compute *compute_by_id(M *modify, const std::string &id, std::false_type)
    {
      int i = modify->find_compute(id);
      return (i < 0) ? nullptr : modify->compute[i];
    }
  }    // namespace detail

  // which API this build uses (for messages and tests): 1 = add_request() era, 0 = 2021
  constexpr int new_api = detail::has_add_request<Neighbor>::value ? 1 : 0;

  // a perpetual half neighbor list with per-particle (size) cutoffs for a compute
  // instance_me is protected in Compute: the caller passes it
  inline void request_size_list(LAMMPS *lmp, Compute *c, int instance_me)
  {
    detail::request_size_list(lmp->neighbor, c, instance_me,
                              detail::has_add_request<Neighbor>());
  }

  inline void forward_comm(LAMMPS *lmp, Compute *c)
  {
    detail::forward_comm(lmp->comm, c, detail::has_comm_compute<Comm>());
  }

  inline void reverse_comm(LAMMPS *lmp, Compute *c)
  {
    detail::reverse_comm(lmp->comm, c, detail::has_comm_compute<Comm>());
  }

  inline void reverse_comm(LAMMPS *lmp, Fix *f)
  {
    detail::reverse_comm_fix(lmp->comm, f, detail::has_comm_compute<Comm>());
  }

  inline Fix *fix_by_id(LAMMPS *lmp, const std::string &id)
  {
    return detail::fix_by_id(lmp->modify, id, detail::has_get_by_id<Modify>());
  }

  inline Compute *compute_by_id(LAMMPS *lmp, const std::string &id)
  {
    return detail::compute_by_id(lmp->modify, id, detail::has_get_by_id<Modify>());
  }

  // a fix from its command line, without trying a suffix (internal fixes)
  inline void add_fix(LAMMPS *lmp, const std::string &args)
  {
    lmp->modify->add_fix(args, 0);
  }

  inline int fix_index(LAMMPS *lmp, const Fix *f)
  {
    for (int i = 0; i < lmp->modify->nfix; i++)
      if (lmp->modify->fix[i] == f) return i;
    return -1;
  }

  // number parsing with a style-specific message for each argument
  inline double numeric(LAMMPS *lmp, const char *style, const char *what, const char *str)
  {
    if (!utils::is_double(str))
      lmp->error->all(FLERR, "{} {} must be a number, got '{}'", style, what, str);
    return utils::numeric(FLERR, str, false, lmp);
  }

  // access to the protected gran/hooke(/history) coefficients (legal through a
  // pointer-to-member formed in a derived class): read them all, set limit_damping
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
    // read_restart does not restore limit_damping (2021 to 2026): a GRANVIB fix restored from
    // a restart file sets it to the value that file was written with
    static void set_limit_damping(Pair *p, int value)
    {
      auto *q = static_cast<PairGranHookeHistory *>(p);
      q->*(&GranHookeAccess::limit_damping) = value;
    }
  };

}    // namespace granvib_compat
}    // namespace LAMMPS_NS

#endif
