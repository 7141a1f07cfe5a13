/* ----------------------------------------------------------------------
   GRANVIB package: fix granvib/wall
   The inside of a cylinder of radius R about the axis (xc, yc, z). A particle i
   at horizontal distance rho from the axis overlaps the wall by
   delta = rho + r_i - R > 0 and feels, with n the outward horizontal normal,
     F = -(kn delta + m_i gamma_i (v . n)) n,
   gamma_i from granvib::SpringDashpot::from_e_kn(c_w, kn ftm2v, m_i) / ftm2v
   (granvib_contact::contact_in_units, any unit style): restitution
   exactly c_w. The work is tallied as for the base (FixGranvibContact).
   With keyword tangential kt gamma_t mu, a tangential spring-dashpot with
   history and a Coulomb cap acts at the contact point r_i n
   (FixGranvibContact::tangential_force). See doc/src/fix_granvib_wall.rst.
------------------------------------------------------------------------- */

#include "fix_granvib_wall.h"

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

FixGranvibWall::FixGranvibWall(LAMMPS *lmp_, int narg, char **arg) :
    FixGranvibContact(lmp_, narg, arg)
{
  const char *sty = "Fix granvib/wall";
  if (narg < 6)
    error->all(FLERR, "Fix granvib/wall requires 3 arguments (R c_w kn), got {}", narg - 3);

  radius_wall = granvib_compat::numeric(lmp, sty, "radius R", arg[3]);
  const double cw = granvib_compat::numeric(lmp, sty, "restitution c_w", arg[4]);
  const double knw = granvib_compat::numeric(lmp, sty, "kn", arg[5]);
  if (radius_wall <= 0.0)
    error->all(FLERR, "Fix granvib/wall radius R must be > 0, got {}", radius_wall);
  if (cw <= 0.0 || cw > 1.0)
    error->all(FLERR, "Fix granvib/wall restitution c_w must be in (0,1], got {}", cw);
  if (knw <= 0.0) error->all(FLERR, "Fix granvib/wall kn must be > 0, got {}", knw);

  xc = yc = 0.0;
  int iarg = 6;
  int seen = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "center") == 0) {
      if (seen++) error->all(FLERR, "Fix granvib/wall keyword center is given twice");
      if (iarg + 2 >= narg)
        error->all(FLERR, "Fix granvib/wall keyword center needs 2 values (xc yc)");
      xc = granvib_compat::numeric(lmp, sty, "center xc", arg[iarg + 1]);
      yc = granvib_compat::numeric(lmp, sty, "center yc", arg[iarg + 2]);
      iarg += 3;
    } else if (strcmp(arg[iarg], "tangential") == 0) {
      iarg = parse_tangential(iarg, narg, arg);
    } else
      error->all(FLERR, "Unknown fix granvib/wall keyword '{}'", arg[iarg]);
  }

  check_sphere();

  ename = "c_w";
  ncomp = 2;    // f_x, f_y
  native = 1;
  set_contact(cw, knw);
  setup_history();
  size_vector = 4;    // work, contacts, work into the z motion and into the spin
}

/* ----------------------------------------------------------------------
   init(): the wall must be wider than the largest particle
------------------------------------------------------------------------- */

void FixGranvibWall::init_sizes()
{
  double *radius = atom->radius;
  int *mask = atom->mask;
  double rloc = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && radius[i] > rloc) rloc = radius[i];
  double rmax;
  MPI_Allreduce(&rloc, &rmax, 1, MPI_DOUBLE, MPI_MAX, world);
  if (rmax > 0.0 && radius_wall <= rmax)
    error->all(FLERR, "Fix granvib/wall radius R = {} is not larger than the particle radius {}",
               radius_wall, rmax);
}

/* ----------------------------------------------------------------------
   init(): an orthogonal box that holds the cylinder along x and y (unless
   that side of the box is shrink-wrapped)
------------------------------------------------------------------------- */

void FixGranvibWall::init_geometry()
{
  if (domain->triclinic)
    error->all(FLERR, "Fix granvib/wall requires an orthogonal simulation box");
  const double c[2] = {xc, yc};
  const char *axis[2] = {"x", "y"};
  const double eps = 1.0e-12 * radius_wall;
  for (int d = 0; d < 2; d++) {
    const bool lo_fixed = domain->boundary[d][0] <= 1;    // p or f
    const bool hi_fixed = domain->boundary[d][1] <= 1;
    if ((lo_fixed && c[d] - radius_wall < domain->boxlo[d] - eps) ||
        (hi_fixed && c[d] + radius_wall > domain->boxhi[d] + eps))
      error->all(FLERR,
                 "Fix granvib/wall: the cylinder ({} from {} to {}) does not fit in the box "
                 "({} from {} to {}); R = {}, center ({}, {})",
                 axis[d], c[d] - radius_wall, c[d] + radius_wall, axis[d], domain->boxlo[d],
                 domain->boxhi[d], radius_wall, xc, yc);
  }
}

/* ----------------------------------------------------------------------
   setup(): no atom outside the cylinder or overlapping it more than a contact can
------------------------------------------------------------------------- */

void FixGranvibWall::check_atoms()
{
  double **x = atom->x;
  double **v = atom->v;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  double vloc = 0.0;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit)
      vloc = std::max(vloc, std::sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1]));
  double vmax = 0.0;
  MPI_Allreduce(&vloc, &vmax, 1, MPI_DOUBLE, MPI_MAX, world);

  double loc[3] = {0.0, 0.0, 0.0};    // count, largest overlap, largest rho + r
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double dx = x[i][0] - xc, dy = x[i][1] - yc;
    const double reach = std::sqrt(dx * dx + dy * dy) + radius[i];
    loc[2] = std::max(loc[2], reach);
    const double delta = reach - radius_wall;
    if (delta > overlap_allowed(radius[i], rmass[i], vmax)) {
      loc[0] += 1.0;
      loc[1] = std::max(loc[1], delta);
    }
  }
  double all[3];
  MPI_Allreduce(&loc[0], &all[0], 1, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&loc[1], &all[1], 2, MPI_DOUBLE, MPI_MAX, world);
  if (all[0] > 0.0)
    error->all(FLERR,
               "Fix granvib/wall: {} of {} atoms in group {} lie outside the cylinder R = {} or "
               "overlap it (rho + r - R up to {:.6g}, more than a contact overlaps); the wall must "
               "enclose the bed: R >= {:.6g}",
               (bigint) all[0], group->count(igroup), group->names[igroup], radius_wall, all[1],
               all[2]);
}

/* ----------------------------------------------------------------------
   restart: the parameters (checked against the fix restored from it)
------------------------------------------------------------------------- */

int FixGranvibWall::pack_restart_head(double *list)
{
  list[0] = radius_wall;
  list[1] = xc;
  list[2] = yc;
  list[3] = restitution;
  list[4] = kn;
  return 5;
}

int FixGranvibWall::unpack_restart_head(const double *list)
{
  check_restored("radius R", radius_wall, list[0]);
  check_restored("center xc", xc, list[1]);
  check_restored("center yc", yc, list[2]);
  check_restored("restitution c_w", restitution, list[3]);
  check_restored("kn", kn, list[4]);
  return 5;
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

  grow_contacts();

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
      if (gap2 * gap2 >= lim * lim * dt * dt * vsq) {
        if (tang && !update->setupflag) xi[i][0] = xi[i][1] = xi[i][2] = 0.0;
        continue;
      }
    }
    const double rho = std::sqrt(rsq);
    if (rho == 0.0) {
      if (tang && !update->setupflag) xi[i][0] = xi[i][1] = xi[i][2] = 0.0;
      continue;
    }
    const double delta = rho - lim;
    const double nx = dx / rho, ny = dy / rho;
    const double m = rmass[i];
    const double gam = gamma1 / std::sqrt(m);
    const double vn = v[i][0] * nx + v[i][1] * ny;    // d(delta)/dt
    bool touch = false;
    const double fn = -granvib_contact::window_force(delta, vn, dt, kn, m * gam, &touch);
    if (!touch) {
      if (tang && !update->setupflag) xi[i][0] = xi[i][1] = xi[i][2] = 0.0;
      continue;
    }
    const double fx = fn * nx, fy = fn * ny;
    f[i][0] += fx;
    f[i][1] += fy;
    clist[ncontact] = i;
    if (tang) {
      // the normal from the wall into the particle (inward), a still wall
      const double normal[3] = {-nx, -ny, 0.0};
      static const double vsurf[3] = {0.0, 0.0, 0.0};
      double *c = cforce[ncontact];
      eel += tangential_force(i, normal, vsurf, fn, c);
      c[0] += fx;
      c[1] += fy;
    } else {
      cforce[ncontact][0] = fx;
      cforce[ncontact][1] = fy;
    }
    ncontact++;
    if (delta > 0.0) eel += 0.5 * kn * delta * delta;
  }
  elastic_now = eel;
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
