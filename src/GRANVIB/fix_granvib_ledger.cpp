/* ----------------------------------------------------------------------
   GRANVIB package: fix granvib/ledger

   Velocity Verlet (fix nve/sphere) gives, for every particle and direction,
     K(t_N) - K(t_0) = sum_s W_s + (dt^2/8m) (|f_N|^2 - |f_0|^2)
   with W_s = sum_n v(t_n + dt/2) . (f_s(t_n) + f_s(t_n+1)) dt/2 the work of
   force source s. Rearranged, W_s = dt [P_0/2 + P_1 + ... + P_N/2] +
   (dt^2/4m)(f_0.f_s,0 - f_N.f_s,N) with P_n = f_s(t_n).v(t_n); for gravity
   W_g = -Delta Phi exactly. Hence
     Delta K + Delta Phi - sum_{s != g} trapz(P_s) = C(t_N) - C(t_0),
     C = sum_i (ftm2v dt^2 / m_i) (|f_i|^2/8 - f_i.(f_i - f_g,i)/4),
   per direction, with only total and gravity forces at the two ends. The
   residuals reported are what is left of this identity: round-off, unless a
   force is acting that the ledger does not know about.

   The pair power is f_pair . v per atom with f_pair = f - f_base - f_wall -
   f_gravity (at end_of_step f holds the total force of the step); summed
   over atoms this equals the sum over contacts of F_ij . (v_i - v_j), the
   global vector of compute granvib/power.

   The spin: fix nve/sphere updates omega with torque dt/2 / I, I = 0.4 m r^2,
   the same half-kick structure as v with f / m. The same identity with no
   gravity term gives, summed over particles,
     Delta K_rot - trapz(tau . omega) = C_rot(t_N) - C_rot(t_0),
     C_rot = -sum_i ftm2v dt^2 |tau_i|^2 / (8 I_i),
   K_rot = sum_i I_i |omega_i|^2 / 2, with tau the total torque at the end of
   each step (pair contacts; base, wall and gravity exert none). It is exact
   only for that integrator: with a pair style that exerts torques, every atom
   of the group must be integrated by fix nve/sphere (or nve/sphere/omp).

   Whatever the ledger cannot book is an error: a change of the atom count
   (every step), a gravity vector that changes, and a run that does not start
   from the state the previous one ended with (or the restart file holds):
   atom count, mass, kinetic energies, gravitational energy, base and wall work.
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
#include "group.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

// first value of the restart record: the format with the end-of-run state and the rotational
// channel; RESTART_TAG_NOROT: the same without the rotational state (read; the rotational
// columns then count from the first run after read_restart)
static constexpr double RESTART_TAG = -5.0e300;
static constexpr double RESTART_TAG_NOROT = -4.0e300;
static constexpr int NSNAP_NOROT = 8;
// moment of inertia prefactor of fix nve/sphere (and nve/sphere/omp) in 3d
static constexpr double INERTIA = 0.4;
// a window shorter than this many base periods gets a warning at the end of a run
static constexpr double MIN_PERIODS = 20.0;

/* ---------------------------------------------------------------------- */

FixGranvibLedger::FixGranvibLedger(LAMMPS *lmp_, int narg, char **arg) :
    Fix(lmp_, narg, arg), base(nullptr), wall(nullptr), power(nullptr)
{
  if (domain->dimension != 3)
    error->all(FLERR, "Fix granvib/ledger requires a 3d simulation (dimension 2 is not supported)");
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "base") != 0 && strcmp(arg[iarg], "wall") != 0 &&
        strcmp(arg[iarg], "power") != 0)
      error->all(FLERR, "Unknown fix granvib/ledger keyword '{}'", arg[iarg]);
    if (iarg + 1 >= narg)
      error->all(FLERR, "Fix granvib/ledger keyword {} needs a value", arg[iarg]);
    const std::string &prev = (strcmp(arg[iarg], "base") == 0)   ? id_base
        : (strcmp(arg[iarg], "wall") == 0)                       ? id_wall
                                                                 : id_power;
    if (!prev.empty())
      error->all(FLERR, "Fix granvib/ledger keyword {} is given twice", arg[iarg]);
    if (strcmp(arg[iarg], "base") == 0)
      id_base = arg[iarg + 1];
    else if (strcmp(arg[iarg], "wall") == 0)
      id_wall = arg[iarg + 1];
    else
      id_power = arg[iarg + 1];
    iarg += 2;
  }
  if (id_base.empty()) error->all(FLERR, "Fix granvib/ledger requires keyword base BASE-ID");
  if (id_power.empty())
    error->all(FLERR, "Fix granvib/ledger requires keyword power POWER-ID");
  if (!atom->rmass_flag)
    error->all(FLERR, "Fix granvib/ledger requires atom attribute rmass (atom_style sphere)");

  resolve(false);

  vector_flag = 1;
  size_vector = NVALUES;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  nevery = 1;

  started = segment_open = 0;
  rot_pending = 0;
  t_ref = 0.0;
  dt_ref = update->dt;
  step_ref = update->ntimestep;
  eb0 = ew0 = g0 = u0 = 0.0;
  k0[0] = k0[1] = k0[2] = 0.0;
  for (int a = 0; a < 3; a++) corr_closed[a] = c_start[a] = 0.0;
  dt_seg = update->dt;
  reduced_step = -1;
  for (double &v : vector_all) v = 0.0;
  snap_valid = 0;
  for (double &v : snap) v = 0.0;
  natoms_run = count_run = 0;
}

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

/* ---------------------------------------------------------------------- */

int FixGranvibLedger::setmask()
{
  int mask = 0;
  mask |= END_OF_STEP;
  mask |= POST_RUN;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::init()
{
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix granvib/ledger does not support run_style respa");
  resolve(true);
  check_integrator();
}

/* ----------------------------------------------------------------------
   with contact torques, the rotational identity needs fix nve/sphere on every atom of the group
------------------------------------------------------------------------- */

void FixGranvibLedger::check_integrator() const
{
  if (!power->pair_torques()) return;
  const char *gname = group->names[igroup];
  const char *ps = force->pair_style;
  if (!atom->omega_flag || !atom->torque_flag || !atom->radius_flag)
    error->all(FLERR,
               "Fix granvib/ledger: pair_style {} exerts contact torques; the ledger needs atom "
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
                 "Fix granvib/ledger: pair_style {} exerts contact torques, and fix {} (style {}) "
                 "integrates atoms of group {}; the rotational energy identity is implemented "
                 "for fix nve/sphere and nve/sphere/omp only",
                 ps, f->id, f->style, gname);
  }
  const bigint all = count(sphere_bits, false);
  if (all > 0)
    error->all(FLERR,
               "Fix granvib/ledger: pair_style {} exerts contact torques, and {} atoms of group "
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
  auto differs = [](double a, double b, double scale) {
    return std::fabs(a - b) > 1.0e-9 * scale + 1.0e-300;
  };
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
  if (differs(now[S_EBASE], snap[S_EBASE], escale))
    error->all(FLERR,
               "Fix granvib/ledger: the work of fix {} is {}, not {} as the ledger has it: the "
               "fix was redefined, or not restored from the restart file (it must have the same "
               "ID and values as before)",
               id_base, now[S_EBASE], snap[S_EBASE]);
  if (differs(now[S_EWALL], snap[S_EWALL], escale))
    error->all(FLERR,
               "Fix granvib/ledger: the work of fix {} is {}, not {} as the ledger has it: the "
               "fix was redefined, or not restored from the restart file (it must have the same "
               "ID and values as before)",
               id_wall, now[S_EWALL], snap[S_EWALL]);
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

/* ---------------------------------------------------------------------- */

double FixGranvibLedger::wall_energy_local() const
{
  return wall ? wall->energy_local() : 0.0;
}

/* ---------------------------------------------------------------------- */

double FixGranvibLedger::elapsed() const
{
  return t_ref + (double) (update->ntimestep - step_ref) * dt_ref;
}

void FixGranvibLedger::reset_dt()
{
  t_ref = elapsed();
  step_ref = update->ntimestep;
  dt_ref = update->dt;
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::gravity_force(int i, double *fg) const
{
  if (gravity.size() == 1) {    // the usual case: one fix gravity
    const double m = (atom->mask[i] & gravity[0]->groupbit) ? atom->rmass[i] : 0.0;
    for (int a = 0; a < 3; a++) fg[a] = m * gvec[0][a];
    return;
  }
  fg[0] = fg[1] = fg[2] = 0.0;
  const int mi = atom->mask[i];
  const double m = atom->rmass[i];
  for (std::size_t k = 0; k < gravity.size(); k++)
    if (mi & gravity[k]->groupbit)
      for (int a = 0; a < 3; a++) fg[a] += m * gvec[k][a];
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::pp_power_local(double *p) const
{
  // every step: the usual case (one fix gravity, along z, checked in init()) without a call
  // per atom; the same operations as gravity_force() + the general loop
  double **v = atom->v;
  double **f = atom->f;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  double ppar = 0.0, pperp = 0.0;
  if (gravity.size() == 1 && igroup == 0 && gravity[0]->igroup == 0) {
    // group all for both: no mask tests (the same arithmetic, about half the instructions)
    const double gz = gvec[0][2];
    for (int i = 0; i < nlocal; i++) {
      ppar += (f[i][2] - rmass[i] * gz) * v[i][2];
      pperp += f[i][0] * v[i][0] + f[i][1] * v[i][1];
    }
  } else if (gravity.size() == 1) {
    const int gbit = gravity[0]->groupbit;
    const double gz = gvec[0][2];
    for (int i = 0; i < nlocal; i++) {
      const int mi = mask[i];
      if (!(mi & groupbit)) continue;
      const double fgz = ((mi & gbit) ? rmass[i] : 0.0) * gz;
      ppar += (f[i][2] - fgz) * v[i][2];
      pperp += f[i][0] * v[i][0] + f[i][1] * v[i][1];
    }
  } else {
    double fg[3];
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      gravity_force(i, fg);
      ppar += (f[i][2] - fg[2]) * v[i][2];
      pperp += f[i][0] * v[i][0] + f[i][1] * v[i][1];
    }
  }
  p[0] = ppar - base->power_local();
  p[1] = pperp - (wall ? wall->power_local() : 0.0);
  // the torques' power on the spin (every torque is a contact torque: base, wall, gravity
  // exert none)
  double prot = 0.0;
  if (atom->torque_flag && atom->omega_flag) {
    double **t = atom->torque;
    double **om = atom->omega;
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) prot += t[i][0] * om[i][0] + t[i][1] * om[i][1] + t[i][2] * om[i][2];
  }
  p[2] = prot;
}

/* ---------------------------------------------------------------------- */

// this rank's sum_i m_i v_z^2, m_i (v_x^2 + v_y^2) and I_i |omega_i|^2
void FixGranvibLedger::kinetic_local(double *loc) const
{
  double **v = atom->v;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  loc[0] = loc[1] = loc[2] = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit) {
      loc[0] += rmass[i] * v[i][2] * v[i][2];
      loc[1] += rmass[i] * (v[i][0] * v[i][0] + v[i][1] * v[i][1]);
    }
  if (atom->omega_flag && atom->radius_flag) {
    double **om = atom->omega;
    double *radius = atom->radius;
    for (int i = 0; i < atom->nlocal; i++)
      if (mask[i] & groupbit)
        loc[2] += INERTIA * rmass[i] * radius[i] * radius[i] *
            (om[i][0] * om[i][0] + om[i][1] * om[i][1] + om[i][2] * om[i][2]);
  }
}

void FixGranvibLedger::kinetic(double *k) const
{
  double loc[3];
  kinetic_local(loc);
  MPI_Allreduce(loc, k, 3, MPI_DOUBLE, MPI_SUM, world);
  for (int a = 0; a < 3; a++) k[a] *= 0.5 * force->mvv2e;
}

/* ---------------------------------------------------------------------- */

// sum_i f_g,i . x_i (gravity along z): Delta Phi = -(G - G0)
double FixGranvibLedger::gravity_local() const
{
  double **x = atom->x;
  int *mask = atom->mask;
  double loc = 0.0, fg[3];
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit) {
      gravity_force(i, fg);
      loc += fg[2] * x[i][2];
    }
  return loc;
}

double FixGranvibLedger::gravity_sum() const
{
  double loc = gravity_local(), all = 0.0;
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

/* ---------------------------------------------------------------------- */

double FixGranvibLedger::elastic_here() const
{
  return base->elastic_local() + (wall ? wall->elastic_local() : 0.0) + power->elastic_local();
}

double FixGranvibLedger::elastic_all() const
{
  double loc = elastic_here();
  double all = 0.0;
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::correction_local(double *loc) const
{
  double **f = atom->f;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const double s = force->ftm2v * dt_seg * dt_seg;
  double fg[3];
  loc[0] = loc[1] = loc[2] = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    gravity_force(i, fg);
    const double w = s / rmass[i];
    const double fz = f[i][2];
    loc[0] += w * (0.125 * fz * fz - 0.25 * fz * (fz - fg[2]));
    const double fx = f[i][0], fy = f[i][1];
    loc[1] += w * (0.125 * (fx * fx + fy * fy) - 0.25 * (fx * (fx - fg[0]) + fy * (fy - fg[1])));
  }
  // the spin: no gravity term, C_rot = -ftm2v dt^2 |tau|^2 / (8 I)
  if (atom->torque_flag && atom->radius_flag) {
    double **t = atom->torque;
    double *radius = atom->radius;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double inertia = INERTIA * rmass[i] * radius[i] * radius[i];
      loc[2] -= 0.125 * s / inertia * (t[i][0] * t[i][0] + t[i][1] * t[i][1] + t[i][2] * t[i][2]);
    }
  }
}

void FixGranvibLedger::correction_now(double *c) const
{
  double loc[3];
  correction_local(loc);
  MPI_Allreduce(loc, c, 3, MPI_DOUBLE, MPI_SUM, world);
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::setup(int /*vflag*/)
{
  // every force fix has done its setup (the ledger is defined after them): f = f(t_0)
  reduced_step = -1;
  dt_seg = update->dt;
  check_gravity_direction();
  if (started && snap_valid) check_snapshot();
  natoms_run = atom->natoms;
  count_run = group->count(igroup);
  gvec_run.clear();
  for (auto *g : gvec) gvec_run.insert(gvec_run.end(), g, g + 3);
  if (!started) {
    double loc[2] = {base->energy_local(), wall_energy_local()}, all[2];
    MPI_Allreduce(loc, all, 2, MPI_DOUBLE, MPI_SUM, world);
    eb0 = all[0];
    ew0 = all[1];
    kinetic(k0);
    g0 = gravity_sum();
    u0 = elastic_all();
    t_ref = 0.0;
    step_ref = update->ntimestep;
    dt_ref = update->dt;
    started = 1;
    rot_pending = 0;
  }
  if (rot_pending) {
    // a restart record without the rotational state: the rotational channel starts here
    double k[3];
    kinetic(k);
    k0[2] = k[2];
    corr_closed[2] = 0.0;
    epp[2].set(0.0);
    rot_pending = 0;
  }
  double p[3];
  pp_power_local(p);
  for (int a = 0; a < 3; a++) epp[a].start(p[a], update->dt);
  correction_now(c_start);
  segment_open = 1;
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::end_of_step()
{
  check_during_run();
  double p[3];
  pp_power_local(p);
  for (int a = 0; a < 3; a++) epp[a].add(p[a]);
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::post_run()
{
  if (!segment_open) return;
  double c[3];
  correction_now(c);
  for (int a = 0; a < 3; a++) {
    corr_closed[a] += c[a] - c_start[a];
    epp[a].close();
  }
  segment_open = 0;
  take_snapshot(snap);
  snap_valid = 1;

  const double periods = elapsed() * base->frequency();
  if (periods > 0.0 && periods < MIN_PERIODS && comm->me == 0)
    error->warning(FLERR,
                   "Fix granvib/ledger: its window t = {:.6g} is only {:.3g} base periods; beta and "
                   "beta_wall are steady-state values only over many periods (see the doc page)",
                   elapsed(), periods);
}

/* ---------------------------------------------------------------------- */

double FixGranvibLedger::compute_vector(int n)
{
  if (n < 0 || n >= size_vector)
    error->all(FLERR, "Fix granvib/ledger global vector index {} is out of range (1-{})", n + 1,
               size_vector);
  if (!started) return 0.0;
  if (reduced_step != update->ntimestep) {
    // one reduction: base, wall and pair work (par, perp, rot), kinetic energies (par, perp,
    // rot), end-point terms (par, perp, rot), gravity, elastic energy
    enum { L_EB, L_EW, L_EPP, L_K = L_EPP + 3, L_C = L_K + 3, L_G = L_C + 3, L_U, L_N };
    double loc[L_N] = {base->energy_local(), wall_energy_local(), epp[0].value(), epp[1].value(),
                       epp[2].value()};
    kinetic_local(loc + L_K);
    if (segment_open)
      correction_local(loc + L_C);
    else
      loc[L_C] = loc[L_C + 1] = loc[L_C + 2] = 0.0;
    loc[L_G] = gravity_local();
    loc[L_U] = elastic_here();
    double all[L_N];
    MPI_Allreduce(loc, all, L_N, MPI_DOUBLE, MPI_SUM, world);
    double k[3], corr[3];
    for (int a = 0; a < 3; a++) {
      k[a] = all[L_K + a] * (0.5 * force->mvv2e);
      corr[a] = corr_closed[a] + (segment_open ? all[L_C + a] - c_start[a] : 0.0);
    }
    const double *e = all + L_EPP;
    const double eb = all[L_EB] - eb0, ew = all[L_EW] - ew0;
    const double dphi = -(all[L_G] - g0);
    double *r = vector_all;
    r[TIME] = elapsed();
    r[EBASE] = eb;
    r[EWALL] = ew;
    r[EPP_PAR] = e[0];
    r[EPP_PERP] = e[1];
    r[DPHI] = dphi;
    r[DK_PAR] = k[0] - k0[0];
    r[DK_PERP] = k[1] - k0[1];
    r[DELASTIC] = all[L_U] - u0;
    r[RES_PAR] = r[DK_PAR] + dphi - eb - e[0] - corr[0];
    r[RES_PERP] = r[DK_PERP] - ew - e[1] - corr[1];
    r[BETA] = (e[0] != 0.0) ? -e[1] / e[0] : 0.0;
    r[BETA_WALL] = (eb != 0.0) ? -ew / eb : 0.0;
    r[DK_ROT] = k[2] - k0[2];
    r[EPP_ROT] = e[2];
    r[RES_ROT] = r[DK_ROT] - e[2] - corr[2];
    reduced_step = update->ntimestep;
  }
  return vector_all[n];
}

/* ----------------------------------------------------------------------
   global state: start references, pair work, accumulated end-point terms,
   then the state at writing (the snapshot the next run is checked against)
------------------------------------------------------------------------- */

void FixGranvibLedger::write_restart(FILE *fp)
{
  double loc[3] = {epp[0].value(), epp[1].value(), epp[2].value()}, all[3];
  MPI_Allreduce(loc, all, 3, MPI_DOUBLE, MPI_SUM, world);
  double c[3] = {0.0, 0.0, 0.0};
  if (segment_open) correction_now(c);
  double now[NSNAP];
  take_snapshot(now);
  double list[17 + NSNAP];
  int n = 0;
  list[n++] = RESTART_TAG;
  list[n++] = started;
  list[n++] = elapsed();
  list[n++] = eb0;
  list[n++] = ew0;
  list[n++] = k0[0];
  list[n++] = k0[1];
  list[n++] = g0;
  list[n++] = u0;
  for (int a = 0; a < 2; a++)
    list[n++] = corr_closed[a] + (segment_open ? c[a] - c_start[a] : 0.0);
  list[n++] = all[0];
  list[n++] = all[1];
  // the rotational channel (absent from the older format)
  list[n++] = k0[2];
  list[n++] = corr_closed[2] + (segment_open ? c[2] - c_start[2] : 0.0);
  list[n++] = all[2];
  list[n++] = rot_pending;
  for (double v : now) list[n++] = v;
  granvib_tally::write_restart_record(fp, list, n, comm->me);
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::restart(char *buf)
{
  auto *list = (double *) buf;
  const bool norot = (list[0] == RESTART_TAG_NOROT);
  if (list[0] != RESTART_TAG && !norot)
    error->all(FLERR,
               "Fix granvib/ledger {}: the restart file holds its state in an older format; use "
               "another fix ID to start a new ledger",
               id);
  int n = 1;
  started = (int) list[n++];
  t_ref = list[n++];
  step_ref = update->ntimestep;
  dt_ref = update->dt;
  eb0 = list[n++];
  ew0 = list[n++];
  k0[0] = list[n++];
  k0[1] = list[n++];
  g0 = list[n++];
  u0 = list[n++];
  corr_closed[0] = list[n++];
  corr_closed[1] = list[n++];
  const double e0 = list[n++], e1 = list[n++];
  epp[0].set(comm->me == 0 ? e0 : 0.0);
  epp[1].set(comm->me == 0 ? e1 : 0.0);
  if (norot) {
    // written without the rotational state: that channel starts at the next run
    for (int k = 0; k < NSNAP_NOROT; k++) snap[k] = list[n++];
    snap[S_KROT] = 0.0;
    k0[2] = corr_closed[2] = 0.0;
    epp[2].set(0.0);
    rot_pending = started;
    if (started && comm->me == 0)
      error->warning(FLERR,
                     "Fix granvib/ledger {}: the restart file holds no rotational state; the "
                     "rotational columns (14-16) count from the next run",
                     id);
  } else {
    k0[2] = list[n++];
    corr_closed[2] = list[n++];
    const double e2 = list[n++];
    epp[2].set(comm->me == 0 ? e2 : 0.0);
    rot_pending = (int) list[n++];
    for (double &v : snap) v = list[n++];
  }
  snap_valid = 1;
  segment_open = 0;
}
