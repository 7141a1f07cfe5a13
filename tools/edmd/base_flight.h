// GRANVIB EDMD: the free flight that every waveform's contact search starts from: the first
// descent of a parabola to a level, and the flight above the band the base sweeps, skipped in
// closed form (so that a search's work does not grow with the flight's length).
#ifndef GRANVIB_EDMD_BASE_FLIGHT_H
#define GRANVIB_EDMD_BASE_FLIGHT_H

#include "records.h"

#include <cmath>

namespace granvib::edmd {

// first time tau >= 0 at which h(tau) = h0 + u tau - g tau^2/2 reaches 0 while decreasing
inline double first_descent(double h0, double u, double g)
{
  if (h0 <= 0.0 && u < 0.0) return 0.0;
  const double disc = u * u + 2.0 * g * h0;
  if (h0 < 0.0) return disc < 0.0 ? u / g : (u + std::sqrt(disc)) / g;
  return u < 0.0 ? 2.0 * h0 / (std::sqrt(disc) - u) : (u + std::sqrt(disc)) / g;
}

// A particle's height and vertical speed at t (free flight from its stored state: the
// arithmetic of every base search)
struct FlightZ {
  double z, vz;
};
inline FlightZ flight_z(const Particle &a, double g, double t)
{
  const double d = t - a.t;
  return {a.z + a.vz * d - 0.5 * g * d * d, a.vz - g * d};
}

// Where a particle above the band the base sweeps (centre above top + 1/2 at t) comes back into
// it: the first descent to top + 1/2 (t itself when it is not above)
inline double band_reentry(const Particle &a, double g, double t, double top)
{
  const FlightZ f = flight_z(a, g, t);
  const double h = f.z - 0.5 - top;
  return h > 0.0 ? t + first_descent(h, f.vz, g) : t;
}

}    // namespace granvib::edmd

#endif
