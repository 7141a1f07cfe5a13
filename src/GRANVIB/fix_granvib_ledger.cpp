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

   With keyword tangential, the base and the wall exert forces along their
   surfaces and torques: their power is split by channel the same way
   (F_z v_z, F_x v_x + F_y v_y, tau . omega, tallied by those fixes) and
   subtracted from the atoms' total in each channel, so that the pair power
   stays what is left; the end-point terms need only the total forces and
   torques and are unchanged.

   The spin: fix nve/sphere updates omega with torque dt/2 / I, I = 0.4 m r^2,
   the same half-kick structure as v with f / m. The same identity with no
   gravity term gives, summed over particles,
     Delta K_rot - trapz(tau . omega) = C_rot(t_N) - C_rot(t_0),
     C_rot = -sum_i ftm2v dt^2 |tau_i|^2 / (8 I_i),
   K_rot = sum_i I_i |omega_i|^2 / 2, with tau the total torque at the end of
   each step (pair contacts, and the base and wall with keyword tangential;
   gravity exerts none). It is exact
   only for that integrator: with a pair style that exerts torques, every atom
   of the group must be integrated by fix nve/sphere (or nve/sphere/omp).

   Whatever the ledger cannot book is an error: a change of the atom count
   (every step), a gravity vector that changes, and a run that does not start
   from the state the previous one ended with (or the restart file holds):
   atom count, mass, kinetic energies, gravitational energy, base and wall work.
   Those continuity guards and the checks of the other styles are in
   granvib_ledger_guards.cpp; the restart record (and the older format it
   still reads) in granvib_ledger_restart.cpp.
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

using namespace LAMMPS_NS;
using namespace FixConst;

using granvib_ledger::INERTIA;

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
  for (double &e : ech0) e = 0.0;
  k0[0] = k0[1] = k0[2] = 0.0;
  for (int a = 0; a < 3; a++) corr_closed[a] = c_start[a] = 0.0;
  dt_seg = update->dt;
  reduced_step = -1;
  for (double &v : vector_all) v = 0.0;
  snap_valid = 0;
  for (double &v : snap) v = 0.0;
  natoms_run = count_run = 0;
  warned = 0;
  run_start[0] = run_start[1] = run_start[2] = 0.0;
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

/* ---------------------------------------------------------------------- */

double FixGranvibLedger::wall_energy_local() const
{
  return wall ? wall->energy_local() : 0.0;
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::channel_energy_local(double *e) const
{
  e[0] = base->channel_energy_local(0);
  e[1] = base->channel_energy_local(1);
  e[2] = wall ? wall->channel_energy_local(0) : 0.0;
  e[3] = wall ? wall->channel_energy_local(1) : 0.0;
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
  // the base's and wall's power by channel (z, x-y, spin; only the normal channel of each
  // without keyword tangential)
  const double *pb = base->power_channels();
  const double zero[3] = {0.0, 0.0, 0.0};
  const double *pw = wall ? wall->power_channels() : zero;
  p[0] = ppar - pb[0] - pw[0];
  p[1] = pperp - pw[1] - pb[1];
  // the torques' power on the spin (every torque is a contact torque: pair, and base and wall
  // with keyword tangential; gravity exerts none)
  double prot = 0.0;
  if (atom->torque_flag && atom->omega_flag) {
    double **t = atom->torque;
    double **om = atom->omega;
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) prot += t[i][0] * om[i][0] + t[i][1] * om[i][1] + t[i][2] * om[i][2];
  }
  p[2] = prot - pb[2] - pw[2];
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
    double loc[6] = {base->energy_local(), wall_energy_local()}, all[6];
    channel_energy_local(loc + 2);
    MPI_Allreduce(loc, all, 6, MPI_DOUBLE, MPI_SUM, world);
    eb0 = all[0];
    ew0 = all[1];
    for (int k = 0; k < 4; k++) ech0[k] = all[2 + k];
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
  compute_vector(0);
  run_start[0] = vector_all[EPP_PAR] + vector_all[EPP_PERP] + vector_all[EPP_ROT];
  run_start[1] = vector_all[EBASE];
  run_start[2] = vector_all[EWALL];
  check_overlaps();
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::end_of_step()
{
  check_during_run();
  double p[3];
  pp_power_local(p);
  for (int a = 0; a < 3; a++) epp[a].add(p[a]);
  if (update->ntimestep % granvib_ledger::OVERLAP_EVERY == 0) check_overlaps();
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
  check_overlaps();
  reduced_step = -1;
  compute_vector(0);
  check_pair_work();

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
    enum {
      L_EB, L_EW, L_EPP, L_K = L_EPP + 3, L_C = L_K + 3, L_G = L_C + 3, L_U, L_ECH, L_N = L_ECH + 4
    };
    double loc[L_N] = {base->energy_local(), wall_energy_local(), epp[0].value(), epp[1].value(),
                       epp[2].value()};
    kinetic_local(loc + L_K);
    channel_energy_local(loc + L_ECH);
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
    double ech[4];
    for (int c = 0; c < 4; c++) ech[c] = all[L_ECH + c] - ech0[c];
    // the base's z work and the wall's x-y work: the totals less the other channels
    const double eb_par = eb - ech[0] - ech[1];
    const double ew_perp = ew - ech[2] - ech[3];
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
    r[RES_PAR] = r[DK_PAR] + dphi - eb_par - ech[2] - e[0] - corr[0];
    r[RES_PERP] = r[DK_PERP] - ew_perp - ech[0] - e[1] - corr[1];
    r[BETA] = (e[0] != 0.0) ? -e[1] / e[0] : 0.0;
    r[BETA_WALL] = (eb != 0.0) ? -ew / eb : 0.0;
    r[DK_ROT] = k[2] - k0[2];
    r[EPP_ROT] = e[2];
    r[RES_ROT] = r[DK_ROT] - e[2] - ech[1] - ech[3] - corr[2];
    r[EBASE_PERP] = ech[0];
    r[EBASE_ROT] = ech[1];
    r[EWALL_PAR] = ech[2];
    r[EWALL_ROT] = ech[3];
    reduced_step = update->ntimestep;
  }
  return vector_all[n];
}
