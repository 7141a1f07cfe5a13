/* ----------------------------------------------------------------------
   GRANVIB package: compute granvib/power

   Two ways to the same totals, chosen by the pair style:

   per contact (gran/hooke and gran/hooke/history with normal forces only):
   for every overlapping pair (i,j) the gran/hooke normal contact force F_ij
   on i is re-evaluated exactly as the pair style did (positions at t_n, the
   velocities the force was computed with: v(t_n) - f dt/(2m), the half-step
   velocity, on every step after the first; v itself at the setup step), and
     P_par  = F_ij,z (v_i - v_j)_z,
     P_perp = F_ij,x (v_i - v_j)_x + F_ij,y (v_i - v_j)_y
   with full-step velocities v(t_n); half of each goes to i and half to j.
   Ghost velocities are refreshed by one forward communication; per-atom
   values on ghosts are summed back (newton on). Pairs of the list are counted
   once on each side with newton off. P_rot = 0 (no torques).

   per atom (every other granular pair style, with tangential friction,
   rolling and twisting: gran/hooke, gran/hooke/history, gran/hertz/history,
   granular, and their OPENMP variants): the pair force F_i and torque tau_i
   on each atom, copied right after the pair computation by the internal fix
   GRANVIB/PAIRFORCE, give the power on the atom's own kinetic energy,
     P_par,i = F_i,z v_i,z,  P_perp,i = F_i,x v_i,x + F_i,y v_i,y,
     P_rot,i = tau_i . omega_i,
   with full-step velocities. Summed over atoms, P_par and P_perp equal the
   per-contact sums above (F_ji = -F_ij), and P_rot is the rate of change of
   the rotational kinetic energy due to contacts.

   Within one step of a run the evaluation runs once when the per-atom array
   is requested first: the global vector then reduces the totals of that
   evaluation (the same sums); only the global vector is reduced over ranks.
   Coefficients of gran/hooke are read from the pair (granvib_compat.h).
------------------------------------------------------------------------- */

#include "compute_granvib_power.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_granvib_base.h"
#include "fix_granvib_pairforce.h"
#include "force.h"
#include "granvib_compat.h"
#include "granvib_physics.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

static constexpr double BIG = 1.0e300;
// undamped Hertz contact time over delta_max / v (Johnson, Contact Mechanics, 11.2)
static constexpr double HERTZ_TC = 2.9432;

/* ---------------------------------------------------------------------- */

ComputeGranvibPower::ComputeGranvibPower(LAMMPS *lmp_, int narg, char **arg) :
    Compute(lmp_, narg, arg), list(nullptr), fixpair(nullptr), power(nullptr), vel(nullptr)
{
  if (narg != 3)
    error->all(FLERR, "Compute granvib/power takes no arguments, got {}", narg - 3);
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "Compute granvib/power requires atom attributes radius and rmass "
                      "(atom_style sphere)");

  vector_flag = 1;
  size_vector = 3;
  extvector = 0;
  peratom_flag = 1;
  size_peratom_cols = 3;
  comm_forward = 6;
  comm_reverse = 3;

  kn = gamman = 0.0;
  limit_damping = 0;
  freeze_group_bit = 0;
  pair_law = LAW_OTHER;
  kn_pair = gamman_pair = 0.0;
  hooke_normal = 0;
  contact_mode = 1;

  // the pair forces and torques of each step, for the per-atom evaluation (idle otherwise)
  id_fix = std::string("GRANVIB_PAIRFORCE_") + id;
  granvib_compat::add_fix(lmp, id_fix + " all GRANVIB/PAIRFORCE");
  fixpair = static_cast<FixGranvibPairForce *>(granvib_compat::fix_by_id(lmp, id_fix));
  nmax = 0;
  tot_local[0] = tot_local[1] = tot_local[2] = 0.0;
  eval_step = -1;
  eval_setup = eval_peratom = 0;
  vector = new double[3];
  vector[0] = vector[1] = vector[2] = 0.0;
}

/* ---------------------------------------------------------------------- */

ComputeGranvibPower::~ComputeGranvibPower()
{
  if (modify && granvib_compat::fix_by_id(lmp, id_fix)) modify->delete_fix(id_fix);
  memory->destroy(power);
  memory->destroy(vel);
  delete[] vector;
}

/* ---------------------------------------------------------------------- */

// the per-atom arrays (power, and the velocities the contacts read) sized for atom->nmax
void ComputeGranvibPower::grow_peratom()
{
  if (atom->nmax > nmax) {
    memory->destroy(power);
    memory->destroy(vel);
    nmax = atom->nmax;
    memory->create(power, nmax, 3, "granvib/power:power");
    memory->create(vel, nmax, 6, "granvib/power:vel");
    array_atom = power;
  }
}

/* ---------------------------------------------------------------------- */

void ComputeGranvibPower::check_pair()
{
  if (force->pair == nullptr)
    error->all(FLERR, "Compute granvib/power requires a granular pair style (gran/hooke, "
                      "gran/hooke/history, gran/hertz/history, granular)");
  const char *ps = force->pair_style;
  // OPENMP variants compute the same forces into f and torque; KOKKOS keeps them on the device
  const std::string name(ps);
  const std::string base = utils::strmatch(name, "/omp$") ? name.substr(0, name.size() - 4) : name;
  if (base != "gran/hooke" && base != "gran/hooke/history" && base != "gran/hertz/history" &&
      base != "granular")
    error->all(FLERR,
               "Compute granvib/power does not support pair_style {} (supported: gran/hooke, "
               "gran/hooke/history, gran/hertz/history, granular, and their /omp variants)",
               ps);
  const bool hooke = (base == "gran/hooke");
  const bool history = (base == "gran/hooke/history");
  const bool hertz = (base == "gran/hertz/history");
  hooke_normal = 0;
  kn = gamman = 0.0;
  pair_law = (hooke || history) ? LAW_HOOKE : hertz ? LAW_HERTZ : LAW_OTHER;
  kn_pair = gamman_pair = 0.0;
  if (hooke || history || hertz) {
    auto c = granvib_compat::GranHookeAccess::get(force->pair);
    kn_pair = c.kn;
    gamman_pair = c.gamman;
  }
  if (hooke || history) {
    auto c = granvib_compat::GranHookeAccess::get(force->pair);
    const bool tangential = (c.xmu > 0.0) && (c.gammat > 0.0 || (history && c.kt > 0.0));
    hooke_normal = tangential ? 0 : 1;
    kn = c.kn;
    gamman = c.gamman;
    limit_damping = c.limit_damping;
    freeze_group_bit = c.freeze_group_bit;
  }
  contact_mode = hooke_normal;
  fixpair->active = contact_mode ? 0 : 1;
  if (!contact_mode && !atom->torque_flag)
    error->all(FLERR, "Compute granvib/power with pair_style {} requires atom attribute torque "
                      "(atom_style sphere)", ps);
}

/* ---------------------------------------------------------------------- */

bool ComputeGranvibPower::pair_torques() const
{
  if (force->pair == nullptr) return false;
  const std::string name(force->pair_style);
  const std::string base = utils::strmatch(name, "/omp$") ? name.substr(0, name.size() - 4) : name;
  if (base == "gran/hooke" || base == "gran/hooke/history" || base == "gran/hertz/history") {
    auto c = granvib_compat::GranHookeAccess::get(force->pair);
    const bool history = (base != "gran/hooke");
    return (c.xmu > 0.0) && (c.gammat > 0.0 || (history && c.kt > 0.0));
  }
  return true;
}

/* ---------------------------------------------------------------------- */

void ComputeGranvibPower::init()
{
  check_pair();
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Compute granvib/power requires ghost atoms store velocity "
                      "(comm_modify vel yes)");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Compute granvib/power does not support run_style respa");

  check_pair_timestep();

  granvib_compat::request_size_list(lmp, this, instance_me);
  eval_step = -1;
}

/* ----------------------------------------------------------------------
   the timestep against the pair contact time: gran/hooke and gran/hooke/history from kn and
   gamma_n (m_eff = m/2 of the lightest atom of the group); gran/hertz/history from kn, the
   undamped Hertz contact time at an impact speed (the largest of the group's speeds, the peak
   speed of every granvib/base, and sqrt(2 g d) with d the largest diameter) and R_eff = r/2 of
   the smallest atom. Pair granular is not checked here (fix granvib/ledger watches its
   overlaps and its work).
------------------------------------------------------------------------- */

void ComputeGranvibPower::check_pair_timestep()
{
  if (pair_law == LAW_OTHER || kn_pair <= 0.0) return;
  double *rmass = atom->rmass;
  double *radius = atom->radius;
  double **v = atom->v;
  int *mask = atom->mask;
  // min mass, min radius, -(max speed), -(max radius): one MPI_MIN
  double loc[4] = {BIG, BIG, 0.0, 0.0};
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    loc[0] = std::min(loc[0], rmass[i]);
    loc[1] = std::min(loc[1], radius[i]);
    loc[2] = std::min(loc[2], -std::sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]));
    loc[3] = std::min(loc[3], -radius[i]);
  }
  double all[4];
  MPI_Allreduce(loc, all, 4, MPI_DOUBLE, MPI_MIN, world);
  if (all[0] >= BIG || all[0] <= 0.0) return;
  const double meff = 0.5 * all[0];
  const double f = force->ftm2v;    // acceleration = ftm2v F / m in every unit style
  const double dt = update->dt;
  const char *ps = force->pair_style;
  if (pair_law == LAW_HOOKE) {
    const double w2 = f * kn_pair / meff - 0.25 * (f * gamman_pair) * (f * gamman_pair);
    if (w2 <= 0.0)
      error->all(FLERR,
                 "Compute granvib/power: pair contact is overdamped (kn = {}, gamma_n = {}, "
                 "m_eff = {} of pair_style {}, in units {}); no rebound",
                 kn_pair, gamman_pair, meff, ps, update->unit_style);
    const double tc = granvib::kPi / std::sqrt(w2);
    if (dt > tc / 5.0)
      error->all(FLERR,
                 "Compute granvib/power timestep {} exceeds t_c/5 = {} (pair contact time "
                 "t_c = {} for kn = {}, gamma_n = {}, m_eff = {} of pair_style {}, in units {})",
                 dt, tc / 5.0, tc, kn_pair, gamman_pair, meff, ps, update->unit_style);
    else if (dt > tc / 20.0 && comm->me == 0)
      error->warning(FLERR,
                     "Compute granvib/power timestep {} exceeds t_c/20 = {} (pair contact "
                     "time t_c = {} for kn = {}, gamma_n = {}, m_eff = {} of pair_style {}, in units "
                     "{})",
                     dt, tc / 20.0, tc, kn_pair, gamman_pair, meff, ps, update->unit_style);
    return;
  }
  // Hertz: F = kn sqrt(R_eff) delta^(3/2); t_c = 2.9432 delta_max / v for an impact at speed v
  double vimp = -all[2];
  double g = 0.0;
  for (int k = 0; k < modify->nfix; k++) {
    Fix *fx = modify->fix[k];
    if (strcmp(fx->style, "granvib/base") == 0) {
      auto *b = static_cast<FixGranvibBase *>(fx);
      vimp = std::max(vimp, 2.0 * granvib::kPi * b->amplitude() * b->frequency());
    } else if (granvib_compat::style_or_omp(fx->style, "gravity")) {
      int dim = 0;
      auto *gv = (double *) fx->extract("gvec", dim);
      if (gv) g += std::sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
    }
  }
  if (std::isfinite(g)) vimp = std::max(vimp, std::sqrt(2.0 * g * 2.0 * (-all[3])));
  if (!(vimp > 0.0)) return;
  const double reff = 0.5 * all[1];
  const double stiff = f * kn_pair * std::sqrt(reff);
  const double dmax = std::pow(1.25 * meff * vimp * vimp / stiff, 0.4);
  const double tc = HERTZ_TC * dmax / vimp;
  if (dt > tc / 5.0)
    error->all(FLERR,
               "Compute granvib/power timestep {} exceeds t_c/5 = {} (pair_style {}: contact "
               "time t_c = {} at impact speed {} for kn = {}, m_eff = {}, R_eff = {}, in units {})",
               dt, tc / 5.0, ps, tc, vimp, kn_pair, meff, reff, update->unit_style);
  else if (dt > tc / 20.0 && comm->me == 0)
    error->warning(FLERR,
                   "Compute granvib/power timestep {} exceeds t_c/20 = {} (pair_style {}: "
                   "contact time t_c = {} at impact speed {} for kn = {}, m_eff = {}, R_eff = {}, "
                   "in units {})",
                   dt, tc / 20.0, ps, tc, vimp, kn_pair, meff, reff, update->unit_style);
}

/* ----------------------------------------------------------------------
   the largest overlap of two atoms of the group relative to their contact distance r_i + r_j
   (over all ranks, from the neighbor list of the last build); *ti, *tj: their IDs (0 if none)
------------------------------------------------------------------------- */

double ComputeGranvibPower::max_overlap(tagint *ti, tagint *tj)
{
  *ti = *tj = 0;
  struct {
    double value;
    int rank;
  } loc = {0.0, comm->me}, all = {0.0, 0};
  tagint tags[2] = {0, 0};
  if (list) {
    double **x = atom->x;
    double *radius = atom->radius;
    int *mask = atom->mask;
    tagint *tag = atom->tag;
    for (int ii = 0; ii < list->inum; ii++) {
      const int i = list->ilist[ii];
      if (!(mask[i] & groupbit)) continue;
      int *jlist = list->firstneigh[i];
      for (int jj = 0; jj < list->numneigh[i]; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        if (!(mask[j] & groupbit)) continue;
        const double delx = x[i][0] - x[j][0];
        const double dely = x[i][1] - x[j][1];
        const double delz = x[i][2] - x[j][2];
        const double rsq = delx * delx + dely * dely + delz * delz;
        const double radsum = radius[i] + radius[j];
        if (rsq >= radsum * radsum) continue;
        const double frac = (radsum - sqrt(rsq)) / radsum;
        if (frac > loc.value) {
          loc.value = frac;
          tags[0] = std::min(tag[i], tag[j]);
          tags[1] = std::max(tag[i], tag[j]);
        }
      }
    }
  }
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  MPI_Bcast(tags, 2, MPI_LMP_TAGINT, all.rank, world);
  *ti = tags[0];
  *tj = tags[1];
  return all.value;
}

/* ---------------------------------------------------------------------- */

void ComputeGranvibPower::init_list(int /*id*/, NeighList *ptr)
{
  list = ptr;
}

/* ---------------------------------------------------------------------- */

// an evaluation of this step (per atom if asked) inside a run, not yet invalidated by init()
bool ComputeGranvibPower::evaluated(int peratom) const
{
  return update->whichflag != 0 && eval_step == update->ntimestep &&
      eval_setup == update->setupflag && (eval_peratom || !peratom);
}

/* ---------------------------------------------------------------------- */

void ComputeGranvibPower::compute_vector()
{
  invoked_vector = update->ntimestep;
  if (!evaluated(0)) evaluate(0);
  MPI_Allreduce(tot_local, vector, 3, MPI_DOUBLE, MPI_SUM, world);
}

/* ---------------------------------------------------------------------- */

void ComputeGranvibPower::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  if (!evaluated(1)) evaluate(1);
}

/* ---------------------------------------------------------------------- */

void ComputeGranvibPower::evaluate(int peratom)
{
  if (!contact_mode) {
    evaluate_atoms(peratom);
    return;
  }
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  grow_peratom();

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int newton_pair = force->newton_pair;

  // velocities: full step and the one the pair force was computed with

  const bool first = (update->setupflag || update->ntimestep == update->firststep);
  const double dtf = 0.5 * update->dt * force->ftm2v;
  for (int i = 0; i < nlocal; i++) {
    const double s = first ? 0.0 : dtf / rmass[i];
    for (int a = 0; a < 3; a++) {
      vel[i][a] = v[i][a];
      vel[i][3 + a] = v[i][a] - s * f[i][a];
    }
  }
  granvib_compat::forward_comm(lmp, this);

  if (peratom)
    for (int i = 0; i < (newton_pair ? nall : nlocal); i++)
      power[i][0] = power[i][1] = power[i][2] = 0.0;

  double tot[2] = {0.0, 0.0};
  const int inum = list->inum;
  int *ilist = list->ilist;
  int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    const double xtmp = x[i][0], ytmp = x[i][1], ztmp = x[i][2];
    const double radi = radius[i];
    int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;
      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radi + radius[j];
      if (rsq >= radsum * radsum) continue;

      // the normal force of pair gran/hooke (same operations, same velocities)
      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double rsqinv = 1.0 / rsq;
      const double vr1 = vel[i][3] - vel[j][3];
      const double vr2 = vel[i][4] - vel[j][4];
      const double vr3 = vel[i][5] - vel[j][5];
      const double vnnr = vr1 * delx + vr2 * dely + vr3 * delz;
      const double mi = rmass[i], mj = rmass[j];
      double meff = mi * mj / (mi + mj);
      if (mask[i] & freeze_group_bit) meff = mj;
      if (mask[j] & freeze_group_bit) meff = mi;
      const double damp = meff * gamman * vnnr * rsqinv;
      double ccel = kn * (radsum - r) * rinv - damp;
      if (limit_damping && (ccel < 0.0)) ccel = 0.0;

      // power into the kinetic energy, by direction, with full-step velocities
      const double ppar = delz * ccel * (vel[i][2] - vel[j][2]);
      const double pperp =
          delx * ccel * (vel[i][0] - vel[j][0]) + dely * ccel * (vel[i][1] - vel[j][1]);

      const bool jown = (newton_pair || j < nlocal);
      const double w = jown ? 1.0 : 0.5;
      tot[0] += w * ppar;
      tot[1] += w * pperp;
      if (peratom) {
        power[i][0] += 0.5 * ppar;
        power[i][1] += 0.5 * pperp;
        if (jown) {
          power[j][0] += 0.5 * ppar;
          power[j][1] += 0.5 * pperp;
        }
      }
    }
  }

  if (peratom && newton_pair) granvib_compat::reverse_comm(lmp, this);
  tot_local[0] = tot[0];
  tot_local[1] = tot[1];
  tot_local[2] = 0.0;
  eval_step = update->ntimestep;
  eval_setup = update->setupflag;
  eval_peratom = peratom;
}

/* ----------------------------------------------------------------------
   per atom, from the pair forces and torques of this step (fix GRANVIB/PAIRFORCE)
------------------------------------------------------------------------- */

void ComputeGranvibPower::evaluate_atoms(int peratom)
{
  if (fixpair->step != update->ntimestep)
    error->all(FLERR,
               "Compute granvib/power: no pair forces of step {} (pair_style {} is evaluated "
               "from the pair forces of the current step, available after a run or run 0)",
               update->ntimestep, force->pair_style);
  const int nlocal = atom->nlocal;
  grow_peratom();
  double **v = atom->v;
  double **omega = atom->omega;
  double **fp = fixpair->fpair;
  int *mask = atom->mask;
  double tot[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < nlocal; i++) {
    double ppar = 0.0, pperp = 0.0, prot = 0.0;
    if (mask[i] & groupbit) {
      ppar = fp[i][2] * v[i][2];
      pperp = fp[i][0] * v[i][0] + fp[i][1] * v[i][1];
      prot = fp[i][3] * omega[i][0] + fp[i][4] * omega[i][1] + fp[i][5] * omega[i][2];
    }
    tot[0] += ppar;
    tot[1] += pperp;
    tot[2] += prot;
    if (peratom) {
      power[i][0] = ppar;
      power[i][1] = pperp;
      power[i][2] = prot;
    }
  }
  tot_local[0] = tot[0];
  tot_local[1] = tot[1];
  tot_local[2] = tot[2];
  eval_step = update->ntimestep;
  eval_setup = update->setupflag;
  eval_peratom = peratom;
}

/* ----------------------------------------------------------------------
   pair elastic energy kn delta^2 / 2 on this rank (each pair once overall): the normal
   springs of gran/hooke and gran/hooke/history (0 for other pair styles)
------------------------------------------------------------------------- */

double ComputeGranvibPower::elastic_local()
{
  // the normal springs of gran/hooke(/history); other force laws are not re-evaluated here
  if (kn <= 0.0 || list == nullptr) return 0.0;
  double **x = atom->x;
  double *radius = atom->radius;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  double e = 0.0;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;
      const double delx = x[i][0] - x[j][0];
      const double dely = x[i][1] - x[j][1];
      const double delz = x[i][2] - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radius[i] + radius[j];
      if (rsq >= radsum * radsum) continue;
      const double delta = radsum - sqrt(rsq);
      e += ((newton_pair || j < nlocal) ? 0.5 : 0.25) * kn * delta * delta;
    }
  }
  return e;
}

/* ---------------------------------------------------------------------- */

int ComputeGranvibPower::pack_forward_comm(int n, int *list_, double *buf, int /*pbc_flag*/,
                                           int * /*pbc*/)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list_[k];
    for (int a = 0; a < 6; a++) buf[m++] = vel[j][a];
  }
  return m;
}

/* ---------------------------------------------------------------------- */

void ComputeGranvibPower::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int a = 0; a < 6; a++) vel[i][a] = buf[m++];
}

/* ---------------------------------------------------------------------- */

int ComputeGranvibPower::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = power[i][0];
    buf[m++] = power[i][1];
    buf[m++] = power[i][2];
  }
  return m;
}

/* ---------------------------------------------------------------------- */

void ComputeGranvibPower::unpack_reverse_comm(int n, int *list_, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list_[k];
    power[j][0] += buf[m++];
    power[j][1] += buf[m++];
    power[j][2] += buf[m++];
  }
}

/* ---------------------------------------------------------------------- */

double ComputeGranvibPower::memory_usage()
{
  return (double) nmax * 9 * sizeof(double);
}
