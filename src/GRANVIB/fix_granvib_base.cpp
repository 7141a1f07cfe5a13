/* ----------------------------------------------------------------------
   GRANVIB package: fix granvib/base
   A planar floor at z_b(t) (granvib::BaseMotion), normal +z. A particle i of
   radius r_i and mass m_i overlapping it by delta = r_i - (z_i - z_b) > 0 feels
     F_z = kn delta - m_i gamma_i (v_z - v_b),
   gamma_i from granvib::SpringDashpot::from_e_kn(c_b, kn ftm2v, m_i) / ftm2v
   (granvib_contact::contact_in_units, any unit style), so that the
   restitution against the base is exactly c_b. The work done by the base is
   tallied with full-step velocities (granvib_tally.h, FixGranvibContact),
   With keyword tangential kt gamma_t mu, a tangential spring-dashpot with
   history and a Coulomb cap acts at the contact point -r_i z
   (FixGranvibContact::tangential_force), see doc/src/fix_granvib_base.rst.
------------------------------------------------------------------------- */

#include "fix_granvib_base.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "granvib_compat.h"
#include "granvib_contact.h"
#include "group.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

FixGranvibBase::FixGranvibBase(LAMMPS *lmp_, int narg, char **arg) :
    FixGranvibContact(lmp_, narg, arg)
{
  const char *sty = "Fix granvib/base";
  if (narg < 7)
    error->all(FLERR, "Fix granvib/base requires 4 arguments (A nu c_b kn), got {}", narg - 3);

  motion.amplitude = granvib_compat::numeric(lmp, sty, "amplitude", arg[3]);
  motion.frequency = granvib_compat::numeric(lmp, sty, "frequency", arg[4]);
  const double cb = granvib_compat::numeric(lmp, sty, "restitution c_b", arg[5]);
  const double knb = granvib_compat::numeric(lmp, sty, "kn", arg[6]);
  if (motion.amplitude < 0.0)
    error->all(FLERR, "Fix granvib/base amplitude must be >= 0, got {}", motion.amplitude);
  if (motion.frequency <= 0.0)
    error->all(FLERR, "Fix granvib/base frequency must be > 0, got {}", motion.frequency);
  if (cb <= 0.0 || cb > 1.0)
    error->all(FLERR, "Fix granvib/base restitution c_b must be in (0,1], got {}", cb);
  if (knb <= 0.0) error->all(FLERR, "Fix granvib/base kn must be > 0, got {}", knb);

  motion.waveform = granvib::Waveform::Sawtooth;
  motion.z0 = 0.0;
  motion.phase = 0.0;
  int iarg = 7;
  int seen[3] = {0, 0, 0};
  while (iarg < narg) {
    if (strcmp(arg[iarg], "tangential") == 0) {
      iarg = parse_tangential(iarg, narg, arg);
      continue;
    }
    const int k = (strcmp(arg[iarg], "waveform") == 0) ? 0
        : (strcmp(arg[iarg], "z0") == 0)               ? 1
        : (strcmp(arg[iarg], "phase") == 0)            ? 2
                                                       : -1;
    if (k < 0) error->all(FLERR, "Unknown fix granvib/base keyword '{}'", arg[iarg]);
    if (iarg + 1 >= narg)
      error->all(FLERR, "Fix granvib/base keyword {} needs a value", arg[iarg]);
    if (seen[k]++) error->all(FLERR, "Fix granvib/base keyword {} is given twice", arg[iarg]);
    if (strcmp(arg[iarg], "waveform") == 0) {
      if (strcmp(arg[iarg + 1], "sawtooth") == 0)
        motion.waveform = granvib::Waveform::Sawtooth;
      else if (strcmp(arg[iarg + 1], "sine") == 0)
        motion.waveform = granvib::Waveform::Sine;
      else
        error->all(FLERR, "Fix granvib/base waveform must be sawtooth or sine, got '{}'",
                   arg[iarg + 1]);
    } else if (strcmp(arg[iarg], "z0") == 0) {
      motion.z0 = granvib_compat::numeric(lmp, sty, "z0", arg[iarg + 1]);
    } else if (strcmp(arg[iarg], "phase") == 0) {
      double p = granvib_compat::numeric(lmp, sty, "phase", arg[iarg + 1]);
      if (p < 0.0 || p >= 1.0)
        error->all(FLERR, "Fix granvib/base phase must be in [0,1) periods, got {}", p);
      motion.phase = p;
    }
    iarg += 2;
  }

  check_sphere();
  if (domain->zperiodic)
    error->all(FLERR, "Fix granvib/base requires a non-periodic z boundary");

  ename = "c_b";
  ncomp = 1;    // f_z
  native = 0;
  set_contact(cb, knb);
  setup_history();
  size_vector = 6;
  time_depend = 1;

  t_ref = 0.0;
  dt_ref = update->dt;
  step_ref = update->ntimestep;
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::init_geometry()
{
  if (domain->zperiodic)
    error->all(FLERR, "Fix granvib/base requires a non-periodic z boundary");
  // a fixed lower z boundary: the base must stay inside the box
  const double zlow = motion.z0 - motion.amplitude;
  if (domain->boundary[2][0] == 1 && zlow < domain->boxlo[2])
    error->all(FLERR,
               "Fix granvib/base: the base goes down to z0 - A = {}, below the fixed ('f') lower "
               "z boundary of the box at {}; atoms on it would be lost",
               zlow, domain->boxlo[2]);
  // the motion must be resolved by the timestep
  if (motion.amplitude > 0.0 && update->dt * motion.frequency > 0.05)
    error->all(FLERR,
               "Fix granvib/base timestep {} resolves the base period 1/nu = {} with only {:.3g} "
               "steps (at least 20 are needed; nu is in 1/time units of units {})",
               update->dt, 1.0 / motion.frequency, 1.0 / (update->dt * motion.frequency),
               update->unit_style);
}

/* ----------------------------------------------------------------------
   setup(): no atom below the base or overlapping it more than a contact can
------------------------------------------------------------------------- */

void FixGranvibBase::check_atoms()
{
  double **x = atom->x;
  double **v = atom->v;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double zb = motion.z(current_time());

  double vloc = 0.0;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) vloc = std::max(vloc, std::fabs(v[i][2]));
  double vmax = 0.0;
  MPI_Allreduce(&vloc, &vmax, 1, MPI_DOUBLE, MPI_MAX, world);
  vmax += 2.0 * granvib::kPi * motion.amplitude * motion.frequency;    // >= |v_b|

  double loc[2] = {0.0, 0.0};    // count, largest overlap
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double delta = radius[i] - (x[i][2] - zb);
    if (delta > overlap_allowed(radius[i], rmass[i], vmax)) {
      loc[0] += 1.0;
      loc[1] = std::max(loc[1], delta);
    }
  }
  double all[2];
  MPI_Allreduce(&loc[0], &all[0], 1, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&loc[1], &all[1], 1, MPI_DOUBLE, MPI_MAX, world);
  if (all[0] > 0.0)
    error->all(FLERR,
               "Fix granvib/base: {} of {} atoms in group {} lie below the base or overlap it "
               "(z_b = {} now, r - (z - z_b) up to {:.6g}, more than a contact overlaps); every atom "
               "must start above z_b + r",
               (bigint) all[0], group->count(igroup), group->names[igroup], zb, all[1]);
}

/* ---------------------------------------------------------------------- */

double FixGranvibBase::current_time() const
{
  return t_ref + (double) (update->ntimestep - step_ref) * dt_ref;
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::reset_dt()
{
  t_ref = current_time();
  step_ref = update->ntimestep;
  dt_ref = update->dt;
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::setup(int vflag)
{
  dt_ref = update->dt;    // unchanged unless the timestep command ran (reset_dt)
  FixGranvibContact::setup(vflag);
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::contact_forces()
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  grow_contacts();

  const double t = current_time();
  const double zb = motion.z(t);
  const double vb = motion.v(t);

  const double dt = update->dt;
  ncontact = 0;
  double eel = 0.0;
  if (tang) {
    contact_forces_tangential(zb, vb);
    return;
  }
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double delta = radius[i] - (x[i][2] - zb);
    const double u = vb - v[i][2];    // d(delta)/dt
    if (delta <= -0.5 * dt * std::fabs(u)) continue;    // no overlap within the window
    const double m = rmass[i];
    const double gam = gamma1 / std::sqrt(m);
    bool touch = false;
    const double fz = granvib_contact::window_force(delta, u, dt, kn, m * gam, &touch);
    if (!touch) continue;
    f[i][2] += fz;
    clist[ncontact] = i;
    cforce[ncontact][0] = fz;
    ncontact++;
    if (delta > 0.0) eel += 0.5 * kn * delta * delta;
  }
  elastic_now = eel;
}

/* ----------------------------------------------------------------------
   keyword tangential: the normal force as above, then the tangential one
   (cforce: F_x, F_y, F_z, tau_x, tau_y, tau_z); the history of an atom out of
   contact is 0
------------------------------------------------------------------------- */

void FixGranvibBase::contact_forces_tangential(double zb, double vb)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  const bool setup_step = update->setupflag;
  static const double normal[3] = {0.0, 0.0, 1.0};
  const double vsurf[3] = {0.0, 0.0, vb};
  double eel = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double delta = radius[i] - (x[i][2] - zb);
    const double u = vb - v[i][2];    // d(delta)/dt
    bool touch = false;
    double fz = 0.0;
    if (delta > -0.5 * dt * std::fabs(u)) {
      const double m = rmass[i];
      const double gam = gamma1 / std::sqrt(m);
      fz = granvib_contact::window_force(delta, u, dt, kn, m * gam, &touch);
    }
    if (!touch) {
      if (!setup_step) xi[i][0] = xi[i][1] = xi[i][2] = 0.0;
      continue;
    }
    f[i][2] += fz;
    double *c = cforce[ncontact];
    clist[ncontact] = i;
    ncontact++;
    eel += tangential_force(i, normal, vsurf, fz, c);
    c[2] += fz;
    if (delta > 0.0) eel += 0.5 * kn * delta * delta;
  }
  elastic_now = eel;
}

/* ---------------------------------------------------------------------- */

double FixGranvibBase::local_power() const
{
  double **v = atom->v;
  double p = 0.0;
  for (int k = 0; k < ncontact; k++) p += cforce[k][0] * v[clist[k]][2];
  return p;
}

/* ----------------------------------------------------------------------
   global vector: work, base position, base velocity, contacts, the work into the x-y motion
   and into the spin (keyword tangential; 0 without)
------------------------------------------------------------------------- */

void FixGranvibBase::vector_values(const double *sum, double *out)
{
  const double t = current_time();
  out[0] = sum[0];
  out[1] = motion.z(t);
  out[2] = motion.v(t);
  out[3] = sum[1];
  out[4] = sum[2];
  out[5] = sum[3];
}

/* ----------------------------------------------------------------------
   restart: the time of the base clock (its phase) and the parameters
------------------------------------------------------------------------- */

int FixGranvibBase::pack_restart_head(double *list)
{
  list[0] = current_time();
  list[1] = motion.amplitude;
  list[2] = motion.frequency;
  list[3] = (motion.waveform == granvib::Waveform::Sine) ? 1.0 : 0.0;
  list[4] = motion.z0;
  list[5] = motion.phase;
  list[6] = restitution;
  list[7] = kn;
  return 8;
}

int FixGranvibBase::unpack_restart_head(const double *list)
{
  check_restored("amplitude A", motion.amplitude, list[1]);
  check_restored("frequency nu", motion.frequency, list[2]);
  if ((motion.waveform == granvib::Waveform::Sine ? 1.0 : 0.0) != list[3])
    error->all(FLERR,
               "Fix granvib/base {}: waveform {} differs from {} in the restart file; a fix "
               "restored from a restart file continues with its values (or use another fix ID "
               "to start anew)",
               id, motion.waveform == granvib::Waveform::Sine ? "sine" : "sawtooth",
               list[3] != 0.0 ? "sine" : "sawtooth");
  check_restored("z0", motion.z0, list[4]);
  check_restored("phase", motion.phase, list[5]);
  check_restored("restitution c_b", restitution, list[6]);
  check_restored("kn", kn, list[7]);
  t_ref = list[0];
  step_ref = update->ntimestep;
  dt_ref = update->dt;
  return 8;
}
