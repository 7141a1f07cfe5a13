/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: time integral of a power that closes the velocity-Verlet
   energy balance (see doc/src/fix_granvib_ledger.rst).

   A source whose force f_s(t_n) was applied at step n does the work
     W_s = dt [P_0/2 + P_1 + ... + P_{N-1} + P_N/2] + end-point terms,
   with P_n = f_s(t_n) . v(t_n) the power at the full-step velocity, exactly
   (the end-point terms depend only on the forces at the two ends and are added
   by fix granvib/ledger). Every run is its own segment: LAMMPS recomputes the
   forces in setup(), so the first power of a run is the setup power.
   The accumulator is per MPI rank (no communication per step); the global
   value is the sum over ranks.
------------------------------------------------------------------------- */

#ifndef LMP_GRANVIB_TALLY_H
#define LMP_GRANVIB_TALLY_H

#include <cstdio>

namespace LAMMPS_NS {
namespace granvib_tally {

  struct Trapezoid {
    double closed = 0.0;    // completed segments
    double sum = 0.0;       // dt * sum of P_n in the open segment
    double first = 0.0, last = 0.0, dt = 0.0;
    bool open = false;

    double value() const { return open ? closed + sum - 0.5 * dt * (first + last) : closed; }
    // start a new segment (a run's setup) with the setup power p
    void start(double p, double dt_)
    {
      closed = value();
      sum = p * dt_;
      first = last = p;
      dt = dt_;
      open = true;
    }
    void add(double p)
    {
      sum += p * dt;
      last = p;
    }
    // end of a run: freeze the current value
    void close()
    {
      closed = value();
      sum = first = last = 0.0;
      open = false;
    }
    void set(double v)
    {
      closed = v;
      sum = first = last = 0.0;
      open = false;
    }
  };

  // A fix's global restart record as LAMMPS reads it back (Modify::read_restart): the size in
  // bytes, then n doubles; written by rank 0 only, the values already summed over ranks.
  inline void write_restart_record(FILE *fp, const double *list, int n, int me)
  {
    if (me != 0) return;
    const int size = n * (int) sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), n, fp);
  }

}    // namespace granvib_tally
}    // namespace LAMMPS_NS

#endif
