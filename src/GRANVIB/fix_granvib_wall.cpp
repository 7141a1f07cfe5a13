/* ----------------------------------------------------------------------
   GRANVIB package: fix granvib/wall
   The inside of a cylinder of radius R about the axis (xc, yc, z). A particle i
   at horizontal distance rho from the axis overlaps the wall by
   delta = rho + r_i - R > 0 and feels, with n the outward horizontal normal,
     F = -(kn delta + m_i gamma_i (v . n)) n,
   gamma_i from granvib::SpringDashpot::from_e_kn(c_w, kn, m_i): restitution
   exactly c_w. See doc/src/fix_granvib_wall.rst.
------------------------------------------------------------------------- */

#include "fix_granvib_wall.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "granvib_compat.h"
#include "granvib_contact.h"
#include "memory.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double BIG = 1.0e300;

/* ---------------------------------------------------------------------- */

FixGranvibWall::FixGranvibWall(LAMMPS *lmp_, int narg, char **arg) :
    Fix(lmp_, narg, arg), clist(nullptr), cforce(nullptr)
{
  const char *sty = "Fix granvib/wall";
  if (narg < 6)
    error->all(FLERR, "Fix granvib/wall requires 3 arguments (R c_w kn), got {}", narg - 3);

  radius_wall = granvib_compat::numeric(lmp, sty, "radius R", arg[3]);
  cw = granvib_compat::numeric(lmp, sty, "restitution c_w", arg[4]);
  kn = granvib_compat::numeric(lmp, sty, "kn", arg[5]);
  if (radius_wall <= 0.0)
    error->all(FLERR, "Fix granvib/wall radius R must be > 0, got {}", radius_wall);
  if (cw <= 0.0 || cw > 1.0)
    error->all(FLERR, "Fix granvib/wall restitution c_w must be in (0,1], got {}", cw);
  if (kn <= 0.0) error->all(FLERR, "Fix granvib/wall kn must be > 0, got {}", kn);

  xc = yc = 0.0;
  int iarg = 6;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "center") == 0) {
      if (iarg + 2 >= narg)
        error->all(FLERR, "Fix granvib/wall keyword center needs 2 values (xc yc)");
      xc = granvib_compat::numeric(lmp, sty, "center xc", arg[iarg + 1]);
      yc = granvib_compat::numeric(lmp, sty, "center yc", arg[iarg + 2]);
      iarg += 3;
    } else
      error->all(FLERR, "Unknown fix granvib/wall keyword '{}'", arg[iarg]);
  }

  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "Fix granvib/wall requires atom attributes radius and rmass "
                      "(atom_style sphere)");

  // damping rate for unit mass; gamma scales as 1/sqrt(m) at fixed kn and e
  gamma1 = granvib::SpringDashpot::from_e_kn(cw, kn, 1.0).gamma_n;

  vector_flag = 1;
  size_vector = 2;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  nevery = 1;

  nmax = 0;
  ncontact = 0;
  power_now = elastic_now = 0.0;
  reduced_step = -1;
  for (double &v : vector_all) v = 0.0;
}

/* ---------------------------------------------------------------------- */

FixGranvibWall::~FixGranvibWall()
{
  memory->destroy(clist);
  memory->destroy(cforce);
}

/* ---------------------------------------------------------------------- */

int FixGranvibWall::setmask()
{
  int mask = 0;
  mask |= POST_FORCE;
  mask |= END_OF_STEP;
  mask |= POST_RUN;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixGranvibWall::init()
{
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix granvib/wall does not support run_style respa");

  // every particle in the group must have a radius
  {
    int bad = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((atom->mask[i] & groupbit) && atom->radius[i] <= 0.0) bad = 1;
    int badall = 0;
    MPI_Allreduce(&bad, &badall, 1, MPI_INT, MPI_MAX, world);
    if (badall)
      error->all(FLERR, "Fix granvib/wall: atoms in group {} have radius 0 (set diameter)",
                 group->names[igroup]);
  }

  double *rmass = atom->rmass;
  double *radius = atom->radius;
  int *mask = atom->mask;
  double loc[2] = {BIG, 0.0};
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit) {
      if (rmass[i] < loc[0]) loc[0] = rmass[i];
      if (radius[i] > loc[1]) loc[1] = radius[i];
    }
  double mall, rmax;
  MPI_Allreduce(&loc[0], &mall, 1, MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(&loc[1], &rmax, 1, MPI_DOUBLE, MPI_MAX, world);
  if (rmax > 0.0 && radius_wall <= rmax)
    error->all(FLERR, "Fix granvib/wall radius R = {} is not larger than the particle radius {}",
               radius_wall, rmax);
  if (mall < BIG) {
    granvib_contact::check_timestep(error, comm->me, "Fix granvib/wall", "c_w", cw, kn, mall,
                                    update->dt);
  }
}

/* ---------------------------------------------------------------------- */

void FixGranvibWall::setup(int vflag)
{
  post_force(vflag);
  power_now = local_power();
  tally.start(power_now, update->dt);
}

/* ---------------------------------------------------------------------- */

void FixGranvibWall::contact_forces()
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
    memory->create(clist, nmax, "granvib/wall:clist");
    memory->create(cforce, nmax, 2, "granvib/wall:cforce");
  }

  const double dt = update->dt;
  ncontact = 0;
  double eel = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double dx = x[i][0] - xc;
    const double dy = x[i][1] - yc;
    const double rsq = dx * dx + dy * dy;
    // skip unless within half a step of touching: lim - rho >= (lim^2 - rsq) / (2 lim)
    // must exceed dt |v_xy| / 2 >= dt |v_n| / 2 (no square root for the bulk of atoms)
    const double lim = radius_wall - radius[i];
    const double gap2 = lim * lim - rsq;
    if (gap2 > 0.0) {
      const double vsq = v[i][0] * v[i][0] + v[i][1] * v[i][1];
      if (gap2 * gap2 >= lim * lim * dt * dt * vsq) continue;
    }
    const double rho = std::sqrt(rsq);
    if (rho == 0.0) continue;
    const double delta = rho - lim;
    const double nx = dx / rho, ny = dy / rho;
    const double m = rmass[i];
    const double gam = gamma1 / std::sqrt(m);
    const double vn = v[i][0] * nx + v[i][1] * ny;    // d(delta)/dt
    bool touch = false;
    const double fn = -granvib_contact::window_force(delta, vn, dt, kn, m * gam, &touch);
    if (!touch) continue;
    const double fx = fn * nx, fy = fn * ny;
    f[i][0] += fx;
    f[i][1] += fy;
    clist[ncontact] = i;
    cforce[ncontact][0] = fx;
    cforce[ncontact][1] = fy;
    ncontact++;
    if (delta > 0.0) eel += 0.5 * kn * delta * delta;
  }
  elastic_now = eel;
}

/* ---------------------------------------------------------------------- */

void FixGranvibWall::post_force(int /*vflag*/)
{
  contact_forces();
}

/* ---------------------------------------------------------------------- */

double FixGranvibWall::local_power() const
{
  double **v = atom->v;
  double p = 0.0;
  for (int k = 0; k < ncontact; k++) {
    const int i = clist[k];
    p += cforce[k][0] * v[i][0] + cforce[k][1] * v[i][1];
  }
  return p;
}

/* ---------------------------------------------------------------------- */

void FixGranvibWall::end_of_step()
{
  power_now = local_power();
  tally.add(power_now);
}

/* ---------------------------------------------------------------------- */

void FixGranvibWall::post_run()
{
  tally.close();
}

/* ---------------------------------------------------------------------- */

double FixGranvibWall::compute_vector(int n)
{
  if (reduced_step != update->ntimestep) {
    double loc[2] = {tally.value(), (double) ncontact};
    MPI_Allreduce(loc, vector_all, 2, MPI_DOUBLE, MPI_SUM, world);
    reduced_step = update->ntimestep;
  }
  return vector_all[n];
}

/* ---------------------------------------------------------------------- */

void FixGranvibWall::write_restart(FILE *fp)
{
  double loc = tally.value(), all = 0.0;
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me == 0) {
    int size = sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(&all, sizeof(double), 1, fp);
  }
}

/* ---------------------------------------------------------------------- */

void FixGranvibWall::restart(char *buf)
{
  auto *list = (double *) buf;
  tally.set(comm->me == 0 ? list[0] : 0.0);
}

/* ---------------------------------------------------------------------- */

double FixGranvibWall::memory_usage()
{
  return (double) nmax * (sizeof(int) + 2 * sizeof(double));
}
