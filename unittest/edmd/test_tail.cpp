// Tails (tools/edmd/tail.h): wall-hit sequences followed inside the predictions give the
// trajectory of explicit wall events bit for bit, with fewer events; a checkpoint taken while
// particles are in tails resumes bit for bit.
#include "test_util.h"

#include <cmath>
#include <gtest/gtest.h>

using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {
// strong driving in a small cylinder: a dilute bed, many particles grazing and sliding on the
// wall, riding on a slow base now and then
Scene strong_scene(double nu, double cb = 0.88)
{
  Scene s;
  s.particles = 150;
  s.radius = 5.0;
  s.seed = 11;
  s.equilibrate = 5;
  s.average = 20;
  s.sample_interval = 0.25;
  s.blocks = 4;
  s.zmax = 40;
  s.tc = 0.0;
  s.frequency = nu;
  s.base_restitution = cb;
  return s;
}

void expect_same(const Engine &a, const Engine &b)
{
  const Results ra = a.results(), rb = b.results();
  EXPECT_EQ(a.now(), b.now());
  EXPECT_EQ(ra.n_pp, rb.n_pp);
  EXPECT_EQ(ra.n_wall, rb.n_wall);
  EXPECT_EQ(ra.n_base, rb.n_base);
  EXPECT_EQ(ra.n_slide, rb.n_slide);
  EXPECT_EQ(ra.D_pp_par, rb.D_pp_par);
  EXPECT_EQ(ra.D_pp_perp, rb.D_pp_perp);
  EXPECT_EQ(ra.P_b, rb.P_b);
  // the hits of a tail are booked when landed, in another order among the other bookings:
  // equal to the compensated sums' round-off
  EXPECT_NEAR(ra.D_pw, rb.D_pw, 1e-13 * std::fabs(rb.D_pw));
  EXPECT_EQ(ra.T[0], rb.T[0]);
  EXPECT_EQ(ra.T[2], rb.T[2]);
  int differ = 0;
  for (int i = 0; i < int(a.particles().size()); ++i) {
    const Particle p = a.state_at(i, a.now()), q = b.state_at(i, a.now());
    differ += p.x != q.x || p.y != q.y || p.z != q.z || p.vx != q.vx || p.vz != q.vz;
  }
  EXPECT_EQ(differ, 0);
}
}    // namespace

// The same run with every wall hit an event and with tails (the default), particle numbering
// fixed: the same collisions, ledger and final states bit for bit; the tails took most wall hits
// out of the event stream
TEST(Tail, SameTrajectoryAsExplicitWallEvents)
{
  for (const double nu : {4.0, 8.0}) {
    const Scene s = strong_scene(nu);
    Engine tails(s), explicit_hits(s);
    tails.tuning.wall_tails = true;    // (the default at these base speeds)
    explicit_hits.tuning.wall_tails = false;
    tails.tuning.reorder_every = explicit_hits.tuning.reorder_every = 0;
    ASSERT_TRUE(tails.run_until(kInf));
    ASSERT_TRUE(explicit_hits.run_until(kInf));
    expect_same(tails, explicit_hits);
    const Results r = tails.results();
    EXPECT_GT(r.n_tail, r.n_wall / 2) << "nu " << nu;
    EXPECT_EQ(explicit_hits.results().n_tail, 0u);
    EXPECT_LT(tails.events() + r.n_tail / 2, explicit_hits.events()) << "nu " << nu;
    EXPECT_GT(tails.sched_stats().tail_hits, 0u);
  }
}

// A tail that rides: one particle grazing the wall (c_w = 0.68) while its bounces on a slow
// sawtooth base (nu = 0.1, c_b = 0.3) converge and it rides; the same as explicit wall events
TEST(Tail, SameTrajectoryWhileRiding)
{
  Scene s = quiet_scene(5.0);
  s.equilibrate = 0.0;
  s.average = 30.0;
  s.blocks = 1;
  s.tc = 0.0;
  s.frequency = 0.1;
  s.base_restitution = 0.3;
  s.zmax = 10;
  const double rw = 4.5, th = 0.3, vt = 0.3, vn = 0.05;
  const Particle p = make_particle(rw * std::cos(th), rw * std::sin(th), 1.2,
                                   -vt * std::sin(th) + vn * std::cos(th),
                                   vt * std::cos(th) + vn * std::sin(th), 0.0);
  Engine tails(s, {p}), explicit_hits(s, {p});
  tails.tuning.wall_tails = true;    // (off by default at this base speed)
  explicit_hits.tuning.wall_tails = false;
  int rode = 0;
  while (!tails.finished()) {
    tails.run_events(1);
    rode += tails.riding_now() > 0 && tails.tails_now() > 0;
  }
  ASSERT_TRUE(explicit_hits.run_until(kInf));
  expect_same(tails, explicit_hits);
  EXPECT_GT(rode, 0);
  EXPECT_GT(tails.sched_stats().tail_hits, 10u);
  EXPECT_GT(tails.sched_stats().ride_ends, 0u);
}

// A checkpoint taken while particles are in tails resumes bit for bit
TEST(Tail, ResumeWithTailsIsBitForBit)
{
  const Scene s = strong_scene(8.0);
  Engine full(s);
  ASSERT_TRUE(full.run_until(kInf));
  expect_resume_bit_for_bit([&] { return Engine(s); }, full, {2.0, 9.0},
                            [](const Engine &e) { return e.tails_now(); },
                            [](const Results &Q, const Results &F) {
                              EXPECT_EQ(Q.n_wall, F.n_wall);
                              EXPECT_EQ(Q.n_tail, F.n_tail);
                              EXPECT_EQ(Q.D_pw, F.D_pw);
                              EXPECT_EQ(Q.D_pp_perp, F.D_pp_perp);
                            });
}

// The ledger closes at round-off with the tails' hits booked at their own times (the window's
// start and end fall inside tails)
TEST(Tail, LedgerClosesWithTails)
{
  const Scene s = strong_scene(8.0);
  Engine e(s);
  ASSERT_TRUE(e.run_until(kInf));
  const Results R = e.results();
  EXPECT_GT(R.n_tail, 1000u);
  EXPECT_LT(std::fabs(R.par_residual), 1e-12);
  EXPECT_LT(std::fabs(R.perp_residual), 1e-12);
}

// A tail open at the window's end: its hits between the last event and the end are the window's
// (the end's states hold them) and are booked. N = 700 in R = 8.5 at v_b = 15.7, 5 + 20: landed
// only up to the last event, the x, y ledger misses 0.0067 (6e-8 of the flows)
TEST(Tail, LedgerClosesWithATailOpenAtTheWindowsEnd)
{
  Scene s = strong_scene(11.3);
  s.particles = 700;
  s.radius = 8.5;
  s.seed = 1;
  s.sample_interval = 0.1;
  s.blocks = 10;
  s.zmax = 30;
  Engine e(s);
  ASSERT_TRUE(e.run_until(kInf));
  EXPECT_GT(e.tails_now(), 0);    // (landed at the end and open again)
  const Results R = e.results();
  EXPECT_LT(std::fabs(R.par_residual), 1e-12);
  EXPECT_LT(std::fabs(R.perp_residual), 1e-12);
}
