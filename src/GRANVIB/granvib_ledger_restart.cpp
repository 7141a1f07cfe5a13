/* ----------------------------------------------------------------------
   GRANVIB package: fix granvib/ledger, its restart record. The record holds
   the start references, the pair work, the accumulated end-point terms and
   the state at writing (what the next run is checked against), then the
   references of the base's and wall's channel work. The older formats are
   still read: without those references (written before the base and wall had
   keyword tangential: their channel work is 0), and without the rotational
   state (its rotational columns count from the first run after read_restart,
   a warning says so).
------------------------------------------------------------------------- */

#include "fix_granvib_ledger.h"

#include "comm.h"
#include "error.h"
#include "granvib_tally.h"
#include "update.h"

using namespace LAMMPS_NS;

// first value of the restart record: the format with the end-of-run state and the rotational
// channel; RESTART_TAG_NOROT: the same without the rotational state (read; the rotational
// columns then count from the first run after read_restart)
static constexpr double RESTART_TAG = -6.0e300;
static constexpr double RESTART_TAG_NOCH = -5.0e300;
static constexpr double RESTART_TAG_NOROT = -4.0e300;
static constexpr int NSNAP_NOROT = 8;

/* ----------------------------------------------------------------------
   global state: start references, pair work, accumulated end-point terms,
   then the state at writing (the snapshot the next run is checked against)
------------------------------------------------------------------------- */

void FixGranvibLedger::write_restart(FILE *fp)
{
  double loc[3] = {epp[0].value(), epp[1].value(), epp[2].value()}, all[3];
  MPI_Allreduce(loc, all, 3, MPI_DOUBLE, MPI_SUM, world);
  double c[3] = {0.0, 0.0, 0.0};
  if (segment_open) correction_now(c);
  double now[NSNAP];
  take_snapshot(now);
  double list[21 + NSNAP];
  int n = 0;
  list[n++] = RESTART_TAG;
  list[n++] = started;
  list[n++] = elapsed();
  list[n++] = eb0;
  list[n++] = ew0;
  list[n++] = k0[0];
  list[n++] = k0[1];
  list[n++] = g0;
  list[n++] = u0;
  for (int a = 0; a < 2; a++)
    list[n++] = corr_closed[a] + (segment_open ? c[a] - c_start[a] : 0.0);
  list[n++] = all[0];
  list[n++] = all[1];
  // the rotational channel (absent from the older format)
  list[n++] = k0[2];
  list[n++] = corr_closed[2] + (segment_open ? c[2] - c_start[2] : 0.0);
  list[n++] = all[2];
  list[n++] = rot_pending;
  for (double v : now) list[n++] = v;
  // the references of the base's and wall's channel work (absent from the older formats)
  for (double e : ech0) list[n++] = e;
  granvib_tally::write_restart_record(fp, list, n, comm->me);
}

/* ---------------------------------------------------------------------- */

void FixGranvibLedger::restart(char *buf)
{
  auto *list = (double *) buf;
  const bool norot = (list[0] == RESTART_TAG_NOROT);
  const bool noch = norot || (list[0] == RESTART_TAG_NOCH);
  if (list[0] != RESTART_TAG && !noch)
    error->all(FLERR,
               "Fix granvib/ledger {}: the restart file holds its state in an older format; use "
               "another fix ID to start a new ledger",
               id);
  int n = 1;
  started = (int) list[n++];
  t_ref = list[n++];
  step_ref = update->ntimestep;
  dt_ref = update->dt;
  eb0 = list[n++];
  ew0 = list[n++];
  k0[0] = list[n++];
  k0[1] = list[n++];
  g0 = list[n++];
  u0 = list[n++];
  corr_closed[0] = list[n++];
  corr_closed[1] = list[n++];
  const double e0 = list[n++], e1 = list[n++];
  epp[0].set(comm->me == 0 ? e0 : 0.0);
  epp[1].set(comm->me == 0 ? e1 : 0.0);
  if (norot) {
    restart_norot(list + n);
  } else {
    k0[2] = list[n++];
    corr_closed[2] = list[n++];
    const double e2 = list[n++];
    epp[2].set(comm->me == 0 ? e2 : 0.0);
    rot_pending = (int) list[n++];
    for (double &v : snap) v = list[n++];
  }
  for (int k = 0; k < 4; k++) ech0[k] = noch ? 0.0 : list[n++];
  snap_valid = 1;
  segment_open = 0;
}

/* ----------------------------------------------------------------------
   the older format, written without the rotational state: after the values
   both formats share, the state at writing without K_rot. The rotational
   channel starts at the next run.
------------------------------------------------------------------------- */

void FixGranvibLedger::restart_norot(const double *list)
{
  for (int k = 0; k < NSNAP_NOROT; k++) snap[k] = list[k];
  snap[S_KROT] = 0.0;
  k0[2] = corr_closed[2] = 0.0;
  epp[2].set(0.0);
  rot_pending = started;
  if (started && comm->me == 0)
    error->warning(FLERR,
                   "Fix granvib/ledger {}: the restart file holds no rotational state; the "
                   "rotational columns (14-16) count from the next run",
                   id);
}
