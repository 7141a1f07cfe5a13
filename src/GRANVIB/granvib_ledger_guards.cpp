/* ----------------------------------------------------------------------
   GRANVIB package: fix granvib/ledger, its checks of the other styles (the
   base, wall and power it books, their order and groups, gravity, the
   integrator, other fixes that add forces) and its continuity guards: the
   state a run ends with, checked at the start of the next run, and the atom
   count and gravity vector checked every step. The balance itself is in
   fix_granvib_ledger.cpp.
------------------------------------------------------------------------- */

#include "fix_granvib_ledger.h"

#include "atom.h"
#include "comm.h"
#include "compute_granvib_power.h"
#include "domain.h"
#include "error.h"
#include "fix_granvib_base.h"
#include "fix_granvib_wall.h"
#include "force.h"
#include "granvib_compat.h"
#include "granvib_ledger_guards.h"
#include "group.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <string>
#include <utility>

using namespace LAMMPS_NS;
using namespace FixConst;
using granvib_ledger::differs;

/* ----------------------------------------------------------------------
   find the base, wall and power styles; strict: also their order and groups
------------------------------------------------------------------------- */

void FixGranvibLedger::resolve(bool strict)
{
  Fix *fb = granvib_compat::fix_by_id(lmp, id_base);
  if (!fb) error->all(FLERR, "Fix granvib/ledger: base fix ID {} does not exist", id_base);
  if (strcmp(fb->style, "granvib/base") != 0)
    error->all(FLERR, "Fix granvib/ledger: fix {} is of style {}, not granvib/base", id_base,
               fb->style);
  Fix *fw = nullptr;
  if (!id_wall.empty()) {
    fw = granvib_compat::fix_by_id(lmp, id_wall);
    if (!fw) error->all(FLERR, "Fix granvib/ledger: wall fix ID {} does not exist", id_wall);
    if (strcmp(fw->style, "granvib/wall") != 0)
      error->all(FLERR, "Fix granvib/ledger: fix {} is of style {}, not granvib/wall", id_wall,
                 fw->style);
  } else if (!domain->xperiodic || !domain->yperiodic)
    error->all(FLERR,
               "Fix granvib/ledger without keyword wall requires periodic x and y boundaries "
               "(a bed without a side wall)");
  Compute *cp = granvib_compat::compute_by_id(lmp, id_power);
  if (!cp)
    error->all(FLERR, "Fix granvib/ledger: power compute ID {} does not exist", id_power);
  if (strcmp(cp->style, "granvib/power") != 0)
    error->all(FLERR, "Fix granvib/ledger: compute {} is of style {}, not granvib/power",
               id_power, cp->style);
  base = static_cast<FixGranvibBase *>(fb);
  wall = fw ? static_cast<FixGranvibWall *>(fw) : nullptr;
  power = static_cast<ComputeGranvibPower *>(cp);

  gravity.clear();
  gvec.clear();
  for (int i = 0; i < modify->nfix; i++) {
    Fix *f = modify->fix[i];
    if (granvib_compat::style_or_omp(f->style, "gravity")) {
      int dim = 0;
      auto *g = (double *) f->extract("gvec", dim);
      if (!g) error->all(FLERR, "Fix granvib/ledger cannot read the vector of fix gravity {}", f->id);
      gravity.push_back(f);
      gvec.push_back(g);
    }
  }
  if (!strict) return;

  const int me = granvib_compat::fix_index(lmp, this);
  if (granvib_compat::fix_index(lmp, fb) > me)
    error->all(FLERR, "Fix granvib/ledger must be defined after fix {}", id_base);
  if (fw && granvib_compat::fix_index(lmp, fw) > me)
    error->all(FLERR, "Fix granvib/ledger must be defined after fix {}", id_wall);
  for (auto *g : gravity)
    if (granvib_compat::fix_index(lmp, g) > me)
      error->all(FLERR, "Fix granvib/ledger must be defined after fix gravity {}", g->id);
  if (fb->igroup != igroup)
    error->all(FLERR, "Fix granvib/ledger must use the same group as fix {}", id_base);
  if (fw && fw->igroup != igroup)
    error->all(FLERR, "Fix granvib/ledger must use the same group as fix {}", id_wall);
  if (cp->igroup != igroup)
    error->all(FLERR, "Fix granvib/ledger must use the same group as compute {}", id_power);
  for (int i = 0; i < modify->nfix; i++) {
    Fix *f = modify->fix[i];
    if (f != fb && strcmp(f->style, "granvib/base") == 0)
      error->all(FLERR,
                 "Fix granvib/ledger: fix {} is a second granvib/base besides {}; the ledger "
                 "books the work of one base",
                 f->id, id_base);
    if (f != fw && strcmp(f->style, "granvib/wall") == 0) {
      if (fw)
        error->all(FLERR,
                   "Fix granvib/ledger: fix {} is a second granvib/wall besides {}; the ledger "
                   "books the work of one wall",
                   f->id, id_wall);
      error->all(FLERR,
                 "Fix granvib/ledger: fix {} (granvib/wall) acts, but the ledger has no keyword "
                 "wall",
                 f->id);
    }
  }
  // stock walls (wall/gran, wall/gran/region, wall/reflect, wall/lj93, ...) act on the atoms
  // with forces or velocity changes the ledger would book as pair work (or not at all)
  for (int i = 0; i < modify->nfix; i++) {
    Fix *f = modify->fix[i];
    if (utils::strmatch(f->style, "^wall/"))
      error->all(FLERR,
                 "Fix granvib/ledger: fix {} (style {}) is a wall the ledger cannot book (its "
                 "work would be counted as pair work and beta would be wrong); a side wall the "
                 "ledger books is fix granvib/wall (keyword wall): unfix {} or the ledger",
                 f->id, f->style, f->id);
  }
  for (int i = 0; i < modify->nfix; i++) {
    Fix *f = modify->fix[i];
    if (f == this || f == fb || f == fw || granvib_compat::style_or_omp(f->style, "gravity"))
      continue;
    if ((modify->fmask[i] & POST_FORCE) && comm->me == 0)
      error->warning(FLERR,
                     "Fix granvib/ledger: fix {} (style {}) may add forces; they are counted "
                     "as pair work",
                     f->id, f->style);
  }
}

/* ----------------------------------------------------------------------
   with contact torques, the rotational identity needs fix nve/sphere on every atom of the group
------------------------------------------------------------------------- */

void FixGranvibLedger::check_integrator() const
{
  // who exerts the torques: the pair style, else the base or wall with keyword tangential
  std::string src;
  if (power->pair_torques())
    src = std::string("pair_style ") + force->pair_style;
  else if (base->tangential())
    src = "fix " + id_base + " (granvib/base tangential)";
  else if (wall && wall->tangential())
    src = "fix " + id_wall + " (granvib/wall tangential)";
  else
    return;
  const char *gname = group->names[igroup];
  const char *ps = src.c_str();
  if (!atom->omega_flag || !atom->torque_flag || !atom->radius_flag)
    error->all(FLERR,
               "Fix granvib/ledger: {} exerts contact torques; the ledger needs atom "
               "attributes radius, omega and torque (atom_style sphere)",
               ps);
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  // atoms of the group (over all ranks) in (inside = true) or outside the groups of `bits`
  const auto count = [&](int bits, bool inside) {
    bigint loc = 0, all = 0;
    for (int i = 0; i < nlocal; i++)
      if ((mask[i] & groupbit) && ((mask[i] & bits) != 0) == inside) loc++;
    MPI_Allreduce(&loc, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    return all;
  };
  int sphere_bits = 0;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *f = modify->fix[k];
    if (!f->time_integrate) continue;
    const bool sphere = granvib_compat::style_or_omp(f->style, "nve/sphere");
    if (sphere) {
      sphere_bits |= f->groupbit;
      continue;
    }
    if (count(f->groupbit, true) > 0)
      error->all(FLERR,
                 "Fix granvib/ledger: {} exerts contact torques, and fix {} (style {}) "
                 "integrates atoms of group {}; the rotational energy identity is implemented "
                 "for fix nve/sphere and nve/sphere/omp only",
                 ps, f->id, f->style, gname);
  }
  const bigint all = count(sphere_bits, false);
  if (all > 0)
    error->all(FLERR,
               "Fix granvib/ledger: {} exerts contact torques, and {} atoms of group "
               "{} are not integrated by fix nve/sphere (or nve/sphere/omp), the integrator whose "
               "rotational energy identity the ledger implements",
               ps, all, gname);
}

/* ----------------------------------------------------------------------
   at setup, after fix gravity has set its vector (a variable one only then)
------------------------------------------------------------------------- */

void FixGranvibLedger::check_gravity_direction() const
{
  for (auto *g : gvec) {
    if (g[0] != 0.0 || g[1] != 0.0)
      error->all(FLERR, "Fix granvib/ledger requires gravity along z, got ({}, {}, {})", g[0],
                 g[1], g[2]);
    if (g[2] > 0.0)
      error->all(FLERR,
                 "Fix granvib/ledger: gravity points up (+z, got ({}, {}, {})); the base pushes "
                 "along +z, so gravity must point along -z",
                 g[0], g[1], g[2]);
  }
}

/* ----------------------------------------------------------------------
   the state a run ends with, global (group count and mass, kinetic energies,
   sum f_g . x, base and wall work, sum of the gravity z components)
------------------------------------------------------------------------- */

void FixGranvibLedger::take_snapshot(double *sn) const
{
  sn[S_COUNT] = (double) group->count(igroup);
  sn[S_MASS] = group->mass(igroup);
  double k[3];
  kinetic(k);
  sn[S_KPAR] = k[0];
  sn[S_KPERP] = k[1];
  sn[S_KROT] = k[2];
  sn[S_GRAV] = gravity_sum();
  double loc[2] = {base->energy_local(), wall_energy_local()}, all[2];
  MPI_Allreduce(loc, all, 2, MPI_DOUBLE, MPI_SUM, world);
  sn[S_EBASE] = all[0];
  sn[S_EWALL] = all[1];
  double gz = 0.0;
  for (auto *g : gvec) gz += g[2];
  sn[S_GZ] = gz;
}

/* ----------------------------------------------------------------------
   setup of a later run: the state must be the one the last run ended with
------------------------------------------------------------------------- */

void FixGranvibLedger::check_snapshot() const
{
  double now[NSNAP];
  take_snapshot(now);
  const char *gname = group->names[igroup];
  if (now[S_COUNT] != snap[S_COUNT])
    error->all(FLERR,
               "Fix granvib/ledger: the number of atoms in group {} changed from {} to {} "
               "while the ledger integrates (delete_atoms, create_atoms, lost atoms?); it "
               "cannot book atoms that leave or enter: unfix it and define a new ledger",
               gname, (bigint) snap[S_COUNT], (bigint) now[S_COUNT]);
  if (differs(now[S_MASS], snap[S_MASS], std::fabs(snap[S_MASS])))
    error->all(FLERR,
               "Fix granvib/ledger: the mass of group {} changed from {} to {} while the ledger "
               "integrates (set mass/density?): unfix it and define a new ledger",
               gname, snap[S_MASS], now[S_MASS]);
  if (now[S_GZ] != snap[S_GZ])
    error->all(FLERR,
               "Fix granvib/ledger: gravity changed while the ledger integrates (sum of g_z "
               "from {} to {}): unfix it and define a new ledger",
               snap[S_GZ], now[S_GZ]);
  const double scale = std::fabs(snap[S_KPAR]) + std::fabs(snap[S_KPERP]) +
      std::fabs(snap[S_GRAV]) + (rot_pending ? 0.0 : std::fabs(snap[S_KROT]));
  if (differs(now[S_KPAR], snap[S_KPAR], scale) || differs(now[S_KPERP], snap[S_KPERP], scale))
    error->all(FLERR,
               "Fix granvib/ledger: the kinetic energy changed between runs (par {} -> {}, "
               "perp {} -> {}: a velocity command?); the ledger cannot book it: unfix it and "
               "define a new ledger",
               snap[S_KPAR], now[S_KPAR], snap[S_KPERP], now[S_KPERP]);
  if (!rot_pending && differs(now[S_KROT], snap[S_KROT], scale))
    error->all(FLERR,
               "Fix granvib/ledger: the rotational kinetic energy changed between runs ({} -> "
               "{}: a velocity or set omega/angmom command?); the ledger cannot book it: unfix "
               "it and define a new ledger",
               snap[S_KROT], now[S_KROT]);
  if (differs(now[S_GRAV], snap[S_GRAV], scale))
    error->all(FLERR,
               "Fix granvib/ledger: the potential energy changed between runs (sum m g z "
               "{} -> {}: displace_atoms or set?); the ledger cannot book it: unfix it and "
               "define a new ledger",
               -snap[S_GRAV], -now[S_GRAV]);
  const double escale = std::fabs(snap[S_EBASE]) + std::fabs(snap[S_EWALL]) + scale;
  // the base's and the wall's work, each against its fix
  const std::pair<const std::string *, int> works[2] = {{&id_base, S_EBASE}, {&id_wall, S_EWALL}};
  for (const auto &w : works)
    if (differs(now[w.second], snap[w.second], escale))
      error->all(FLERR,
                 "Fix granvib/ledger: the work of fix {} is {}, not {} as the ledger has it: the "
                 "fix was redefined, or not restored from the restart file (it must have the same "
                 "ID and values as before)",
                 *w.first, now[w.second], snap[w.second]);
}

/* ----------------------------------------------------------------------
   every step, without communication: the atom count and gravity unchanged
------------------------------------------------------------------------- */

void FixGranvibLedger::check_during_run()
{
  if (atom->natoms != natoms_run) {
    const bigint c = group->count(igroup);
    if (c != count_run)
      error->all(FLERR,
                 "Fix granvib/ledger: the number of atoms in group {} changed from {} to {} "
                 "during the run (atoms lost, evaporated or deposited?); it cannot book atoms "
                 "that leave or enter",
                 group->names[igroup], count_run, c);
    natoms_run = atom->natoms;
  }
  for (std::size_t k = 0; k < gvec.size(); k++)
    for (int a = 0; a < 3; a++)
      if (gvec[k][a] != gvec_run[3 * k + a])
        error->all(FLERR,
                   "Fix granvib/ledger: the vector of fix gravity {} changed during the run "
                   "(g_{} {} -> {}); the ledger needs constant gravity",
                   gravity[k]->id, "xyz"[a], gvec_run[3 * k + a], gvec[k][a]);
}

/* ----------------------------------------------------------------------
   the pair contacts resolved: no two atoms of the group overlapping by more than
   OVERLAP_WARN of their contact distance (at setup, every OVERLAP_EVERY steps, at the end of a
   run); one warning per ledger
------------------------------------------------------------------------- */

void FixGranvibLedger::check_overlaps()
{
  if (warned & WARN_OVERLAP) return;
  tagint ti = 0, tj = 0;
  const double frac = power->max_overlap(&ti, &tj);
  if (frac <= granvib_ledger::OVERLAP_WARN) return;
  warned |= WARN_OVERLAP;
  if (comm->me == 0)
    error->warning(FLERR,
                   "Fix granvib/ledger: atoms {} and {} overlap by {:.3g} of their contact "
                   "distance r_i + r_j at step {} (more than {}): the pair contacts are not "
                   "resolved (pair stiffness too low for the load or the speeds, coefficients "
                   "meant for another unit style than units {}, or atoms overlapping from the "
                   "start)",
                   ti, tj, frac, update->ntimestep, granvib_ledger::OVERLAP_WARN,
                   update->unit_style);
}

/* ----------------------------------------------------------------------
   end of a run: the pair contacts dissipate, their work over the window and over the run is
   not positive beyond the elastic energy they may hold and 1% of the base and wall work of the
   same span and of the kinetic energy; one warning per ledger
------------------------------------------------------------------------- */

void FixGranvibLedger::check_pair_work()
{
  if (warned & WARN_WORK) return;
  const double *r = vector_all;
  const double w = r[EPP_PAR] + r[EPP_PERP] + r[EPP_ROT];
  const double u = std::fabs(r[DELASTIC] + u0) + std::fabs(u0);
  const double tol = 1.0e-9 * (std::fabs(r[DK_PAR]) + std::fabs(r[DK_PERP]) + std::fabs(r[DPHI]));
  const double wrun = w - run_start[0];
  // the kinetic energy at the start of the window and now (an elastic contact integrated by
  // velocity Verlet may end with a small positive error of this order)
  const double kin = k0[0] + k0[1] + k0[2] + std::fabs(k0[0] + r[DK_PAR]) +
      std::fabs(k0[1] + r[DK_PERP]) + std::fabs(k0[2] + r[DK_ROT]);
  const double frac = granvib_ledger::WORK_FRACTION;
  const double allow_window = frac * (std::fabs(r[EBASE]) + std::fabs(r[EWALL]) + kin) + u + tol;
  const double allow_run =
      frac * (std::fabs(r[EBASE] - run_start[1]) + std::fabs(r[EWALL] - run_start[2]) + kin) + u +
      tol;
  const bool window = (w > allow_window);
  if (!window && !(wrun > allow_run)) return;
  warned |= WARN_WORK;
  if (comm->me == 0)
    error->warning(FLERR,
                   "Fix granvib/ledger: the pair contacts did positive work {:.6g} over the {} "
                   "(base and wall work {:.6g}); dissipative contacts cannot add energy: their "
                   "collisions are not resolved (timestep too large for the pair stiffness, "
                   "stiffness too low for the speeds, or coefficients meant for another unit "
                   "style than units {})",
                   window ? w : wrun, window ? "ledger's window" : "last run",
                   window ? r[EBASE] + r[EWALL]
                          : r[EBASE] - run_start[1] + r[EWALL] - run_start[2],
                   update->unit_style);
}
