/* ----------------------------------------------------------------------
   GRANVIB package: FixGranvibContact, the common part of fix granvib/base
   and fix granvib/wall (see fix_granvib_contact.h). The work a wall does is
   tallied with full-step velocities: P_n = sum over contacts f_n . v(t_n),
   evaluated at setup and at every end_of_step (granvib_tally.h).
------------------------------------------------------------------------- */

#include "fix_granvib_contact.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "granvib_compat.h"
#include "granvib_contact.h"
#include "granvib_physics.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double BIG = 1.0e300;
// first value of a restart record: marks the record format with parameters
static constexpr double RESTART_TAG = -4.0e300;
static constexpr int RESTART_MAX = 16;

/* ---------------------------------------------------------------------- */

FixGranvibContact::FixGranvibContact(LAMMPS *lmp_, int narg, char **arg) :
    Fix(lmp_, narg, arg), name(std::string("Fix ") + style), ename(""), kn(0.0), restitution(1.0),
    gamma1(0.0), ftm2v(1.0), restored(0), pair_ld_saved(-1), ncomp(1), nmax(0), ncontact(0),
    clist(nullptr), cforce(nullptr), power_now(0.0), elastic_now(0.0), reduced_step(-1),
    static_overlap(0.0)
{
  if (domain->dimension != 3)
    error->all(FLERR, "{} requires a 3d simulation (dimension 2 is not supported)", name);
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
  ftm2v = force->ftm2v;
  // damping of a unit mass; gamma scales as 1/sqrt(m) at fixed kn and e. The physical rate
  // (velocity units) over ftm2v is the coefficient of F = m gamma u (force units)
  gamma1 = granvib_contact::contact_in_units(e, kn, 1.0, ftm2v).gamma_n / ftm2v;
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::check_index(int n) const
{
  if (n < 0 || n >= size_vector)
    error->all(FLERR, "{} global vector index {} is out of range (1-{})", name, n + 1,
               size_vector);
}

/* ---------------------------------------------------------------------- */

int FixGranvibContact::pair_limit_damping() const
{
  if (!force->pair || !force->pair_style) return -1;
  // gran/hooke, gran/hooke/history, gran/hertz/history (+ suffixes): PairGranHookeHistory
  if (!utils::strmatch(force->pair_style, "^gran/hooke") &&
      !utils::strmatch(force->pair_style, "^gran/hertz"))
    return -1;
  return granvib_compat::GranHookeAccess::get(force->pair).limit_damping;
}

/* ---------------------------------------------------------------------- */

double FixGranvibContact::overlap_allowed(double r, double m, double vmax) const
{
  return 0.02 * r + 2.0 * vmax * std::sqrt(m / (kn * ftm2v)) + static_overlap;
}

/* ----------------------------------------------------------------------
   the overlap of a resting contact is at most the weight of the whole group over kn
------------------------------------------------------------------------- */

void FixGranvibContact::set_static_overlap()
{
  double g = 0.0;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *f = modify->fix[k];
    if (!granvib_compat::style_or_omp(f->style, "gravity")) continue;
    int dim = 0;
    auto *gv = (double *) f->extract("gvec", dim);
    if (!gv) continue;
    const double gk = std::sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
    if (std::isfinite(gk)) g += gk;
  }
  double mloc = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) mloc += atom->rmass[i];
  double mall = 0.0;
  MPI_Allreduce(&mloc, &mall, 1, MPI_DOUBLE, MPI_SUM, world);
  static_overlap = mall * g / kn;
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::check_restored(const char *what, double now, double saved) const
{
  if (now != saved)
    error->all(FLERR,
               "{} {}: {} {} differs from {} in the restart file; a fix restored from a restart "
               "file continues with its values (or use another fix ID to start anew)",
               name, id, what, now, saved);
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

  // read_restart does not restore limit_damping of gran/hooke: a fix restored from a restart
  // file has set it (restart()); without one, a value other than 0 or 1 is memory contents
  const int ld = pair_limit_damping();
  if (ld != -1 && ld != 0 && ld != 1)
    error->all(FLERR,
               "{}: pair style {} has limit_damping = {}, an uninitialised value (read_restart "
               "does not restore it, and no GRANVIB fix was restored from the restart file): "
               "restate pair_style after read_restart",
               name, force->pair_style, ld);
  if (restored && ld >= 0 && pair_ld_saved >= 0 && ld != pair_ld_saved)
    error->all(FLERR,
               "{}: pair style {} has limit_damping = {} but had {} when the restart file was "
               "written (the fix restored it from there; a pair_style restated after the fix "
               "must keep it)",
               name, force->pair_style, ld, pair_ld_saved);

  check_integrated_in_group();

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
                                    update->dt, ftm2v);
}

/* ----------------------------------------------------------------------
   every atom a time integrator moves is in the group: the base and the wall hold only the atoms
   of their group, the others would fall through the base or pass through the wall (and end as
   LAMMPS' "Lost atoms"). The error names the integrator, the count and the first atom IDs.
------------------------------------------------------------------------- */

void FixGranvibContact::check_integrated_in_group()
{
  static constexpr int NSHOW = 5;
  int *mask = atom->mask;
  tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *f = modify->fix[k];
    if (!f->time_integrate) continue;
    const int bit = f->groupbit;
    bigint loc = 0, all = 0;
    // this rank's smallest IDs outside the group (0: none)
    tagint mine[NSHOW];
    for (tagint &t : mine) t = 0;
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & bit) || (mask[i] & groupbit)) continue;
      loc++;
      tagint t = tag[i];
      for (int m = 0; m < NSHOW && t; m++)
        if (mine[m] == 0 || t < mine[m]) std::swap(t, mine[m]);
    }
    MPI_Allreduce(&loc, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    if (all == 0) continue;
    std::vector<tagint> every((std::size_t) NSHOW * comm->nprocs);
    MPI_Allgather(mine, NSHOW, MPI_LMP_TAGINT, every.data(), NSHOW, MPI_LMP_TAGINT, world);
    std::vector<tagint> ids;
    for (tagint t : every)
      if (t > 0) ids.push_back(t);
    std::sort(ids.begin(), ids.end());
    std::string list;
    for (std::size_t m = 0; m < ids.size() && m < (std::size_t) NSHOW; m++)
      list += (m ? ", " : "") + std::to_string(ids[m]);
    if (all > NSHOW) list += ", ...";
    const bool isbase = (strcmp(style, "granvib/base") == 0);
    error->all(FLERR,
               "{}: {} atoms integrated by fix {} (group {}) are outside its group {} (atom IDs "
               "{}); the {} holds only the atoms of its group, these would {}: use a group "
               "that holds every integrated atom",
               name, all, f->id, group->names[f->igroup], group->names[igroup], list,
               isbase ? "base" : "wall",
               isbase ? "fall through the base" : "pass through the wall");
  }
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::setup(int vflag)
{
  set_static_overlap();
  check_atoms();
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
  check_index(n);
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
   global state: a tag, the pair's limit_damping, the geometry's head values
   (clock, parameters), then the cumulative work
------------------------------------------------------------------------- */

void FixGranvibContact::write_restart(FILE *fp)
{
  double loc = tally.value(), all = 0.0;
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  double list[RESTART_MAX];
  int n = 0;
  list[n++] = RESTART_TAG;
  list[n++] = pair_limit_damping();
  n += pack_restart_head(list + n);
  list[n++] = all;
  granvib_tally::write_restart_record(fp, list, n, comm->me);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::restart(char *buf)
{
  auto *list = (double *) buf;
  if (list[0] != RESTART_TAG)
    error->all(FLERR,
               "{} {}: the restart file holds its state in an older format without its "
               "parameters; use another fix ID to start anew",
               name, id);
  restored = 1;
  pair_ld_saved = (int) list[1];
  // read_restart leaves limit_damping of a gran/hooke-family pair style unset (every LAMMPS
  // version from 2021 to 2026): restore it from this record, so that the run does not depend
  // on what that memory held. A pair_style restated after this fix must give the same value
  // (init() checks it).
  if (pair_ld_saved == 0 || pair_ld_saved == 1) {
    if (pair_limit_damping() != -1)
      granvib_compat::GranHookeAccess::set_limit_damping(force->pair, pair_ld_saved);
  }
  const int n = 2 + unpack_restart_head(list + 2);
  tally.set(comm->me == 0 ? list[n] : 0.0);
}

/* ---------------------------------------------------------------------- */

double FixGranvibContact::memory_usage()
{
  return (double) nmax * (sizeof(int) + ncomp * sizeof(double));
}
