// Riding on a sine base (tools/edmd/slide.h): the ride's end and the level crossings of the sine
// against sampled base positions, a rider's cell crossings, the pair predictor with sine riders
// against a brute-force search, the base search from a contact against fine-step integration,
// the shortcut against the bounces followed to the search's resolution, and the fast scheduler
// against the brute-force reference and a checkpoint resume with particles riding.
#include "test_util.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <gtest/gtest.h>
#include <random>
#include <vector>

using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {

constexpr double kTwoPi = 2.0 * granvib::kPi;

granvib::BaseMotion sine_base(double A, double nu, double phase = 0.0)
{
  granvib::BaseMotion b;
  b.waveform = granvib::Waveform::Sine;
  b.amplitude = A;
  b.frequency = nu;
  b.phase = phase;
  return b;
}

// A slow sine base of Gamma = A omega^2 / g (nu = 0.2: periods of 5 time units), c_b = 0.3:
// bounces converge where the base frame's gravity is high, rides end where a_b = -g
Scene slow_sine_scene(double radius, double window, double gamma)
{
  Scene s = quiet_scene(radius);
  s.waveform = "sine";
  s.frequency = 0.2;
  s.amplitude = gamma / std::pow(kTwoPi * 0.2, 2);
  s.base_restitution = 0.3;
  s.equilibrate = 0.0;
  s.average = window;
  s.blocks = 1;
  s.tc = 0.0;
  s.zmax = 12;
  return s;
}

}    // namespace

// sine_level_time: the first crossing of the level in the direction asked, from any time
// before it the same bits; none missed on a fine sampling of the base
TEST(RideSine, LevelCrossingsAgainstSampling)
{
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const auto b = sine_base(0.1 + 2.0 * U(rng), 0.1 + 10.0 * U(rng), U(rng));
    const double t = 50.0 * U(rng), y = 2.0 * U(rng) - 1.0;
    const bool rising = U(rng) < 0.5;
    const double te = sine_level_time(b, t, y, rising);
    ASSERT_GE(te, t);
    ASSERT_LT(te - t, 1.0 / b.frequency * (1.0 + 1e-12));
    const double s = std::sin(kTwoPi * b.phase_at(te)), c = std::cos(kTwoPi * b.phase_at(te));
    ASSERT_NEAR(s, y, 1e-9 * (1.0 + 1.0 / std::max(std::fabs(c), 1e-3))) << k;
    if (std::fabs(c) > 1e-6) {
      ASSERT_EQ(c > 0.0, rising) << k;
    }
    // the same crossing from a time between
    ASSERT_EQ(sine_level_time(b, t + (te - t) * U(rng), y, rising), te) << k;
    // no crossing in the direction asked in between (sampled: a sign change of sin - y)
    double prev = std::sin(kTwoPi * b.phase_at(t)) - y;
    for (int j = 1; j < 200; ++j) {
      const double sj = std::sin(kTwoPi * b.phase_at(t + (te - t) * j / 200.0)) - y;
      if (std::fabs(sj) > 1e-9 && std::fabs(prev) > 1e-9 && (sj > 0.0) != (prev > 0.0)) {
        ASSERT_NE(sj > 0.0, rising) << "an earlier crossing, case " << k;
      }
      prev = sj;
    }
  }
  EXPECT_EQ(sine_level_time(sine_base(1.0, 1.0), 0.0, 1.5, true), kInf);
}

// ride_end on a sine base: where the base's acceleration -omega^2 A sin falls below -g, rising;
// the base's velocity there (> 0: the particle flies off); never when A omega^2 <= g
TEST(RideSine, RideEndIsWhereTheBaseAccelerationFallsBelowMinusG)
{
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const double nu = 0.1 + 5.0 * U(rng), w = kTwoPi * nu, g = 1.0;
    const double A = (1.05 + 20.0 * U(rng)) * g / (w * w);    // Gamma in (1.05, 21)
    const auto b = sine_base(A, nu, U(rng));
    Particle q = make_particle(0, 0, 0, 0, 0, 0, 30.0 * U(rng));
    q.count |= kRideBit;
    if (base_frame_g(b, g, q.t) <= 0.0) continue;    // (no ride starts there)
    double vb = 0.0;
    const double te = ride_end(q, b, g, &vb);
    ASSERT_GE(te, q.t);
    ASSERT_NEAR(-w * w * (b.z(te) - b.z0), -g, 1e-9 * w * w * A);
    ASSERT_GT(vb, 0.0);
    ASSERT_EQ(vb, b.v(te));
    // the contact force m (g + a_b) stays >= 0 up to it
    for (int j = 0; j < 100; ++j)
      ASSERT_GE(base_frame_g(b, g, q.t + (te - q.t) * j / 100.0), -1e-9 * w * w * A) << k;
  }
  Particle q = make_particle(0, 0, 0, 0, 0, 0, 3.0);
  q.count |= kRideBit;
  double vb = 1.0;
  EXPECT_EQ(ride_end(q, sine_base(0.9 / std::pow(kTwoPi, 2), 1.0), 1.0, &vb), kInf);
}

// A rider's z cell crossings: at each predicted crossing the rider is at the face it names,
// between crossings its sampled z stays in the layer the engine holds
TEST(RideSine, CellCrossingsOfARider)
{
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    Scene s = quiet_scene(4.0);
    s.waveform = "sine";
    s.amplitude = 0.3 + 3.0 * U(rng);
    s.frequency = 0.2 + 2.0 * U(rng);
    CellGrid grid;
    grid.setup(s);
    grid.nz = 50;
    const Fall f(1.0, sine_base(s.amplitude, s.frequency));
    double now = 10.0 * U(rng);
    Particle q = make_particle(0.3, 0.2, 0, 0.05, -0.02, 0, now);
    q.count |= kRideBit;
    ride_z(f.base, now, &q.z, &q.vz);
    grid.coords_of(q.x, q.y, q.z, &q.ix, &q.iy, &q.iz);
    for (int step = 0; step < 20; ++step) {
      int face = -1;
      const double tc = predict_cell_curved(q, now, grid, f, &face);
      ASSERT_GE(face, 0) << k;
      ASSERT_GE(tc, now);
      for (int j = 1; j < 20; ++j) {
        const Motion m = motion_of(q, now + (tc - now) * j / 20.0, f);
        int ix, iy, iz;
        grid.coords_of(m.x, m.y, m.z, &ix, &iy, &iz);
        ASSERT_EQ(iz, q.iz) << k << " " << step;
        ASSERT_EQ(ix, q.ix) << k << " " << step;
        ASSERT_EQ(iy, q.iy) << k << " " << step;
      }
      const Motion m = motion_of(q, tc, f);
      if (face >= 4) {
        const double plane = grid.z0 + (q.iz + (face == 5 ? 1 : 0)) * grid.cz;
        ASSERT_NEAR(m.z, plane, 1e-9) << k << " " << step;
        q.iz += face == 5 ? 1 : -1;
      } else {
        q.ix += face == 0 ? -1 : face == 1 ? 1 : 0;
        q.iy += face == 2 ? -1 : face == 3 ? 1 : 0;
      }
      now = tc;
    }
  }
}

namespace {
// Random pairs with a sine rider: a rides (free or sliding horizontally), b flies freely, rides
// too (the same z), or slides and falls; closed-form positions against predict_pair_slide
void check_random_rider_pairs(int n, uint64_t seed)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  BruteCounts cnt;
  for (int k = 0; k < n; ++k) {
    const double nu = 0.2 + 3.0 * U(rng), w = kTwoPi * nu;
    const double A = (0.5 + 6.0 * U(rng)) / (w * w), g = 1.0;
    const auto base = sine_base(A, nu, U(rng));
    const Fall f(g, base);
    const double rw = 2.0 + 10.0 * U(rng), t0 = 5.0 * U(rng);
    const bool a_slides = U(rng) < 0.3;
    const int bkind = int(3.0 * U(rng));    // 0 free, 1 rider, 2 sliding and falling
    // a
    const double pha = kTwoPi * U(rng), sa = 4.0 * (U(rng) - 0.5);
    double xa, ya, vxa, vya;
    if (a_slides) {
      xa = rw * std::cos(pha), ya = rw * std::sin(pha);
      vxa = -sa * std::sin(pha), vya = sa * std::cos(pha);
    } else {
      const double r = rw * std::sqrt(U(rng));
      xa = r * std::cos(pha), ya = r * std::sin(pha);
      vxa = 3.0 * (U(rng) - 0.5), vya = 3.0 * (U(rng) - 0.5);
    }
    double za, vza;
    ride_z(base, t0, &za, &vza);
    Particle a = make_particle(xa, ya, za, vxa, vya, vza, t0);
    a.count |= kRideBit | (a_slides ? kSlideBit : 0u);
    // b
    Particle b;
    if (bkind == 2) {
      const double phb = pha + (3.0 / rw) * (U(rng) - 0.5), sb = 4.0 * (U(rng) - 0.5);
      b = make_particle(rw * std::cos(phb), rw * std::sin(phb), za + 0.5 + 2.0 * U(rng),
                        -sb * std::sin(phb), sb * std::cos(phb), 3.0 * (U(rng) - 0.5), t0);
      b.count |= kSlideBit;
    } else {
      const double ph = pha + (3.0 / rw) * (U(rng) - 0.5), r = rw * std::sqrt(U(rng));
      b = make_particle(r * std::cos(ph), r * std::sin(ph), za + 2.5 * U(rng),
                        3.0 * (U(rng) - 0.5), 3.0 * (U(rng) - 0.5), 3.0 * (U(rng) - 0.5), t0);
      if (bkind == 1) {
        ride_z(base, t0, &b.z, &b.vz);
        b.count |= kRideBit;
      }
    }
    // closed forms (the rotation of a slider written as an angle, the base's z as a sine)
    const auto pos = [&](const Particle &q, double t, double r[3]) {
      const double d = t - t0;
      if (sliding(q)) {
        const double R = std::hypot(q.x, q.y), om = (q.x * q.vy - q.y * q.vx) / (R * R);
        const double ph = std::atan2(q.y, q.x) + om * d;
        r[0] = R * std::cos(ph), r[1] = R * std::sin(ph);
      } else {
        r[0] = q.x + q.vx * d, r[1] = q.y + q.vy * d;
      }
      r[2] = riding(q) ? 0.5 + A * std::sin(kTwoPi * (nu * t + base.phase))
                       : q.z + q.vz * d - 0.5 * g * d * d;
    };
    const auto gap = [&](double s) {
      double ra[3], rb[3];
      pos(a, t0 + s, ra);
      pos(b, t0 + s, rb);
      return std::sqrt((rb[0] - ra[0]) * (rb[0] - ra[0]) + (rb[1] - ra[1]) * (rb[1] - ra[1]) +
                       (rb[2] - ra[2]) * (rb[2] - ra[2])) -
             1.0;
    };
    if (gap(0.0) <= 1e-6) {
      --k;
      continue;
    }
    const double tmax = 1.0;
    const double V = std::hypot(vxa, vya) + std::hypot(b.vx, b.vy) + std::fabs(b.vz) +
                     kTwoPi * nu * A + 2.0 * (g + w * w * A) * tmax;
    bool graze = false;
    const double tb = brute_first_contact(gap, V, tmax, &graze);
    const double tp = predict_pair_slide(a, b, f, t0 + tmax, nullptr);
    const double tq = predict_pair_slide(b, a, f, t0 + tmax, nullptr);
    ASSERT_NO_FATAL_FAILURE(judge_against_brute(tp - t0, tq - t0, tb, graze, tmax, k, &cnt));
  }
  EXPECT_GT(cnt.found, n / 20);
  EXPECT_GT(cnt.none, n / 10);
  EXPECT_LT(cnt.grazes, n / 100 + 5);
}
}    // namespace

// 2e4 configurations in the unit tier; the validation tier runs 1e5 (GRANVIB_SLIDE_CASES)
TEST(RideSine, PairPredictionsAgainstBruteForce)
{
  const char *env = std::getenv("GRANVIB_SLIDE_CASES");
  check_random_rider_pairs(env ? std::atoi(env) : 20000, 2025);
}

// The sine base search from a contact: a particle just bounced off the base at a small relative
// speed u (down to the search's resolution) comes back where fine-step integration of
// h = z - 1/2 - z_b says, wherever the base frame's gravity g + a_b is positive
TEST(RideSine, BaseSearchFromAContact)
{
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int n = 0;
  for (int k = 0; k < 3000; ++k) {
    const double nu = 0.2 + 3.0 * U(rng), w = kTwoPi * nu, g = 1.0;
    const double A = (1.2 + 5.0 * U(rng)) / (w * w);
    const auto base = sine_base(A, nu, U(rng));
    const double t0 = 20.0 * U(rng);
    if (base_frame_g(base, g, t0) <= 0.05) continue;
    const double u = std::pow(10.0, -6.0 + 5.0 * U(rng));
    double z, vz;
    ride_z(base, t0, &z, &vz);
    const Particle a = make_particle(0, 0, z, 0, 0, vz + u, t0);
    double vb = 0.0;
    const double tp = predict_base(a, base, g, &vb);
    // h in long double from the same start
    const auto h = [&](long double d) {
      const long double th = kTwoPi * (static_cast<long double>(nu) * (t0 + d) + base.phase);
      return static_cast<long double>(z) + (vz + u) * d - 0.5L * g * d * d - 0.5L -
             static_cast<long double>(A) * std::sin(th);
    };
    // the flight ends before 4 u / g_e while g + a_b stays positive
    const double span = 8.0 * u / base_frame_g(base, g, t0);
    long double lo = 0, hi = 0;
    const int steps = 4000;
    for (int j = 1; j <= steps; ++j) {
      const long double d = span * j / steps;
      if (h(d) <= 0 && j > 1) {
        hi = d;
        lo = span * (j - 1) / steps;
        break;
      }
    }
    if (hi == 0) continue;    // the frame's gravity changed too much over the flight
    for (int it = 0; it < 100; ++it) {
      const long double m = 0.5L * (lo + hi);
      (h(m) > 0 ? lo : hi) = m;
    }
    ++n;
    // (the round-off of h, a few sine_height_resolution / 64, moves the root by that over u)
    const double tol = 1e-7 * double(lo) + sine_height_resolution(base, t0) / 16.0 / u;
    ASSERT_NEAR(tp - t0, double(lo), tol) << "case " << k << " u " << u;
    ASSERT_EQ(vb, base.v(tp));
  }
  EXPECT_GT(n, 1000);
}

namespace {
Engine dropped_on_sine(double ride_u, double window)
{
  Scene s = slow_sine_scene(5.0, window, 1.5);
  Engine e(s, {make_particle(0.5, -0.3, 4.0, 0.2, 0.1, 0.0)});
  e.ride_u = ride_u;
  return e;
}
}    // namespace

// The shortcut (riding from a relative rebound of 1e-4 sqrt(g_e)) against the bounces followed
// to the search's resolution (the default): the same state once both ride, the same ride ends
// (where a_b = -g, a closed form), and the same ledger to 1e-12; the ledger closes at round-off
// with the base's work on the rider booked (m g dz_b + m d(v_b^2)/2), and the base carries the
// particle's weight on average over whole periods
TEST(RideSine, RidingMatchesTheBounces)
{
  Engine full = dropped_on_sine(kRideU, 40.0), cut = dropped_on_sine(1e-4, 40.0);
  double t_both = -1.0;
  for (double t = 0.05; t < 40.0; t += 0.05) {
    ASSERT_FALSE(full.run_until(t));
    ASSERT_FALSE(cut.run_until(t));
    if (full.riding_now() == 1 && cut.riding_now() == 1) {
      t_both = t;
      break;
    }
  }
  ASSERT_GT(t_both, 0.0) << "never both riding";
  const Particle a = full.state_at(0, t_both), b = cut.state_at(0, t_both);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.vz, b.vz);
  EXPECT_NEAR(a.x, b.x, 1e-13);
  EXPECT_GE(full.ledger().n_base, cut.ledger().n_base + 3);    // ln(1e-4 / 8e-7) / ln(1 / 0.3)
  ASSERT_TRUE(full.run_until(kInf));
  ASSERT_TRUE(cut.run_until(kInf));
  EXPECT_GE(full.ledger().n_base, cut.ledger().n_base + 20);    // at every ride start
  const Results ra = full.results(), rb = cut.results();
  EXPECT_GE(ra.n_ride, 7u);    // one per period
  EXPECT_EQ(ra.n_ride, rb.n_ride);
  EXPECT_NEAR(ra.P_b, rb.P_b, 1e-12 * std::fabs(ra.P_b) + 1e-12);
  EXPECT_NEAR(ra.base_force_mean, rb.base_force_mean, 1e-10);
  for (const Results *r : {&ra, &rb}) {
    EXPECT_LT(std::fabs(r->par_residual), 1e-13);
    EXPECT_LT(std::fabs(r->perp_residual), 1e-13);
  }
  EXPECT_NEAR(ra.base_force_mean, 1.0, 0.05);
}

// Without riding the same drop collapses on the base (the bounces on a sine base converge in
// finite time): the detector's message, not a hang
TEST(RideSine, WithoutRidingTheBouncesCollapse)
{
  Engine e = dropped_on_sine(0.0, 40.0);
  std::string what;
  try {
    e.run_until(kInf);
  } catch (const CollapseError &x) {
    what = x.what();
  }
  EXPECT_NE(what.find("inelastic collapse"), std::string::npos) << what;
}

// The fast scheduler against the brute-force reference with particles riding a sine base
// (rides, their ends, the pair collisions that end them)
TEST(RideSine, FastMatchesBruteForceReference)
{
  Scene s = slow_sine_scene(4.0, 1.0, 2.0);
  s.particles = 30;
  s.seed = 4;
  s.equilibrate = 1e9;
  s.zmax = 5;
  s.wall_restitution = 0.5;
  s.temperature = 0.2;
  Engine fast(s);
  const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
  int rode = 0;
  test::expect_matches_reference(fast, s, init, 2000,
                                 [&] { rode = std::max(rode, fast.riding_now()); });
  EXPECT_GT(rode, 5);
  EXPECT_GT(fast.sched_stats().ride_ends, 50u);
  // (a curved search stopped at its cap is re-predicted from where it stopped, which the
  // reference does not do: this bed has none)
  EXPECT_EQ(fast.sched_stats().search_stops, 0u);
}

// A checkpoint taken while particles ride a sine base resumes bit for bit (the riders' base
// work up to the window's end included); the ledger closes at round-off
TEST(RideSine, ResumeWithRidersIsBitForBit)
{
  const auto make = [] {
    Scene s = slow_sine_scene(5.0, 40.0, 1.5);
    return Engine(s, {make_particle(0.5, -0.3, 4.0, 0.2, 0.1, 0.0),
                      make_particle(-2.0, 1.0, 5.0, -0.1, 0.3, 0.5),
                      make_particle(1.5, 2.0, 3.5, 0.0, -0.2, -1.0)});
  };
  Engine full = make();
  ASSERT_TRUE(full.run_until(kInf));
  const Results R = full.results();
  EXPECT_GT(R.n_ride, 8u);
  EXPECT_LT(std::fabs(R.par_residual), 1e-13);
  EXPECT_LT(std::fabs(R.perp_residual), 1e-13);
  expect_resume_bit_for_bit(make, full, {2.0, 21.0},
                            [](const Engine &e) { return e.riding_now(); },
                            [](const Results &Q, const Results &F) {
                              EXPECT_EQ(Q.n_base, F.n_base);
                              EXPECT_EQ(Q.n_ride, F.n_ride);
                              EXPECT_EQ(Q.P_b, F.P_b);
                              EXPECT_EQ(Q.base_force_mean, F.base_force_mean);
                              EXPECT_EQ(Q.delta_Phi, F.delta_Phi);
                            });
}
