// GRANVIB EDMD: the sawtooth base's contact search (base_sawtooth.h).
#include "base_sawtooth.h"

#include "base_flight.h"

#include <stdexcept>
#include <string>

namespace granvib::edmd {

double SawtoothBase::contact(const BaseMotion &b, const Particle &a, double g, double *vb)
{
  const double A = b.amplitude;
  const double speed = 4.0 * A * b.frequency;
  // skip the flight above the highest base position
  const double ts = band_reentry(a, g, a.t, A);
  double k = segment_of(b, ts);
  double tk = segment_start(b, k);
  double tcur = ts;
  if (tcur < tk) tcur = tk;    // guard against round-off in floor
  // (each pass either ends, or moves one segment on within the band, or skips a flight above
  // it: a particle in the band meets the base within a period unless it leaves it upwards)
  for (int it = 0; it < 64; ++it) {
    const bool desc = (static_cast<long long>(k) & 1LL) == 0;
    const double w = desc ? -speed : speed;
    const double te = segment_start(b, k + 1.0);
    const double zb = desc ? A - speed * (tcur - tk) : -A + speed * (tcur - tk);
    const FlightZ p = flight_z(a, g, tcur);
    const double tau = first_descent(p.z - 0.5 - zb, p.vz - w, g);
    if (tcur + tau <= te) {
      *vb = w;
      return tcur + tau;
    }
    k += 1.0;
    tk = te;
    tcur = te;
    // above the band at the segment's start: on to the segment before the re-entry's (the
    // segments between have the particle above +A throughout: no contact in them)
    const double tr = band_reentry(a, g, tcur, A);
    if (tr > tcur) {
      const double kr = segment_of(b, tr) - 1.0;
      if (kr > k) k = kr, tk = tcur = segment_start(b, k);
    }
  }
  // (cannot happen in a valid scene: the validation bounds nu t, so segments stay resolved)
  throw std::runtime_error("the sawtooth base search did not converge from t = " +
                           std::to_string(a.t) + ", z = " + std::to_string(a.z) +
                           ", v_z = " + std::to_string(a.vz) + " (a bug: please report it)");
}

}    // namespace granvib::edmd
