// GRANVIB EDMD: the sawtooth (symmetric triangle) base, speed +-4 A nu (base.h lists what a
// waveform provides). Segment k covers the phases [1/4 + k/2, 3/4 + k/2): even k descend from +A,
// odd k rise from -A; the base frame is inertial on each, so riders move linearly with it.
#ifndef GRANVIB_EDMD_BASE_SAWTOOTH_H
#define GRANVIB_EDMD_BASE_SAWTOOTH_H

#include "granvib_physics.h"
#include "records.h"

#include <cmath>

namespace granvib::edmd {

struct SawtoothBase {
  static constexpr bool kFollow = false;
  // segment k's start (k an integer-valued double: the same bits however k was reached)
  static double segment_start(const BaseMotion &b, double k)
  {
    return (0.5 * k + 0.25 - b.phase) / b.frequency;
  }
  // the segment that contains t (floor of the phase; round-off may put it one early)
  static double segment_of(const BaseMotion &b, double t)
  {
    return std::floor(2.0 * (b.frequency * t + b.phase) - 0.5);
  }
  // segment by segment: in each, the first descent of the parabola to the moving line; the
  // flight above the band (+A) is skipped in closed form, into the segment before the one of its
  // re-entry, so the segments searched are those the particle spends within the band: at most
  // about two base periods per visit, however long the flight
  static double contact(const BaseMotion &b, const Particle &a, double g, double *vb);
  // the end of the stroke the rider moves with (v_z = the stroke's velocity); at the bottom
  // *vb > 0 (the base hits the particle), at the top < 0 (the particle flies off)
  static double ride_end(const BaseMotion &b, const Particle &q, double, double *vb)
  {
    double k = segment_of(b, q.t);
    double te = segment_start(b, k + 1.0);
    if (te <= q.t) k += 1.0, te = segment_start(b, k + 1.0);    // round-off
    const double speed = 4.0 * b.amplitude * b.frequency;
    *vb = q.vz < 0.0 ? speed : -speed;
    return te;
  }
  static bool flies_off(double vb) { return vb < 0.0; }
  static double frame_g(const BaseMotion &, double g, double) { return g; }
  static double unresolved(const BaseMotion &, double) { return 0.0; }
  static double accel_bound(const BaseMotion &) { return 0.0; }
  static double level_time(const BaseMotion &, double, double, bool) { return kInf; }
  // m g v_b dt and m g dt (the rider's v_z is the stroke's)
  static void ride_work(const BaseMotion &, double vz, double t0, double t1, double g,
                        double *work, double *impulse)
  {
    const double dt = t1 - t0;
    *work = g * vz * dt;
    *impulse = g * dt;
  }
};

}    // namespace granvib::edmd

#endif
