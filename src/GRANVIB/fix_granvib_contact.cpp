/* ----------------------------------------------------------------------
   GRANVIB package: FixGranvibContact, the common part of fix granvib/base
   and fix granvib/wall (see fix_granvib_contact.h). The work a wall does is
   tallied with full-step velocities: P_n = sum over contacts f_n . v(t_n),
   evaluated at setup and at every end_of_step (granvib_tally.h). With keyword
   tangential the power is that of the force and the torque, split by
   channel: F_z v_z, F_x v_x + F_y v_y, tau . omega; the tally of the total
   and those of the two channels besides the geometry's normal one.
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
// first value of a restart record, its format: RESTART_TAG_TANG (written) holds the parameters,
// the tangential ones and the channel work; RESTART_TAG, the older format, the parameters only
// (read as a contact without tangential)
static constexpr double RESTART_TAG = -4.0e300;
static constexpr double RESTART_TAG_TANG = -6.0e300;
static constexpr int RESTART_MAX = 24;
// the frame update of the history (gran_sub_mod_tangential.cpp): only when the normal part of
// xi is this fraction of the Coulomb limit
static constexpr double EPSILON = 1.0e-10;

/* ---------------------------------------------------------------------- */

FixGranvibContact::FixGranvibContact(LAMMPS *lmp_, int narg, char **arg) :
    Fix(lmp_, narg, arg), name(std::string("Fix ") + style), ename(""), kn(0.0), restitution(1.0),
    gamma1(0.0), ftm2v(1.0), restored(0), pair_ld_saved(-1), ncomp(1), nmax(0), ncontact(0),
    clist(nullptr), cforce(nullptr), power_now(0.0), elastic_now(0.0), tang(0), kt(0.0),
    gammat(0.0), mu(0.0), xi(nullptr), native(0), reduced_step(-1), static_overlap(0.0)
{
  if (domain->dimension != 3)
    error->all(FLERR, "{} requires a 3d simulation (dimension 2 is not supported)", name);
  vector_flag = 1;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  nevery = 1;
  for (double &v : vector_all) v = 0.0;
  for (double &p : power_dir) p = 0.0;
}

/* ---------------------------------------------------------------------- */

FixGranvibContact::~FixGranvibContact()
{
  if (tang) {
    atom->delete_callback(id, Atom::GROW);
    atom->delete_callback(id, Atom::RESTART);
    memory->destroy(xi);
  }
  memory->destroy(clist);
  memory->destroy(cforce);
}

/* ----------------------------------------------------------------------
   keyword tangential kt gamma_t mu
------------------------------------------------------------------------- */

int FixGranvibContact::parse_tangential(int iarg, int narg, char **arg)
{
  const char *sty = name.c_str();
  if (tang) error->all(FLERR, "{} keyword tangential is given twice", name);
  if (iarg + 3 >= narg)
    error->all(FLERR, "{} keyword tangential needs 3 values (kt gamma_t mu), got {}", name,
               narg - iarg - 1);
  kt = granvib_compat::numeric(lmp, sty, "tangential kt", arg[iarg + 1]);
  gammat = granvib_compat::numeric(lmp, sty, "tangential gamma_t", arg[iarg + 2]);
  mu = granvib_compat::numeric(lmp, sty, "tangential mu", arg[iarg + 3]);
  if (kt < 0.0) error->all(FLERR, "{} tangential kt must be >= 0, got {}", name, kt);
  if (gammat < 0.0)
    error->all(FLERR, "{} tangential gamma_t must be >= 0, got {}", name, gammat);
  if (mu < 0.0) error->all(FLERR, "{} tangential mu must be >= 0, got {}", name, mu);
  if (kt == 0.0 && gammat == 0.0)
    error->all(FLERR,
               "{} tangential kt and gamma_t are both 0 (no tangential force); omit the keyword "
               "for a frictionless contact",
               name);
  tang = 1;
  return iarg + 4;
}

/* ----------------------------------------------------------------------
   the per-atom history: allocated, zeroed, registered for migration and restart
------------------------------------------------------------------------- */

void FixGranvibContact::setup_history()
{
  if (!tang) return;
  ncomp = 6;    // F_x, F_y, F_z, tau_x, tau_y, tau_z
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  restart_peratom = 1;
  for (int i = 0; i < atom->nmax; i++) xi[i][0] = xi[i][1] = xi[i][2] = 0.0;
  peratom_flag = 1;
  size_peratom_cols = 3;
  peratom_freq = 1;
}

/* ----------------------------------------------------------------------
   init(): the spin the torques act on, and an integrator that updates it
------------------------------------------------------------------------- */

void FixGranvibContact::check_tangential()
{
  if (!tang) return;
  if (!atom->omega_flag || !atom->torque_flag)
    error->all(FLERR,
               "{} tangential requires atom attributes omega and torque (atom_style sphere)",
               name);
  int *mask = atom->mask;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *f = modify->fix[k];
    if (!f->time_integrate || granvib_compat::style_or_omp(f->style, "nve/sphere")) continue;
    bigint loc = 0, all = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((mask[i] & groupbit) && (mask[i] & f->groupbit)) loc++;
    MPI_Allreduce(&loc, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    if (all > 0)
      error->all(FLERR,
                 "{} tangential exerts torques, and fix {} (style {}) integrates {} atoms of "
                 "group {}; the spin is integrated by fix nve/sphere (or nve/sphere/omp) only",
                 name, f->id, f->style, all, group->names[igroup]);
  }
  // the half period of the tangential spring for a solid sphere (effective mass 2/7 m) and
  // the rate of its damping, against the timestep
  double *rmass = atom->rmass;
  double mloc = BIG;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && rmass[i] < mloc) mloc = rmass[i];
  double mmin = BIG;
  MPI_Allreduce(&mloc, &mmin, 1, MPI_DOUBLE, MPI_MIN, world);
  if (mmin >= BIG) return;
  const double dt = update->dt;
  if (kt > 0.0) {
    const double tt = granvib::kPi * std::sqrt(2.0 / 7.0 * mmin / (kt * ftm2v));
    if (dt > tt / 5.0)
      error->all(FLERR,
                 "{} timestep {} exceeds t_t/5 = {} (t_t = {}: half period of the tangential "
                 "spring kt = {} for mass {})",
                 name, dt, tt / 5.0, tt, kt, mmin);
  }
  if (3.5 * gammat * dt > 1.0)
    error->all(FLERR,
               "{} tangential damping gamma_t = {} is too strong for timestep {}: the rate "
               "3.5 gamma_t of a solid sphere's sliding must stay below 1/dt = {}",
               name, gammat, dt, 1.0 / dt);
}

/* ----------------------------------------------------------------------
   the tangential force of a contact (gran_sub_mod_tangential.cpp, linear_history): xi is
   projected onto the tangent plane (keeping its length) when the normal has turned, then
   xi += v_tr dt; F_t = -kt xi - m gamma_t v_tr / ftm2v; above the Coulomb limit
   mu |F_n| the force is scaled down to it and xi set to the spring that gives it,
   xi = -(F_t + m gamma_t v_tr / ftm2v) / kt. The history is left as it is at setup (the forces
   a run recomputes there): a run split in two continues it unchanged.
------------------------------------------------------------------------- */

double FixGranvibContact::tangential_force(int i, const double *n, const double *vs, double fn,
                                           double *out)
{
  const double *v = atom->v[i];
  const double *om = atom->omega[i];
  const double r = atom->radius[i];
  const double m = atom->rmass[i];
  double *h = xi[i];
  const bool update_history = !update->setupflag;

  // relative velocity of the contact point: v - v_surface - r (omega x n), its tangential part
  const double vr[3] = {v[0] - vs[0], v[1] - vs[1], v[2] - vs[2]};
  const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
  const double wxn[3] = {om[1] * n[2] - om[2] * n[1], om[2] * n[0] - om[0] * n[2],
                         om[0] * n[1] - om[1] * n[0]};
  double vtr[3];
  for (int a = 0; a < 3; a++) vtr[a] = vr[a] - vn * n[a] - r * wxn[a];

  const double fscrit = mu * std::fabs(fn);
  if (update_history && kt > 0.0) {
    const double rsht = h[0] * n[0] + h[1] * n[1] + h[2] * n[2];
    if (std::fabs(rsht) * kt > EPSILON * fscrit) {
      const double mag = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
      for (int a = 0; a < 3; a++) h[a] -= rsht * n[a];
      const double prj = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
      const double s = (prj > 0.0) ? mag / prj : 0.0;
      for (int a = 0; a < 3; a++) h[a] *= s;
    }
    for (int a = 0; a < 3; a++) h[a] += update->dt * vtr[a];
  }
  const double damp = m * gammat / ftm2v;
  double fs[3];
  for (int a = 0; a < 3; a++) fs[a] = -kt * h[a] - damp * vtr[a];
  const double magfs = std::sqrt(fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2]);
  if (magfs > fscrit) {
    const double shrmag = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    if (kt == 0.0 || shrmag != 0.0) {
      const double s = fscrit / magfs;
      for (int a = 0; a < 3; a++) fs[a] *= s;
      if (kt > 0.0 && update_history)
        for (int a = 0; a < 3; a++) h[a] = -(fs[a] + damp * vtr[a]) / kt;
    } else
      fs[0] = fs[1] = fs[2] = 0.0;
  }
  // the torque of F_t at the contact point -r n: tau = -r (n x F_t)
  const double tq[3] = {-r * (n[1] * fs[2] - n[2] * fs[1]), -r * (n[2] * fs[0] - n[0] * fs[2]),
                        -r * (n[0] * fs[1] - n[1] * fs[0])};
  double *f = atom->f[i];
  double *t = atom->torque[i];
  for (int a = 0; a < 3; a++) {
    f[a] += fs[a];
    t[a] += tq[a];
    out[a] = fs[a];
    out[3 + a] = tq[a];
  }
  return 0.5 * kt * (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::channel_power(double *p) const
{
  double **v = atom->v;
  double **om = atom->omega;
  p[0] = p[1] = p[2] = 0.0;
  for (int k = 0; k < ncontact; k++) {
    const int i = clist[k];
    const double *c = cforce[k];
    p[0] += c[2] * v[i][2];
    p[1] += c[0] * v[i][0] + c[1] * v[i][1];
    p[2] += c[3] * om[i][0] + c[4] * om[i][1] + c[5] * om[i][2];
  }
}

/* ----------------------------------------------------------------------
   the per-atom history: grown with the atom arrays, moved with the atoms
   (sorting, migration) and written to restart files
------------------------------------------------------------------------- */

void FixGranvibContact::grow_arrays(int nmax_)
{
  memory->grow(xi, nmax_, 3, (std::string(style) + ":xi").c_str());
  array_atom = xi;
}

void FixGranvibContact::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int a = 0; a < 3; a++) xi[j][a] = xi[i][a];
}

void FixGranvibContact::set_arrays(int i)
{
  xi[i][0] = xi[i][1] = xi[i][2] = 0.0;
}

int FixGranvibContact::pack_exchange(int i, double *buf)
{
  for (int a = 0; a < 3; a++) buf[a] = xi[i][a];
  return 3;
}

int FixGranvibContact::unpack_exchange(int nlocal, double *buf)
{
  for (int a = 0; a < 3; a++) xi[nlocal][a] = buf[a];
  return 3;
}

int FixGranvibContact::pack_restart(int i, double *buf)
{
  // the first value is the count of values, itself included (Atom::extra layout)
  buf[0] = 4;
  for (int a = 0; a < 3; a++) buf[1 + a] = xi[i][a];
  return 4;
}

void FixGranvibContact::unpack_restart(int nlocal, int nth)
{
  // a restart file written with tangential, read by this fix without it: the global record
  // (restart()) refuses it
  if (!tang) return;
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int a = 0; a < 3; a++) xi[nlocal][a] = extra[nlocal][m++];
}

int FixGranvibContact::size_restart(int /*nlocal*/)
{
  return 4;
}

int FixGranvibContact::maxsize_restart()
{
  return 4;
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
  check_tangential();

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
  measure_power();
  tally.start(power_now, update->dt);
  if (tang)
    for (int k = 0; k < 2; k++) tally_ch[k].start(power_dir[other_channel(k)], update->dt);
}

/* ----------------------------------------------------------------------
   the power of the contacts at full-step velocities: total and by channel
------------------------------------------------------------------------- */

void FixGranvibContact::measure_power()
{
  if (!tang) {
    power_now = local_power();
    power_dir[0] = power_dir[1] = power_dir[2] = 0.0;
    power_dir[native] = power_now;
    return;
  }
  channel_power(power_dir);
  power_now = power_dir[native] + power_dir[other_channel(0)] + power_dir[2];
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
  measure_power();
  tally.add(power_now);
  if (tang)
    for (int k = 0; k < 2; k++) tally_ch[k].add(power_dir[other_channel(k)]);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::post_run()
{
  tally.close();
  for (auto &t : tally_ch) t.close();
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::vector_values(const double *sum, double *out)
{
  for (int k = 0; k < 4; k++) out[k] = sum[k];
}

/* ---------------------------------------------------------------------- */

double FixGranvibContact::compute_vector(int n)
{
  check_index(n);
  if (reduced_step != update->ntimestep) {
    double loc[4] = {tally.value(), (double) ncontact, tally_ch[0].value(), tally_ch[1].value()};
    double all[4];
    MPI_Allreduce(loc, all, 4, MPI_DOUBLE, MPI_SUM, world);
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
  double loc[3] = {tally.value(), tally_ch[0].value(), tally_ch[1].value()}, all[3];
  MPI_Allreduce(loc, all, 3, MPI_DOUBLE, MPI_SUM, world);
  double list[RESTART_MAX];
  int n = 0;
  list[n++] = RESTART_TAG_TANG;
  list[n++] = pair_limit_damping();
  n += pack_restart_head(list + n);
  list[n++] = all[0];
  // the tangential contact (absent from the older format)
  list[n++] = tang;
  list[n++] = kt;
  list[n++] = gammat;
  list[n++] = mu;
  list[n++] = all[1];
  list[n++] = all[2];
  granvib_tally::write_restart_record(fp, list, n, comm->me);
}

/* ---------------------------------------------------------------------- */

void FixGranvibContact::restart(char *buf)
{
  auto *list = (double *) buf;
  const bool with_tang = (list[0] == RESTART_TAG_TANG);
  if (list[0] != RESTART_TAG && !with_tang)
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
  int n = 2 + unpack_restart_head(list + 2);
  tally.set(comm->me == 0 ? list[n] : 0.0);
  n++;
  // the older format: a contact without tangential
  const double saved[4] = {with_tang ? list[n] : 0.0, with_tang ? list[n + 1] : 0.0,
                           with_tang ? list[n + 2] : 0.0, with_tang ? list[n + 3] : 0.0};
  if ((double) tang != saved[0])
    error->all(FLERR,
               "{} {}: {} in the restart file{}; a fix restored from a restart file continues "
               "with its values (or use another fix ID to start anew)",
               name, id,
               saved[0] != 0.0 ? "the contact has keyword tangential"
                               : "the contact has no keyword tangential",
               tang ? ", but tangential is given now" : ", but it is not given now");
  if (tang) {
    check_restored("tangential kt", kt, saved[1]);
    check_restored("tangential gamma_t", gammat, saved[2]);
    check_restored("tangential mu", mu, saved[3]);
    tally_ch[0].set(comm->me == 0 ? list[n + 4] : 0.0);
    tally_ch[1].set(comm->me == 0 ? list[n + 5] : 0.0);
  }
}

/* ---------------------------------------------------------------------- */

double FixGranvibContact::memory_usage()
{
  double bytes = (double) nmax * (sizeof(int) + ncomp * sizeof(double));
  if (tang) bytes += (double) atom->nmax * 3 * sizeof(double);
  return bytes;
}
