/* ----------------------------------------------------------------------
   GRANVIB package: internal fix GRANVIB/PAIRFORCE (see the header)
------------------------------------------------------------------------- */

#include "fix_granvib_pairforce.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "granvib_compat.h"
#include "memory.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixGranvibPairForce::FixGranvibPairForce(LAMMPS *lmp_, int narg, char **arg) :
    Fix(lmp_, narg, arg), active(0), step(-1), fpair(nullptr), nmax(0)
{
  if (narg != 3) error->all(FLERR, "Fix GRANVIB/PAIRFORCE is internal and takes no arguments");
  if (!atom->torque_flag)
    error->all(FLERR, "Fix GRANVIB/PAIRFORCE requires atom attribute torque (atom_style sphere)");
  comm_reverse = 6;
}

FixGranvibPairForce::~FixGranvibPairForce()
{
  memory->destroy(fpair);
}

int FixGranvibPairForce::setmask()
{
  return PRE_REVERSE;
}

void FixGranvibPairForce::setup_pre_reverse(int, int)
{
  snapshot();
}

void FixGranvibPairForce::pre_reverse(int, int)
{
  snapshot();
}

void FixGranvibPairForce::snapshot()
{
  if (!active) return;
  const int nlocal = atom->nlocal;
  const int newton = force->newton_pair;
  const int n = newton ? nlocal + atom->nghost : nlocal;
  if (atom->nmax > nmax) {
    memory->destroy(fpair);
    nmax = atom->nmax;
    memory->create(fpair, nmax, 6, "granvib/pairforce:fpair");
  }
  double **f = atom->f;
  double **torque = atom->torque;
  for (int i = 0; i < n; i++) {
    fpair[i][0] = f[i][0];
    fpair[i][1] = f[i][1];
    fpair[i][2] = f[i][2];
    fpair[i][3] = torque[i][0];
    fpair[i][4] = torque[i][1];
    fpair[i][5] = torque[i][2];
  }
  if (newton) granvib_compat::reverse_comm(lmp, this);
  step = update->ntimestep;
}

int FixGranvibPairForce::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int a = 0; a < 6; a++) buf[m++] = fpair[i][a];
  return m;
}

void FixGranvibPairForce::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list[k];
    for (int a = 0; a < 6; a++) fpair[j][a] += buf[m++];
  }
}

double FixGranvibPairForce::memory_usage()
{
  return (double) nmax * 6 * sizeof(double);
}
