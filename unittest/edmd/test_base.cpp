// The base part (tools/edmd/base.h): the next base contact after long flights, against
// fine-step integration of h = z_p - 1/2 - z_b in long double, for both waveforms; and the
// search's work, which must not grow with the flight.
#include "test_util.h"

#include <chrono>
#include <cmath>
#include <gtest/gtest.h>
#include <random>

using namespace granvib;
using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {

BaseMotion base_of(Waveform w, double A, double nu, double phase)
{
  BaseMotion b;
  b.waveform = w;
  b.amplitude = A;
  b.frequency = nu;
  b.phase = phase;
  return b;
}

// h at t0 + d in long double (the particle's parabola from its stored state, the base exactly)
long double h_exact(const Particle &a, const BaseMotion &b, long double g, long double t)
{
  const long double d = t - a.t;
  const long double s = static_cast<long double>(b.frequency) * t + b.phase;
  const long double f = s - std::floor(s);
  long double zb;
  if (b.waveform == Waveform::Sine) {
    zb = b.z0 + b.amplitude * std::sin(2.0L * 3.14159265358979323846264338327950288L * f);
  } else {
    const long double tri = f < 0.25L ? 4.0L * f : f < 0.75L ? 2.0L - 4.0L * f : 4.0L * f - 4.0L;
    zb = b.z0 + b.amplitude * tri;
  }
  return a.z + a.vz * d - 0.5L * g * d * d - 0.5L - zb;
}

// The first contact in fine steps of 1e-3 period from `from` (h > 0 there) over `span`; the
// crossing bisected in long double. -1 if none. (Above the band, z - 1/2 > z0 + A, h > 0 without
// evaluating the base.)
long double brute_contact(const Particle &a, const BaseMotion &b, double g, long double from,
                          long double span)
{
  const long double step = 1e-3L / b.frequency;
  long double lo = from;
  if (h_exact(a, b, g, lo) <= 0) return lo;
  for (long double t = from + step; t <= from + span; t += step) {
    const long double d = t - a.t;
    if (a.z + a.vz * d - 0.5L * g * d * d - 0.5L > b.z0 + b.amplitude) {
      lo = t;
      continue;
    }
    if (h_exact(a, b, g, t) <= 0) {
      long double hi = t;
      for (int k = 0; k < 200; ++k) {
        const long double m = 0.5L * (lo + hi);
        (h_exact(a, b, g, m) > 0 ? lo : hi) = m;
      }
      return lo;
    }
    lo = t;
  }
  return -1;
}

// Particles launched from the base upwards (a base contact just before) faster than the base
// moves, flights of F base periods (F from 1e1 to 1e3: the brute force steps through all of it)
void check_long_flights(Waveform w, uint64_t seed, int cases, int *skipped_periods)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < cases; ++k) {
    const double nu = 0.3 + 3.0 * U(rng), A = 0.05 + 0.5 * U(rng);
    const BaseMotion b = base_of(w, A, nu, U(rng));
    const double periods = std::pow(10.0, 1.0 + 2.0 * U(rng));
    const double vz = b.peak_speed() + 0.5 + 3.0 * U(rng), g = 2.0 * vz * nu / periods;
    const double t0 = 50.0 * U(rng);
    const Particle a = make_particle(0, 0, b.z(t0) + 0.5 + 1e-9, 0, 0, vz, t0);
    double vb = 0;
    const double tp = predict_base(a, b, g, &vb);
    const long double tf = brute_contact(a, b, g, t0 + 1e-6 / nu, 4.0 * vz / g + 4.0 / nu);
    ASSERT_GT(tf, 0) << "case " << k;
    ASSERT_NEAR(tp, double(tf), 1e-9 * (1.0 + std::fabs(tp))) << "case " << k << " periods "
                                                               << periods;
    ASSERT_NEAR(vb, b.v(tp), 1e-12 * (1.0 + std::fabs(vb))) << "case " << k;
    *skipped_periods += int((tp - t0) * nu);
  }
}

// Flights of up to 1e8 base periods: the brute force starts 3 periods before the re-entry into
// the band (computed in long double, independently of the engine's closed form) and checks that
// the particle stays above the band from the launch to there (at 1e4 points)
void check_very_long_flights(Waveform w, uint64_t seed, int cases)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < cases; ++k) {
    const double nu = 0.3 + 3.0 * U(rng), A = 0.05 + 0.5 * U(rng);
    const BaseMotion b = base_of(w, A, nu, U(rng));
    const double periods = std::pow(10.0, 3.0 + 5.0 * U(rng));
    const double vz = b.peak_speed() + 0.5 + 3.0 * U(rng), g = 2.0 * vz * nu / periods;
    const double t0 = 50.0 * U(rng);
    const Particle a = make_particle(0, 0, b.z(t0) + 0.5 + 1e-9, 0, 0, vz, t0);
    double vb = 0;
    const double tp = predict_base(a, b, g, &vb);
    // re-entry at z = A + 1/2, descending: a.z + u d - g d^2 / 2 = A + 1/2
    const long double u = a.vz, dh = static_cast<long double>(a.z) - 0.5L - A;
    const long double dr = (u + std::sqrt(u * u + 2.0L * g * dh)) / g;
    const long double tr = a.t + dr;
    ASSERT_GT(tr - 3.0L / nu, a.t + 1.0L / nu) << "case " << k;
    const long double tf = brute_contact(a, b, g, tr - 3.0L / nu, 8.0L / nu);
    ASSERT_GT(tf, 0) << "case " << k;
    // (the parabola's round-off at d ~ 1e8 / nu: its terms u d and g d^2 / 2 are ~1e8 v_b / nu,
    // rounded at ~1e-8; the contact moves by that over the relative speed)
    const double tol = 1e-15 * double(u * dr) / std::fabs(a.vz - g * (tp - a.t)) + 1e-9 * tp;
    ASSERT_NEAR(tp, double(tf), tol) << "case " << k << " periods " << periods;
    for (int j = 1; j < 10000; ++j) {
      const long double t = a.t + 1.0L / nu + (tr - 3.0L / nu - a.t - 1.0L / nu) * j / 10000;
      ASSERT_GT(h_exact(a, b, g, t), 0) << "case " << k;
    }
  }
}

}    // namespace

TEST(Base, SawtoothContactAfterLongFlightsAgainstFineSteps)
{
  int periods = 0;
  check_long_flights(Waveform::Sawtooth, 41, 60, &periods);
  EXPECT_GT(periods, 60 * 50);
}

TEST(Base, SineContactAfterLongFlightsAgainstFineSteps)
{
  int periods = 0;
  check_long_flights(Waveform::Sine, 42, 60, &periods);
  EXPECT_GT(periods, 60 * 50);
}

TEST(Base, SawtoothContactAfterVeryLongFlights)
{
  check_very_long_flights(Waveform::Sawtooth, 43, 40);
}

TEST(Base, SineContactAfterVeryLongFlights) { check_very_long_flights(Waveform::Sine, 44, 40); }

// The search's work does not grow with the flight: predictions after flights of 1e1 and 1e7
// periods cost the same within a factor of 3
TEST(Base, SearchWorkIndependentOfTheFlight)
{
  for (const Waveform w : {Waveform::Sawtooth, Waveform::Sine}) {
    const BaseMotion b = base_of(w, 0.348, 1.13, 0.0);
    double cost[2];
    for (int j = 0; j < 2; ++j) {
      const double periods = j == 0 ? 10.0 : 1e7, vz = 2.0, g = 2.0 * vz * 1.13 / periods;
      double sum = 0, vb;
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < 2000; ++k) {
        const double t = 0.001 * k;
        const Particle a = make_particle(0, 0, b.z(t) + 0.5 + 1e-9, 0, 0, b.peak_speed() + vz, t);
        sum += predict_base(a, b, g, &vb);
      }
      cost[j] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      EXPECT_GT(sum, 0.0);
    }
    EXPECT_LT(cost[1], 3.0 * cost[0] + 2e-3) << (w == Waveform::Sine ? "sine" : "sawtooth")
                                             << ": " << cost[0] << " s, " << cost[1] << " s";
  }
}

// Any state above the base, any base and gravity a valid scene can have (g 1e-8 ... 1e2, nu
// 1e-3 ... 1e3, A 0 ... 1e3, speeds up to 1e4 sqrt(g d)): the search ends (no exception), at a
// finite time after t_a where the particle is at the base (h = 0 to the round-off of its terms
// and of the time)
TEST(Base, SearchEndsForAnyValidState)
{
  std::mt19937_64 rng(45);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int n = 0;
  for (int k = 0; k < 200000; ++k) {
    const Waveform w = k % 2 ? Waveform::Sine : Waveform::Sawtooth;
    const double g = std::pow(10.0, -8.0 + 10.0 * U(rng));
    const double nu = std::pow(10.0, -3.0 + 6.0 * U(rng));
    const double A = U(rng) < 0.1 ? 0.0 : std::pow(10.0, -4.0 + 7.0 * U(rng));
    const BaseMotion b = base_of(w, A, nu, U(rng));
    if (b.peak_speed() > 1e4 * std::sqrt(g)) continue;
    const double t0 = std::pow(10.0, 4.0 * U(rng)) / nu * U(rng);
    const double vs = std::sqrt(g) * std::pow(10.0, -6.0 + 8.0 * U(rng));    // a speed scale
    const double zb = b.z(t0);
    const double z = U(rng) < 0.3 ? zb + 0.5 : zb + 0.5 + (2.0 * A + 1e-3) * U(rng) * 2.0;
    const double vz = U(rng) < 0.5 ? b.v(t0) + vs : (U(rng) - 0.5) * 4.0 * vs;
    const Particle a = make_particle(0, 0, z, 0, 0, vz, t0);
    double vb = 0;
    double tp = 0;
    ASSERT_NO_THROW(tp = predict_base(a, b, g, &vb))
        << "case " << k << " g " << g << " nu " << nu << " A " << A << " t0 " << t0 << " z " << z
        << " vz " << vz;
    ASSERT_TRUE(std::isfinite(tp)) << "case " << k;
    ASSERT_GE(tp, t0) << "case " << k;
    const double d = tp - t0;
    const double h = double(h_exact(a, b, g, tp));
    const double scale = std::fabs(z) + std::fabs(vz * d) + 0.5 * g * d * d + A + 1.0;
    // (and the time's round-off: the relative speed times 4 ulp of tp)
    const double tol =
        1e-9 * scale + 1e-15 * std::fabs(tp) * (std::fabs(vz) + g * d + b.peak_speed());
    EXPECT_LT(std::fabs(h), tol) << "case " << k << " g " << g << " nu " << nu << " A " << A
                                 << " t0 " << t0 << " z " << z << " vz " << vz << " tp " << tp;
    ++n;
  }
  EXPECT_GT(n, 100000);
}
