// GRANVIB EDMD: the base. Its kinematics z_b(t), v_b(t) are granvib::BaseMotion's (both engines
// share them: granvib_physics.h); this part owns what the hard engine predicts about it: the next
// contact of a particle in free flight, the end of a riding particle's ride, the rider's motion
// and the base's work on it, and the gravity of the base's frame.
//
// A waveform is a struct of static functions on the BaseMotion (base_sawtooth.h, base_sine.h):
//   kFollow         riders move with z_b(t) + 1/2 (else linearly: v_z the stroke's, no gravity)
//   contact         the next base contact of a free particle from its stored time t_a (*vb: the
//                   base's velocity there); finite for every state of a valid scene
//   ride_end        the end of a ride (*vb: the base's velocity after it)
//   flies_off(vb)   whether a ride's end lets the particle fly on (else the base hits it)
//   frame_g         g + a_b(t), the effective gravity of the base's frame
//   unresolved      the height below which contact cannot resolve a bounce (riding below it)
//   accel_bound     the largest |a_b| a rider feels (kFollow waveforms)
//   level_time      the next time after t at which z_b = z rising or falling (kFollow waveforms)
//   ride_work       the base's work on a rider and its impulse between two times
// Base dispatches to them through with_waveform, the one registration point (with waveform_of,
// the scene's name of each): a new waveform is its own file pair, a line in each, its name in
// the scene schema (python/granvib/scene_schema.toml) and its kinematics in BaseMotion (which the
// soft engine's fix granvib/base shares). The dispatch is a switch on the waveform into inlined
// static calls: no virtual call, the same branch the engine always took.
#ifndef GRANVIB_EDMD_BASE_H
#define GRANVIB_EDMD_BASE_H

#include "base_sawtooth.h"
#include "base_sine.h"
#include "granvib_physics.h"
#include "records.h"

#include <string>

namespace granvib::edmd {

// The registration point: the waveform of a scene's [base] waveform name, and f called with
// the waveform's struct
inline Waveform waveform_of(const std::string &name)
{
  return name == "sine" ? Waveform::Sine : Waveform::Sawtooth;
}
template <class F> inline decltype(auto) with_waveform(Waveform w, F &&f)
{
  switch (w) {
  case Waveform::Sine: return f(SineBase{});
  case Waveform::Sawtooth: break;
  }
  return f(SawtoothBase{});
}

// The base of a scene: its motion and the predictions about it
struct Base : BaseMotion {
  Base() = default;
  Base(const BaseMotion &m) : BaseMotion(m) {}    // (implicit: tests build a BaseMotion)

  // riders move with z_b(t) + 1/2 (kFollow)
  bool follow() const
  {
    return with_waveform(waveform, [](auto w) { return decltype(w)::kFollow; });
  }
  double contact(const Particle &a, double g, double *vb) const
  {
    return with_waveform(waveform, [&](auto w) { return decltype(w)::contact(*this, a, g, vb); });
  }
  double ride_end(const Particle &q, double g, double *vb) const
  {
    return with_waveform(waveform,
                         [&](auto w) { return decltype(w)::ride_end(*this, q, g, vb); });
  }
  bool flies_off(double vb) const
  {
    return with_waveform(waveform, [&](auto w) { return decltype(w)::flies_off(vb); });
  }
  double frame_g(double g, double t) const
  {
    return with_waveform(waveform, [&](auto w) { return decltype(w)::frame_g(*this, g, t); });
  }
  double unresolved(double t) const
  {
    return with_waveform(waveform, [&](auto w) { return decltype(w)::unresolved(*this, t); });
  }
  double accel_bound() const
  {
    return with_waveform(waveform, [&](auto w) { return decltype(w)::accel_bound(*this); });
  }
  double level_time(double t, double z, bool rising) const
  {
    return with_waveform(waveform,
                         [&](auto w) { return decltype(w)::level_time(*this, t, z, rising); });
  }
  // the base's work on a rider with stored v_z = vz from t0 to t1 (its force m (g + a_b), m = 1)
  // and its impulse
  void ride_work(double vz, double t0, double t1, double g, double *work, double *impulse) const
  {
    with_waveform(waveform, [&](auto w) {
      decltype(w)::ride_work(*this, vz, t0, t1, g, work, impulse);
      return 0;
    });
  }
};

// the free functions the tests and the engine's parts call
inline double predict_base(const Particle &a, const Base &base, double g, double *vb)
{
  return base.contact(a, g, vb);
}
inline double ride_end(const Particle &q, const Base &base, double g, double *vb)
{
  return base.ride_end(q, g, vb);
}
inline double base_frame_g(const Base &base, double g, double t)
{
  return base.frame_g(g, t);
}

}    // namespace granvib::edmd

#endif
