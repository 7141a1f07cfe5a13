/* ----------------------------------------------------------------------
   GRANVIB package: FixGranvibContact, the common part of fix granvib/base
   and fix granvib/wall (see fix_granvib_contact.h). The work a wall does is
   tallied with full-step velocities: P_n = sum over contacts f_n . v(t_n),
   evaluated at setup and at every end_of_step (granvib_tally.h).
------------------------------------------------------------------------- */

#include "fix_granvib_contact.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "granvib_contact.h"
#include "granvib_physics.h"
#include "group.h"
#include "memory.h"
#include "update.h"
#include "utils.h"

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double BIG = 1.0e300;

/* ---------------------------------------------------------------------- */

FixGranvibContact::FixGranvibContact(LAMMPS *lmp_, int narg, char **arg) :
    Fix(lmp_, narg, arg), name(std::string("Fix ") + style), ename(""), kn(0.0), restitution(1.0),
    gamma1(0.0), ncomp(1), nmax(0), ncontact(0), clist(nullptr), cforce(nullptr), power_now(0.0),
    elastic_now(0.0), reduced_step(-1)
{
  vector_flag = 1;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  nevery = 1;
  for (double &v : vector_all) v = 0.0;
}

/* ---------------------------------------------------------------------- */

FixGranvibContact::~FixGranvibContact()
{
  memory->destroy(clist);
  memory->destroy(cforce);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::set_contact(double e, double kn_)
{
  restitution = e;
  kn = kn_;
  // damping rate for unit mass; gamma scales as 1/sqrt(m) at fixed kn and e
  gamma1 = granvib::SpringDashpot::from_e_kn(e, kn, 1.0).gamma_n;
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::check_sphere()
{
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "{} requires atom attributes radius and rmass (atom_style sphere)", name);
}

/* ---------------------------------------------------------------------- */

int FixGranvibContact::setmask()
{
  int mask = 0;
  mask |= POST_FORCE;
  mask |= END_OF_STEP;
  mask |= POST_RUN;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::init()
{
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "{} does not support run_style respa", name);
  init_geometry();

  // every particle in the group must have a radius
  {
    int bad = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((atom->mask[i] & groupbit) && atom->radius[i] <= 0.0) bad = 1;
    int badall = 0;
    MPI_Allreduce(&bad, &badall, 1, MPI_INT, MPI_MAX, world);
    if (badall)
      error->all(FLERR, "{}: atoms in group {} have radius 0 (set diameter)", name,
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
  init_sizes();
  if (mall < BIG)
    granvib_contact::check_timestep(error, comm->me, name.c_str(), ename, restitution, kn, mall,
                                    update->dt);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::setup(int vflag)
{
  post_force(vflag);
  power_now = local_power();
  tally.start(power_now, update->dt);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::grow_contacts()
{
  if (atom->nmax <= nmax) return;
  memory->destroy(clist);
  memory->destroy(cforce);
  nmax = atom->nmax;
  const std::string s(style);
  memory->create(clist, nmax, (s + ":clist").c_str());
  memory->create(cforce, nmax, ncomp, (s + ":cforce").c_str());
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::post_force(int /*vflag*/)
{
  contact_forces();
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::end_of_step()
{
  power_now = local_power();
  tally.add(power_now);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::post_run()
{
  tally.close();
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::vector_values(const double *sum, double *out)
{
  out[0] = sum[0];
  out[1] = sum[1];
}

/* ---------------------------------------------------------------------- */

double FixGranvibContact::compute_vector(int n)
{
  if (reduced_step != update->ntimestep) {
    double loc[2] = {tally.value(), (double) ncontact};
    double all[2];
    MPI_Allreduce(loc, all, 2, MPI_DOUBLE, MPI_SUM, world);
    vector_values(all, vector_all);
    reduced_step = update->ntimestep;
  }
  return vector_all[n];
}

/* ----------------------------------------------------------------------
   global state: the geometry's head values, then the cumulative work
------------------------------------------------------------------------- */

void FixGranvibContact::write_restart(FILE *fp)
{
  double loc = tally.value(), all = 0.0;
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  double list[4];
  int n = pack_restart_head(list);
  list[n++] = all;
  granvib_tally::write_restart_record(fp, list, n, comm->me);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::restart(char *buf)
{
  auto *list = (double *) buf;
  const int n = unpack_restart_head(list);
  tally.set(comm->me == 0 ? list[n] : 0.0);
}

/* ---------------------------------------------------------------------- */

double FixGranvibContact::memory_usage()
{
  return (double) nmax * (sizeof(int) + ncomp * sizeof(double));
}
