// Each predictor against brute-force fine-step integration of the exact trajectories.
#include "test_util.h"

#include <cmath>
#include <gtest/gtest.h>
#include <random>

using namespace granvib;
using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {

// first time in [t0, t0 + tmax] at which f <= 0 on a grid of step h (kInf if none)
template <class F> double brute_first(F f, double t0, double tmax, double h)
{
  if (f(t0) <= 0) return t0;
  for (double t = t0 + h; t <= t0 + tmax; t += h)
    if (f(t) <= 0) return t;
  return kInf;
}

double zpos(const Particle &p, double t) { return p.z + p.vz * (t - p.t) - 0.5 * (t - p.t) * (t - p.t); }

}    // namespace

TEST(Predictors, PairAgainstFineSteps)
{
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Scene s = quiet_scene(6.0);
  s.amplitude = 0.0;
  int hits = 0, misses = 0;
  for (int k = 0; k < 600; ++k) {
    // two particles a few diameters apart, different reference times (lazy states)
    Particle a = make_particle(U(rng), U(rng), 4 + U(rng), U(rng), U(rng), U(rng), 0.0);
    Particle b = make_particle(a.x + 1.6 * U(rng), a.y + 1.6 * U(rng), a.z + 1.6 * U(rng),
                               U(rng), U(rng), U(rng), 0.0);
    const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
    if (dx * dx + dy * dy + dz * dz < 1.05) continue;
    // move b's reference time back (same trajectory)
    const double back = 0.3 * (U(rng) + 1);
    b.x -= b.vx * back, b.y -= b.vy * back;
    b.vz += back;
    b.z -= b.vz * back - 0.5 * back * back;
    b.t = -back;
    Engine e(s, {a, b});
    const double tp = e.predict_pair(0, 1);
    EXPECT_EQ(tp, e.predict_pair(1, 0));    // canonical: symmetric bit for bit
    auto dist2m1 = [&](double t) {
      const Particle pa = e.state_at(0, t), pb = e.state_at(1, t);
      const double x = pa.x - pb.x, y = pa.y - pb.y, z = pa.z - pb.z;
      return x * x + y * y + z * z - 1.0;
    };
    const double h = 2e-5;
    const double tb = brute_first(dist2m1, 0.0, 3.0, h);
    if (tb == kInf) {
      ++misses;
      EXPECT_TRUE(tp > 3.0 || std::fabs(dist2m1(tp)) < 1e-9) << k;
      continue;
    }
    ++hits;
    EXPECT_LE(tp, tb + 1e-12) << k;
    EXPECT_GE(tp, tb - h - 1e-12) << k;
    EXPECT_NEAR(dist2m1(tp), 0.0, 1e-10);
  }
  EXPECT_GT(hits, 40);
  EXPECT_GT(misses, 40);
}

TEST(Predictors, WallAgainstFineSteps)
{
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Scene s = quiet_scene(3.5);
  s.amplitude = 0.0;
  const double rw = s.radius - 0.5;
  for (int k = 0; k < 200; ++k) {
    const double r = rw * std::sqrt(0.5 * (U(rng) + 1)) * 0.999, th = 3.14159 * U(rng);
    Particle a = make_particle(r * std::cos(th), r * std::sin(th), 5, U(rng), U(rng), 0, 0.25);
    if (std::hypot(a.vx, a.vy) < 0.35) continue;
    Engine e(s, {a});
    const double tp = e.predict_wall(0);
    auto f = [&](double t) {
      const Particle p = e.state_at(0, t);
      return rw * rw - (p.x * p.x + p.y * p.y);
    };
    const double h = 1e-5;
    const double tb = brute_first(f, 0.25, 20.0, h);
    ASSERT_NE(tb, kInf);
    EXPECT_LE(tp, tb + 1e-12);
    EXPECT_GE(tp, tb - h - 1e-12);
    EXPECT_NEAR(f(tp), 0.0, 1e-10);
  }
}

namespace {
struct BaseStats {
  int rising = 0, descending = 0;
};

void check_base(const std::string &waveform, double A, double nu, uint64_t seed, BaseStats *st)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Scene s = quiet_scene(3.0);
  s.waveform = waveform;
  s.amplitude = A;
  s.frequency = nu;
  BaseMotion bm;
  bm.waveform = waveform == "sine" ? Waveform::Sine : Waveform::Sawtooth;
  bm.amplitude = A;
  bm.frequency = nu;
  for (int k = 0; k < 300; ++k) {
    const double t0 = 3.0 * U(rng);
    const double z = bm.z(t0) + 0.5 + 1e-3 + 2.0 * U(rng);
    const double vz = 3.0 * (U(rng) - 0.5);
    Particle a = make_particle(0, 0, z, 0, 0, vz, t0);
    Engine e(s, {a});
    double vb = 0;
    const double tp = e.predict_base(0, &vb);
    auto f = [&](double t) { return zpos(a, t) - 0.5 - bm.z(t); };
    const double h = 1e-5;
    const double tb = brute_first(f, t0, 10.0, h);
    ASSERT_NE(tb, kInf);
    EXPECT_LE(tp, tb + 1e-12) << waveform << " " << k;
    EXPECT_GE(tp, tb - h - 1e-12) << waveform << " " << k;
    EXPECT_NEAR(f(tp), 0.0, 1e-9) << waveform << " " << k;
    // approaching at contact, in the base frame
    EXPECT_LT(a.vz - (tp - t0) - vb, 1e-9);
    if (waveform == "sawtooth") {
      EXPECT_EQ(std::fabs(vb), 4 * A * nu);
    }
    (vb > 0 ? st->rising : st->descending)++;
  }
}
}    // namespace

TEST(Predictors, BaseSawtoothAgainstFineSteps)
{
  BaseStats st;
  check_base("sawtooth", 0.348, 1.13, 21, &st);
  check_base("sawtooth", 0.1, 0.5, 22, &st);    // slow base: many hits while descending
  EXPECT_GT(st.rising, 30);
  EXPECT_GT(st.descending, 30);
}

TEST(Predictors, BaseSawtoothContactAtReversal)
{
  // base A = 0.1, nu = 0.5: bottom reversal at t_r = 0.75 / nu = 1.5 (z_b = -A); a particle
  // released at rest reaches z_b + 1/2 exactly at t_r
  Scene s = quiet_scene(3.0);
  s.amplitude = 0.1;
  s.frequency = 0.5;
  const double tr = 1.5;
  Particle a = make_particle(0, 0, -0.1 + 0.5 + 0.5 * tr * tr, 0, 0, 0, 0.0);
  Engine e(s, {a});
  double vb = 0;
  const double tp = e.predict_base(0, &vb);
  EXPECT_NEAR(tp, tr, 1e-12);
  // top reversal at 0.25/nu = 0.5 (z_b = +A): released so that it arrives there exactly then
  Particle b = make_particle(0, 0, 0.1 + 0.5 + 0.5 * 0.25, 0, 0, 0, 0.0);
  Engine e2(s, {b});
  const double tq = e2.predict_base(0, &vb);
  EXPECT_NEAR(tq, 0.5, 1e-12);
}

TEST(Predictors, BaseSineAgainstFineSteps)
{
  BaseStats st;
  check_base("sine", 0.348, 1.13, 31, &st);
  check_base("sine", 0.2, 0.4, 32, &st);
  EXPECT_GT(st.rising, 30);
  EXPECT_GT(st.descending, 30);
}
