/* ----------------------------------------------------------------------
   GRANVIB package: fix granvib/base
   A planar floor at z_b(t) (granvib::BaseMotion), normal +z. A particle i of
   radius r_i and mass m_i overlapping it by delta = r_i - (z_i - z_b) > 0 feels
     F_z = kn delta - m_i gamma_i (v_z - v_b),
   gamma_i from granvib::SpringDashpot::from_e_kn(c_b, kn, m_i), so that the
   restitution against the base is exactly c_b. The work done by the base is
   tallied with full-step velocities (granvib_tally.h, FixGranvibContact),
   see doc/src/fix_granvib_base.rst.
------------------------------------------------------------------------- */

#include "fix_granvib_base.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "granvib_compat.h"
#include "granvib_contact.h"
#include "update.h"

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
  while (iarg < narg) {
    if (strcmp(arg[iarg], "waveform") != 0 && strcmp(arg[iarg], "z0") != 0 &&
        strcmp(arg[iarg], "phase") != 0)
      error->all(FLERR, "Unknown fix granvib/base keyword '{}'", arg[iarg]);
    if (iarg + 1 >= narg)
      error->all(FLERR, "Fix granvib/base keyword {} needs a value", arg[iarg]);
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
  set_contact(cb, knb);
  size_vector = 4;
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

/* ---------------------------------------------------------------------- */

double FixGranvibBase::local_power() const
{
  double **v = atom->v;
  double p = 0.0;
  for (int k = 0; k < ncontact; k++) p += cforce[k][0] * v[clist[k]][2];
  return p;
}

/* ----------------------------------------------------------------------
   global vector: work, base position, base velocity, contacts
------------------------------------------------------------------------- */

void FixGranvibBase::vector_values(const double *sum, double *out)
{
  const double t = current_time();
  out[0] = sum[0];
  out[1] = motion.z(t);
  out[2] = motion.v(t);
  out[3] = sum[1];
}

/* ----------------------------------------------------------------------
   restart: the time of the base clock (its phase) before the work
------------------------------------------------------------------------- */

int FixGranvibBase::pack_restart_head(double *list)
{
  list[0] = current_time();
  return 1;
}

int FixGranvibBase::unpack_restart_head(const double *list)
{
  t_ref = list[0];
  step_ref = update->ntimestep;
  dt_ref = update->dt;
  return 1;
}
