// GRANVIB EDMD: the sine base z0 + A sin(2 pi (nu t + phase)) (base.h lists what a waveform
// provides). Its frame's gravity g + a_b(t) = g - omega^2 (z_b - z0) changes along the period;
// riders move with it (kFollow) until a_b falls below -g.
#ifndef GRANVIB_EDMD_BASE_SINE_H
#define GRANVIB_EDMD_BASE_SINE_H

#include "granvib_physics.h"
#include "records.h"

#include <cmath>

namespace granvib::edmd {

struct SineBase {
  static constexpr bool kFollow = true;
  static constexpr double kTwoPi = 6.283185307179586476925286766559;

  // The next time after t at which sin(2 pi (nu t + phase)) = y while rising (cos > 0) or
  // falling (kInf if |y| > 1). Within 1e-12 rad past it: t (the base is there by round-off).
  static double level_y(const BaseMotion &b, double t, double y, bool rising);
  // the same for a base height z
  static double level_time(const BaseMotion &b, double t, double z, bool rising)
  {
    return level_y(b, t, (z - b.z0) / b.amplitude, rising);
  }
  // h = z_p - 1/2 - z_b on a grid of steps of 1/(64 nu), cut where h'' = -g + omega^2 (z_b - z0)
  // changes sign (level_y), so that h is convex or concave on each step and has at most one
  // extremum there; then bisection. The flight above the band (z0 + A) is skipped in closed
  // form, so the steps searched are those the particle spends within the band.
  static double contact(const BaseMotion &b, const Particle &a, double g, double *vb);
  // where the base's acceleration falls below -g, *vb > 0 the base's velocity there (the
  // particle flies off with it); kInf when A omega^2 <= g
  static double ride_end(const BaseMotion &b, const Particle &q, double g, double *vb)
  {
    const double w = 2.0 * kPi * b.frequency, y = g / (w * w * b.amplitude);
    const double te = y < 1.0 ? level_y(b, q.t, y, true) : kInf;
    *vb = te < kInf ? b.v(te) : 0.0;
    return te;
  }
  static bool flies_off(double) { return true; }
  static double frame_g(const BaseMotion &b, double g, double t)
  {
    const double w = 2.0 * kPi * b.frequency;
    return g - w * w * (b.z(t) - b.z0);
  }
  // 64 times the round-off of h = z - 1/2 - z_b at t (z_b's phase nu t rounded, 2 pi A nu |t|
  // eps, and z's own rounding): bounces lower than this ride (Engine::apply_base), so riding is
  // exact to that height (~1e-12 at t ~ 1e3)
  static double unresolved(const BaseMotion &b, double t)
  {
    constexpr double kEps = 2.220446049250313e-16;
    return 64.0 * kEps * (2.0 * kPi * b.amplitude * b.frequency * std::fabs(t) + 2.0);
  }
  // a rider's vertical acceleration is within [-g, A omega^2]: against another particle's it
  // differs by at most g + A omega^2 (Fall::rider_accel_bound adds g)
  static double accel_bound(const BaseMotion &b)
  {
    const double w = 2.0 * kPi * b.frequency;
    return w * w * b.amplitude;
  }
  // m g dz_b + m d(v_b^2) / 2 and m g dt + m dv_b (the rider's potential and kinetic energy
  // changes, with the arithmetic of its motion)
  static void ride_work(const BaseMotion &b, double, double t0, double t1, double g,
                        double *work, double *impulse)
  {
    const double z0 = b.z(t0) + 0.5, v0 = b.v(t0), z1 = b.z(t1) + 0.5, v1 = b.v(t1);
    *work = g * (z1 - z0) + 0.5 * (v1 * v1 - v0 * v0);
    *impulse = g * (t1 - t0) + (v1 - v0);
  }
};

// (the names the tests use)
inline double sine_level_time(const BaseMotion &b, double t, double y, bool rising)
{
  return SineBase::level_y(b, t, y, rising);
}
inline double sine_height_resolution(const BaseMotion &b, double t)
{
  return SineBase::unresolved(b, t);
}

}    // namespace granvib::edmd

#endif
