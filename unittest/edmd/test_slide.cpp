// Sliding on the wall (tools/edmd/slide.h): the pair predictor of sliding particles against a
// brute-force search on random helix-parabola and helix-helix configurations, the cell crossings
// on the circle against sampled positions, the shortcut of a chord sequence against the sequence
// followed to round-off, and the fast scheduler against the brute-force reference and a
// checkpoint resume with particles sliding.
#include "test_util.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <gtest/gtest.h>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {

// A configuration in closed form, independent of the engine's rotation arithmetic: a slides on
// the circle of radius rw (azimuth phi + w t), b slides too or flies freely; both fall with g.
struct Config {
  double rw, g;
  double phia, wa, za, vza;
  bool b_slides;
  double phib, wb;           // b sliding
  double xb, yb, vxb, vyb;   // b free
  double zb, vzb;
};

void positions(const Config &c, double t, double ra[3], double rb[3])
{
  ra[0] = c.rw * std::cos(c.phia + c.wa * t);
  ra[1] = c.rw * std::sin(c.phia + c.wa * t);
  ra[2] = c.za + c.vza * t - 0.5 * c.g * t * t;
  if (c.b_slides) {
    rb[0] = c.rw * std::cos(c.phib + c.wb * t);
    rb[1] = c.rw * std::sin(c.phib + c.wb * t);
  } else {
    rb[0] = c.xb + c.vxb * t;
    rb[1] = c.yb + c.vyb * t;
  }
  rb[2] = c.zb + c.vzb * t - 0.5 * c.g * t * t;
}
double gap(const Config &c, double t)    // |r_b - r_a| - 1
{
  double ra[3], rb[3];
  positions(c, t, ra, rb);
  return std::sqrt((rb[0] - ra[0]) * (rb[0] - ra[0]) + (rb[1] - ra[1]) * (rb[1] - ra[1]) +
                   (rb[2] - ra[2]) * (rb[2] - ra[2])) -
         1.0;
}

Particle slide_particle(double rw, double phi, double w, double z, double vz)
{
  return make_particle(rw * std::cos(phi), rw * std::sin(phi), z, -w * rw * std::sin(phi),
                       w * rw * std::cos(phi), vz);
}

void check_random_pairs(int n, uint64_t seed)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  BruteCounts cnt;
  for (int k = 0; k < n; ++k) {
    Config c{};
    c.rw = 2.0 + 18.0 * U(rng);
    c.g = U(rng) < 0.2 ? 0.0 : 1.0;
    c.b_slides = U(rng) < 0.5;
    const double sa = 6.0 * (U(rng) - 0.5);    // tangential speeds up to 3
    c.phia = 6.283 * U(rng);
    c.wa = sa / c.rw;
    c.za = 10.0 * U(rng);
    c.vza = 6.0 * (U(rng) - 0.5);
    c.zb = c.za + 3.0 * (U(rng) - 0.5);
    c.vzb = 6.0 * (U(rng) - 0.5);
    if (c.b_slides) {
      c.phib = c.phia + (3.0 / c.rw) * (U(rng) - 0.5);
      c.wb = 6.0 * (U(rng) - 0.5) / c.rw;
    } else {
      const double r = c.rw * (1.0 - 2.0 * U(rng) / c.rw), ph = c.phia + (3.0 / c.rw) * (U(rng) - 0.5);
      c.xb = r * std::cos(ph), c.yb = r * std::sin(ph);
      c.vxb = 6.0 * (U(rng) - 0.5), c.vyb = 6.0 * (U(rng) - 0.5);
    }
    if (gap(c, 0.0) <= 1e-6) {
      --k;
      continue;
    }
    const Particle a = slide_particle(c.rw, c.phia, c.wa, c.za, c.vza);
    Particle b = c.b_slides ? slide_particle(c.rw, c.phib, c.wb, c.zb, c.vzb)
                            : make_particle(c.xb, c.yb, c.zb, c.vxb, c.vyb, c.vzb);
    Particle as = a;
    as.count |= kSlideBit;
    if (c.b_slides) b.count |= kSlideBit;
    const double tmax = 1.0;
    const double V = std::fabs(c.vzb - c.vza) + std::fabs(sa) +
                     (c.b_slides ? std::fabs(c.wb) * c.rw : std::hypot(c.vxb, c.vyb));
    bool graze = false;
    const double tb = brute_first_contact([&](double t) { return gap(c, t); }, V, tmax, &graze);
    const double tp = predict_pair_slide(as, b, Fall(c.g), tmax, nullptr);
    const double tq = predict_pair_slide(b, as, Fall(c.g), tmax, nullptr);
    ASSERT_NO_FATAL_FAILURE(judge_against_brute(tp, tq, tb, graze, tmax, k, &cnt));
  }
  EXPECT_GT(cnt.found, n / 10);
  EXPECT_GT(cnt.none, n / 10);
  EXPECT_LT(cnt.grazes, n / 100 + 5);
}

}    // namespace

// 2e4 configurations in the unit tier; the validation tier runs 1e5 (GRANVIB_SLIDE_CASES)
TEST(Slide, PairPredictionsAgainstBruteForce)
{
  const char *env = std::getenv("GRANVIB_SLIDE_CASES");
  check_random_pairs(env ? std::atoi(env) : 20000, 2024);
}

// A sliding particle's cell crossings: at each predicted crossing it is at the face, and between
// crossings its sampled positions stay in the cell the engine holds
TEST(Slide, CellCrossingsOnTheCircle)
{
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    Scene s = quiet_scene(3.0 + 12.0 * U(rng));
    CellGrid grid;
    grid.setup(s);
    const double rw = s.radius - 0.5, w = (U(rng) < 0.5 ? -1.0 : 1.0) * (0.2 + 3.0 * U(rng)) / rw;
    Particle q = slide_particle(rw, 6.283 * U(rng), w, 1.0, 0.0);
    q.count |= kSlideBit;
    grid.coords_of(q.x, q.y, q.z, &q.ix, &q.iy, &q.iz);
    double now = 0.0;
    for (int step = 0; step < 40; ++step) {
      int face = -1;
      const double tc = slide_cell_crossing(q, now, grid, &face);
      ASSERT_GE(face, 0);
      ASSERT_GT(tc, now - 1e-12);
      // sampled positions before the crossing are in the cell
      for (int j = 1; j < 20; ++j) {
        const Motion m = slide_motion_at(q, now + (tc - now) * j / 20.0, Fall(1.0));
        int ix, iy, iz;
        grid.coords_of(m.x, m.y, 1.0, &ix, &iy, &iz);
        ASSERT_EQ(ix, q.ix) << k << " " << step;
        ASSERT_EQ(iy, q.iy) << k << " " << step;
      }
      // at the crossing the particle is on the face it names
      const Motion m = slide_motion_at(q, tc, Fall(1.0));
      const double plane = face == 0 ? grid.x0 + q.ix * grid.cx
                           : face == 1 ? grid.x0 + (q.ix + 1) * grid.cx
                           : face == 2 ? grid.y0 + q.iy * grid.cy
                                       : grid.y0 + (q.iy + 1) * grid.cy;
      ASSERT_NEAR(face < 2 ? m.x : m.y, plane, 1e-9);
      q.ix += face == 0 ? -1 : face == 1 ? 1 : 0;
      q.iy += face == 2 ? -1 : face == 3 ? 1 : 0;
      now = tc;
    }
  }
}

namespace {
// one particle grazing the wall of a cylinder (R = 5) with c_w = 0.68, high above the base
Engine grazing(double slide_alpha)
{
  Scene s = quiet_scene(5.0);
  s.equilibrate = 0.0;
  s.average = 20.0;
  s.blocks = 2;
  s.tc = 0.0;
  s.zmax = 500;
  const double rw = 4.5, th = 0.3, vt = 2.0, vn = 0.1;    // at (rw cos th, rw sin th)
  Particle p = make_particle(rw * std::cos(th), rw * std::sin(th), 400.0,
                             -vt * std::sin(th) + vn * std::cos(th),
                             vt * std::cos(th) + vn * std::sin(th), 0.0);
  Engine e(s, {p});
  e.slide_alpha = slide_alpha;
  return e;
}
}    // namespace

// The shortcut (sliding from an angle of 1e-6) against the chord sequence followed to round-off
// (the default): the same state and ledger to 1e-12 once both slide
TEST(Slide, ShortcutMatchesTheChordSequence)
{
  Engine full = grazing(kSlideAlpha), cut = grazing(1e-6);
  ASSERT_FALSE(full.run_until(3.0));
  ASSERT_FALSE(cut.run_until(3.0));
  ASSERT_EQ(full.sliding_now(), 1);
  ASSERT_EQ(cut.sliding_now(), 1);
  const Particle a = full.state_at(0, 3.0), b = cut.state_at(0, 3.0);
  EXPECT_NEAR(a.x, b.x, 1e-12 * 4.5);
  EXPECT_NEAR(a.y, b.y, 1e-12 * 4.5);
  EXPECT_NEAR(a.vx, b.vx, 1e-12 * 2.0);
  EXPECT_NEAR(a.vy, b.vy, 1e-12 * 2.0);
  EXPECT_EQ(a.z, b.z);
  EXPECT_NEAR(std::hypot(a.x, a.y), 4.5, 1e-13);
  const Ledger &la = full.ledger(), &lb = cut.ledger();
  EXPECT_NEAR(la.pw.value(), lb.pw.value(), 1e-12 * std::fabs(la.pw.value()));
  // the normal energy 0.1^2 / 2 is dissipated, the tangential kept
  EXPECT_NEAR(la.pw.value(), -0.005, 1e-15);
  EXPECT_GE(la.n_wall, lb.n_wall + 9);    // the shortcut skipped ln(1e-6 / 2.1e-8) / ln(1 / 0.68) hits
  EXPECT_EQ(la.n_slide, 1u);
  EXPECT_NEAR(a.vx * a.vx + a.vy * a.vy, 4.0, 1e-13);
}

namespace {
// The fast engine against the brute-force reference (test_util.h) from the scene's initial
// state for `target` collisions; the most particles sliding and riding at once during the fast
// run, and the slides and rides pair collisions or stroke ends ended (a stroke end at the top is a
// base event but no collision: the logs hold collisions)
void expect_matches_reference(const Scene &s, size_t target, int *most_sliding, int *most_riding,
                              uint64_t *ends)
{
  Engine fast(s);
  const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
  *most_sliding = *most_riding = 0;
  test::expect_matches_reference(fast, s, init, target, [&] {
    *most_sliding = std::max(*most_sliding, fast.sliding_now());
    *most_riding = std::max(*most_riding, fast.riding_now());
  });
  *ends = fast.sched_stats().slide_ends + fast.sched_stats().ride_ends;
}
}    // namespace

// With the wall collapse handled by sliding, no TC model is needed at the wall: a small bed of
// c_w = 0.5 runs with tc = 0, and the fast scheduler matches the brute-force reference through
// slides, pair collisions that end them, and base collisions of sliding particles
TEST(Slide, FastMatchesBruteForceReferenceWithSliding)
{
  Scene s;
  s.particles = 30;
  s.radius = 2.5;
  s.wall_restitution = 0.5;
  s.seed = 3;
  s.equilibrate = 1e9;
  s.average = 1.0;
  s.tc = 0.0;
  s.zmax = 5;
  s.restitution = 0.95;
  int slid, rode;
  uint64_t ends;
  expect_matches_reference(s, 2000, &slid, &rode, &ends);
  EXPECT_GT(slid, 2);
  EXPECT_GT(ends, 20u);
}

// Riding: a slow base (strokes of 2.5 time units) with c_b = 0.3 lets the bounces converge; the
// reference agrees through rides, their stroke ends and the pair collisions that end them
TEST(Slide, FastMatchesBruteForceReferenceWithRiding)
{
  Scene s;
  s.particles = 30;
  s.radius = 3.0;
  s.seed = 4;
  s.equilibrate = 1e9;
  s.average = 1.0;
  s.tc = 0.0;
  s.zmax = 5;
  s.frequency = 0.2;
  s.base_restitution = 0.3;
  s.wall_restitution = 0.5;
  s.temperature = 0.2;
  int slid, rode;
  uint64_t ends;
  expect_matches_reference(s, 2000, &slid, &rode, &ends);
  EXPECT_GT(rode, 2);
  EXPECT_GT(ends, 10u);
}

// A checkpoint taken while particles slide resumes bit for bit; the ledger closes at round-off
TEST(Slide, ResumeWithSlidingParticlesIsBitForBit)
{
  Scene s;
  s.particles = 120;
  s.radius = 4.0;
  s.seed = 8;
  s.equilibrate = 3;
  s.average = 8;
  s.sample_interval = 0.25;
  s.blocks = 4;
  s.zmax = 15;
  s.tc = 0.0;
  s.wall_restitution = 0.5;
  s.frequency = 4.0;    // v_b = 5.6: a dilute bed, many particles on the wall
  Engine full(s);
  ASSERT_TRUE(full.run_until(kInf));
  const Results R = full.results();
  EXPECT_GT(R.n_slide, 30u);
  EXPECT_LT(std::fabs(R.par_residual), 1e-12);
  EXPECT_LT(std::fabs(R.perp_residual), 1e-12);
  expect_resume_bit_for_bit([&] { return Engine(s); }, full, {1.5, 6.0},
                            [](const Engine &e) { return e.sliding_now(); },
                            [](const Results &Q, const Results &F) {
                              EXPECT_EQ(Q.n_wall, F.n_wall);
                              EXPECT_EQ(Q.n_slide, F.n_slide);
                              EXPECT_EQ(Q.D_pw, F.D_pw);
                              EXPECT_EQ(Q.D_pp_perp, F.D_pp_perp);
                              EXPECT_EQ(Q.T[0], F.T[0]);
                            });
}

namespace {
// one particle dropped on a slow sawtooth base (nu = 0.1: strokes of 5 time units) with c_b = 0.3
Engine dropped(double ride_u, double t_window)
{
  Scene s = quiet_scene(5.0);
  s.equilibrate = 0.0;
  s.average = t_window;
  s.blocks = 1;
  s.tc = 0.0;
  s.frequency = 0.1;
  s.base_restitution = 0.3;
  s.zmax = 10;
  Particle p = make_particle(0.5, -0.3, 2.0, 0.2, 0.1, 0.0);
  Engine e(s, {p});
  e.ride_u = ride_u;
  return e;
}
}    // namespace

// The shortcut (riding from a relative rebound of 1e-6) against the bounces followed to round-off
// (the default): the same state and ledger to 1e-12 once both ride, and after the ride ends at the
// top of the stroke; the ledger closes at round-off with the base's work on the rider booked
TEST(Slide, RidingMatchesTheBounces)
{
  Engine full = dropped(kRideU, 30.0), cut = dropped(1e-6, 30.0);
  // the first stroke after the drop: the bounces converge within it
  ASSERT_FALSE(full.run_until(4.0));
  ASSERT_FALSE(cut.run_until(4.0));
  ASSERT_EQ(full.riding_now(), 1);
  ASSERT_EQ(cut.riding_now(), 1);
  const Particle a = full.state_at(0, 4.0), b = cut.state_at(0, 4.0);
  EXPECT_NEAR(a.z, b.z, 1e-12);
  EXPECT_EQ(a.vz, b.vz);
  EXPECT_EQ(a.x, b.x);
  EXPECT_GE(full.ledger().n_base, cut.ledger().n_base + 3);    // ln(1e-6 / 2.1e-8) / ln(1 / 0.3)
  // both to the end of the window: through stroke ends (flying off, being hit)
  ASSERT_TRUE(full.run_until(kInf));
  ASSERT_TRUE(cut.run_until(kInf));
  const Results ra = full.results(), rb = cut.results();
  EXPECT_GT(ra.n_ride, 2u);
  EXPECT_NEAR(ra.P_b, rb.P_b, 1e-12 * std::fabs(ra.P_b) + 1e-15);
  EXPECT_NEAR(ra.base_force_mean, rb.base_force_mean, 1e-12);
  for (const Results *r : {&ra, &rb}) {
    EXPECT_LT(std::fabs(r->par_residual), 1e-13);
    EXPECT_LT(std::fabs(r->perp_residual), 1e-13);
  }
  // over whole strokes the base carries the particle's weight on average: <F> = m g to the
  // accuracy of the window's edges
  EXPECT_NEAR(ra.base_force_mean, 1.0, 0.1);
}

// The same while particles ride on the base (and the riders' base work up to the window's end):
// three spheres dropped apart on the slow base, no TC model
TEST(Slide, ResumeWithRidingParticlesIsBitForBit)
{
  const auto make = [] {
    Engine e = dropped(kRideU, 40.0);
    Scene s = e.scene();
    std::vector<Particle> init = {make_particle(0.5, -0.3, 2.0, 0.2, 0.1, 0.0),
                                  make_particle(-2.0, 1.0, 3.0, -0.1, 0.3, 0.5),
                                  make_particle(1.5, 2.0, 1.5, 0.0, -0.2, -1.0)};
    return Engine(s, init);
  };
  Engine full = make();
  ASSERT_TRUE(full.run_until(kInf));
  const Results R = full.results();
  EXPECT_GT(R.n_ride, 5u);
  EXPECT_LT(std::fabs(R.par_residual), 1e-13);
  EXPECT_LT(std::fabs(R.perp_residual), 1e-13);
  EXPECT_LT(std::fabs(R.par_residual_abs), 1e-13);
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

// A sphere pressed into the wall by another: b slides on the wall, a flies along beside it at
// the same velocity, touching it on the inside, so that b's curved path turns into a at once.
// The hard-sphere model has no continuation of this persistent three-body contact (it would be
// constrained motion of the two on the wall); the run must end promptly in the collapse
// detector's message, which names the remedy ([hard] tc), and not crawl or hang.
TEST(Slide, PressedPairEndsInTheCollapseDetector)
{
  Scene s = quiet_scene(5.0);
  s.tc = 0.0;
  s.zmax = 500;
  s.wall_restitution = 0.68;
  s.restitution = 0.91;
  for (const double vt : {1.0, 2.7, 5.4}) {
    const double rw = 4.5;
    Particle b = make_particle(rw, 0.0, 400.0, 0.0, vt, 0.0);
    b.count |= kSlideBit;
    Particle a = make_particle(rw - 1.0, 0.0, 400.0, 0.0, vt, 0.0);
    Engine e(s, {a, b});
    std::string what;
    try {
      e.run_events(400000);
    } catch (const CollapseError &x) {
      what = x.what();
    }
    EXPECT_NE(what.find("[hard] tc"), std::string::npos) << "vt " << vt << ": " << what;
    EXPECT_LT(e.now(), 1e-3) << "vt " << vt;
  }
}

// The paper's N = 700, v_b = 15.7 point, seed 7, without the TC model: at t = 22.23 two spheres
// high on the wall press into each other (above). Near their grazing contacts the curved pair
// search once crept to its step cap (it now shortens its bound's window), which ended the run in
// a scheduler error; it must end in the collapse detector's message.
TEST(Slide, StrongDrivingPressedPairEndsInTheCollapseDetector)
{
  Scene s;
  s.particles = 700;
  s.frequency = 11.3;
  s.seed = 7;
  s.equilibrate = 20.0;
  s.average = 80.0;
  s.tc = 0.0;
  s.zmax = 30.0;
  Engine e(s);
  std::string what;
  try {
    e.run_until(23.0);
  } catch (const CollapseError &x) {
    what = x.what();
  }
  EXPECT_NE(what.find("inelastic collapse"), std::string::npos) << what;
  EXPECT_GT(e.now(), 22.2);
  EXPECT_EQ(e.sched_stats().search_stops, 0u);
}

// A pair collision that pushes a particle on the wall into it: the wall hit at the same instant
// is counted as pushed (a three-body contact in a soft model) with its energy change; a wall hit
// of its own is not. Here b, against the wall, is hit by a: b, the wall and a then exchange a
// short sequence of pair and wall collisions at one instant, every wall hit of it pushed; c hits
// the wall alone at t = 0.75.
TEST(Slide, PushedWallHitsAreCounted)
{
  Scene s = quiet_scene(5.0);
  s.equilibrate = 0.0;
  s.average = 5.0;
  s.blocks = 1;
  s.tc = 0.0;
  s.zmax = 500;
  s.wall_restitution = 0.5;
  const double rw = 4.5;
  const Particle b = make_particle(rw, 0.0, 400.0, 0.0, 0.0, 0.0);
  const Particle a = make_particle(rw - 1.5, 0.0, 400.0, 1.0, 0.0, 0.0);
  const Particle c = make_particle(-3.0, 0.0, 400.0, -2.0, 0.0, 0.0);
  Engine e(s, {a, b, c});
  ASSERT_FALSE(e.run_until(0.8));
  const Ledger &l = e.ledger();
  EXPECT_GE(l.n_pp, 1u);
  EXPECT_EQ(l.n_pushed, l.n_pp);
  EXPECT_EQ(l.n_wall, l.n_pushed + 1);
  // c's own hit: -(1 - c_w^2) 2^2 / 2 = -1.5; the rest of the wall's dissipation is pushed
  EXPECT_NEAR(l.pw.value() - l.pw_pushed.value(), -1.5, 1e-12);
  EXPECT_LT(l.pw_pushed.value(), -0.1);
}
