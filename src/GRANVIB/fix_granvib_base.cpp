/* ----------------------------------------------------------------------
   GRANVIB package: fix granvib/base
   A planar floor at z_b(t) (granvib::BaseMotion), normal +z. A particle i of
   radius r_i and mass m_i overlapping it by delta = r_i - (z_i - z_b) > 0 feels
     F_z = kn delta - m_i gamma_i (v_z - v_b),
   gamma_i from granvib::SpringDashpot::from_e_kn(c_b, kn, m_i), so that the
   restitution against the base is exactly c_b. The work done by the base is
   tallied with full-step velocities (granvib_tally.h), see
   doc/src/fix_granvib_base.rst.
------------------------------------------------------------------------- */

#include "fix_granvib_base.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "granvib_compat.h"
#include "granvib_contact.h"
#include "memory.h"
#include "respa.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double BIG = 1.0e300;

/* ---------------------------------------------------------------------- */

FixGranvibBase::FixGranvibBase(LAMMPS *lmp_, int narg, char **arg) :
    Fix(lmp_, narg, arg), clist(nullptr), cforce(nullptr)
{
  const char *sty = "Fix granvib/base";
  if (narg < 7)
    error->all(FLERR, "Fix granvib/base requires 4 arguments (A nu c_b kn), got {}", narg - 3);

  motion.amplitude = granvib_compat::numeric(lmp, sty, "amplitude", arg[3]);
  motion.frequency = granvib_compat::numeric(lmp, sty, "frequency", arg[4]);
  cb = granvib_compat::numeric(lmp, sty, "restitution c_b", arg[5]);
  kn = granvib_compat::numeric(lmp, sty, "kn", arg[6]);
  if (motion.amplitude < 0.0)
    error->all(FLERR, "Fix granvib/base amplitude must be >= 0, got {}", motion.amplitude);
  if (motion.frequency <= 0.0)
    error->all(FLERR, "Fix granvib/base frequency must be > 0, got {}", motion.frequency);
  if (cb <= 0.0 || cb > 1.0)
    error->all(FLERR, "Fix granvib/base restitution c_b must be in (0,1], got {}", cb);
  if (kn <= 0.0) error->all(FLERR, "Fix granvib/base kn must be > 0, got {}", kn);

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

  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "Fix granvib/base requires atom attributes radius and rmass "
                      "(atom_style sphere)");
  if (domain->zperiodic)
    error->all(FLERR, "Fix granvib/base requires a non-periodic z boundary");

  // damping rate for unit mass; gamma scales as 1/sqrt(m) at fixed kn and e
  gamma1 = granvib::SpringDashpot::from_e_kn(cb, kn, 1.0).gamma_n;

  vector_flag = 1;
  size_vector = 4;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  time_depend = 1;
  nevery = 1;

  t_ref = 0.0;
  dt_ref = update->dt;
  step_ref = update->ntimestep;
  nmax = 0;
  ncontact = 0;
  power_now = elastic_now = 0.0;
  reduced_step = -1;
  for (double &v : vector_all) v = 0.0;
}

/* ---------------------------------------------------------------------- */

FixGranvibBase::~FixGranvibBase()
{
  memory->destroy(clist);
  memory->destroy(cforce);
}

/* ---------------------------------------------------------------------- */

int FixGranvibBase::setmask()
{
  int mask = 0;
  mask |= POST_FORCE;
  mask |= END_OF_STEP;
  mask |= POST_RUN;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::init()
{
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix granvib/base does not support run_style respa");
  if (domain->zperiodic)
    error->all(FLERR, "Fix granvib/base requires a non-periodic z boundary");

  // every particle in the group must have a radius
  {
    int bad = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((atom->mask[i] & groupbit) && atom->radius[i] <= 0.0) bad = 1;
    int badall = 0;
    MPI_Allreduce(&bad, &badall, 1, MPI_INT, MPI_MAX, world);
    if (badall)
      error->all(FLERR, "Fix granvib/base: atoms in group {} have radius 0 (set diameter)",
                 group->names[igroup]);
  }

  // timestep against the contact time of the lightest particle in the group

  double *rmass = atom->rmass;
  int *mask = atom->mask;
  double mmin = BIG;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && rmass[i] < mmin) mmin = rmass[i];
  double mall;
  MPI_Allreduce(&mmin, &mall, 1, MPI_DOUBLE, MPI_MIN, world);
  if (mall < BIG) {
    granvib_contact::check_timestep(error, comm->me, "Fix granvib/base", "c_b", cb, kn, mall,
                                    update->dt);
  }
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
  post_force(vflag);
  power_now = local_power();
  tally.start(power_now, update->dt);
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

  if (atom->nmax > nmax) {
    memory->destroy(clist);
    memory->destroy(cforce);
    nmax = atom->nmax;
    memory->create(clist, nmax, "granvib/base:clist");
    memory->create(cforce, nmax, "granvib/base:cforce");
  }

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
    cforce[ncontact] = fz;
    ncontact++;
    if (delta > 0.0) eel += 0.5 * kn * delta * delta;
  }
  elastic_now = eel;
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::post_force(int /*vflag*/)
{
  contact_forces();
}

/* ---------------------------------------------------------------------- */

double FixGranvibBase::local_power() const
{
  double **v = atom->v;
  double p = 0.0;
  for (int k = 0; k < ncontact; k++) p += cforce[k] * v[clist[k]][2];
  return p;
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::end_of_step()
{
  power_now = local_power();
  tally.add(power_now);
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::post_run()
{
  tally.close();
}

/* ---------------------------------------------------------------------- */

double FixGranvibBase::compute_vector(int n)
{
  if (reduced_step != update->ntimestep) {
    double loc[2] = {tally.value(), (double) ncontact};
    double all[2];
    MPI_Allreduce(loc, all, 2, MPI_DOUBLE, MPI_SUM, world);
    const double t = current_time();
    vector_all[0] = all[0];
    vector_all[1] = motion.z(t);
    vector_all[2] = motion.v(t);
    vector_all[3] = all[1];
    reduced_step = update->ntimestep;
  }
  return vector_all[n];
}

/* ----------------------------------------------------------------------
   global state: time of the base clock (its phase) and the cumulative work
------------------------------------------------------------------------- */

void FixGranvibBase::write_restart(FILE *fp)
{
  double loc = tally.value(), all = 0.0;
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  double list[2] = {current_time(), all};
  if (comm->me == 0) {
    int size = 2 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 2, fp);
  }
}

/* ---------------------------------------------------------------------- */

void FixGranvibBase::restart(char *buf)
{
  auto *list = (double *) buf;
  t_ref = list[0];
  step_ref = update->ntimestep;
  dt_ref = update->dt;
  tally.set(comm->me == 0 ? list[1] : 0.0);
}

/* ---------------------------------------------------------------------- */

double FixGranvibBase::memory_usage()
{
  return (double) nmax * (sizeof(int) + sizeof(double));
}
