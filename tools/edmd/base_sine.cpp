// GRANVIB EDMD: the sine base's contact search and level crossings (base_sine.h).
#include "base_sine.h"

#include "base_flight.h"

#include <stdexcept>
#include <string>

namespace granvib::edmd {

double SineBase::level_y(const BaseMotion &b, double t, double y, bool rising)
{
  if (!(std::fabs(y) <= 1.0)) return kInf;
  // the level's phases are c + k (in periods); the first at or after t (within 1e-12 rad
  // before it: t). Absolute (k counted from 0), so that the same crossing has the same bits
  // from any t before it.
  const double as = std::asin(y) / kTwoPi;
  const double c = rising ? as : 0.5 - as;    // sin = y, cos >= 0 or <= 0
  const double k = std::ceil(b.frequency * t + b.phase - c - 1e-12 / kTwoPi);
  const double te = (k + c - b.phase) / b.frequency;
  return te > t ? te : t;
}

double SineBase::contact(const BaseMotion &base, const Particle &a, double g, double *vb)
{
  const double A = base.amplitude, nu = base.frequency;
  auto h = [&](double t) {
    const double d = t - a.t;
    return a.z + a.vz * d - 0.5 * g * d * d - 0.5 - base.z(t);
  };
  auto hd = [&](double t) { return a.vz - g * (t - a.t) - base.v(t); };
  const double w = 2.0 * kPi * nu, ystar = g / (w * w * A);
  auto hdd = [&](double t) { return -g + w * w * (base.z(t) - base.z0); };
  // the next zero of h'' after t (kInf when A omega^2 <= g: h is concave everywhere)
  auto inflection = [&](double t) {
    double best = kInf;
    for (const bool rising : {true, false}) {
      double te = level_y(base, t, ystar, rising);
      if (!(te > t)) te = level_y(base, t + 0.25 / nu, ystar, rising);
      if (te < best) best = te;
    }
    return best;
  };
  const double step = 1.0 / (64.0 * nu);
  // skip the flight above the highest base position
  double ta = band_reentry(a, g, a.t, A), ha = h(ta);
  if (ha <= 0.0 && hd(ta) < 0.0) {
    *vb = base.v(ta);
    return ta;
  }
  double tz = inflection(ta);
  // (each pass either ends, or steps on within the band, or skips a flight above it: a particle
  // in the band meets the base within a period unless it leaves it upwards, so the passes are
  // bounded by about 2 (64 + 4) per visit of the band)
  for (int it = 0; it < 4096; ++it) {
    if (!(tz > ta)) tz = inflection(ta);
    const double tb = tz < ta + step ? tz : ta + step, hb = h(tb);
    const bool convex = hdd(0.5 * (ta + tb)) > 0.0;
    double lo = ta, hi = tb;
    bool found = false;
    if (ha > 0.0 && hb <= 0.0) {
      found = true;    // (one crossing: h is convex or concave on the step)
    } else if (!convex && ha <= 0.0 && hb <= 0.0) {
      // (the first step only) at the base within round-off, receding: the particle comes back
      // within the step. The maximum of h: if above 0, the contact is after it; if not, the
      // particle never left the base beyond round-off, and touches it where it turns back.
      double l = ta, r = tb;
      for (int k = 0; k < 200 && r - l > 0; ++k) {
        const double m = 0.5 * (l + r);
        if (m <= l || m >= r) break;
        (hd(m) > 0.0 ? l : r) = m;
      }
      if (!(h(l) > 0.0)) {
        *vb = base.v(r);
        return r;
      }
      lo = l;
      found = true;
    } else if (convex && ha > 0.0 && hb > 0.0 && hd(ta) < 0.0 && hd(tb) > 0.0) {
      // possible graze: locate the minimum of h in [ta, tb]
      double l = ta, r = tb;
      for (int k = 0; k < 200 && r - l > 0; ++k) {
        const double m = 0.5 * (l + r);
        if (m <= l || m >= r) break;
        (hd(m) < 0.0 ? l : r) = m;
      }
      if (h(r) <= 0.0) {
        hi = r;
        found = true;
      }
    }
    if (found) {
      for (int k = 0; k < 200; ++k) {
        const double m = 0.5 * (lo + hi);
        if (m <= lo || m >= hi) break;
        (h(m) > 0.0 ? lo : hi) = m;
      }
      *vb = base.v(lo);
      return lo;
    }
    ta = tb;
    ha = hb;
    // above the band at the step's end: on to the re-entry (no contact before it)
    if (ha > 0.0) {
      const double tr = band_reentry(a, g, ta, A);
      if (tr > ta) {
        ta = tr;
        ha = h(ta);
        if (ha <= 0.0 && hd(ta) < 0.0) {    // (the base at its top there, within round-off)
          *vb = base.v(ta);
          return ta;
        }
      }
    }
  }
  // (cannot happen in a valid scene: the validation bounds nu t, so the steps stay resolved)
  throw std::runtime_error("the sine base search did not converge from t = " +
                           std::to_string(a.t) + ", z = " + std::to_string(a.z) +
                           ", v_z = " + std::to_string(a.vz) + " (a bug: please report it)");
}

}    // namespace granvib::edmd
