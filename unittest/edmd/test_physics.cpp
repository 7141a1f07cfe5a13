// Physics checks of whole runs: energy conservation, ledger balances, beta, base force, collapse.
#include "test_util.h"

#include <cmath>
#include <gtest/gtest.h>

using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {
Scene small_scene()
{
  Scene s;
  s.particles = 200;
  s.radius = 5.0;
  s.seed = 7;
  s.equilibrate = 20;
  s.average = 40;
  s.sample_interval = 0.1;
  s.blocks = 8;
  s.zmax = 20;
  s.tc = 1e-4;
  return s;
}
}    // namespace

TEST(Physics, ElasticStaticBaseConservesEnergy)
{
  Scene s;
  s.particles = 100;
  s.radius = 4.0;
  s.amplitude = 0.0;
  s.restitution = s.wall_restitution = s.base_restitution = 1.0;
  s.seed = 5;
  s.temperature = 2.0;
  s.equilibrate = 1e9;
  Engine e(s);
  const double E0 = e.total_energy_at(0.0);
  e.run_events(1000000);
  EXPECT_EQ(e.events(), 1000000u);
  EXPECT_GT(e.now(), 10.0);
  const double E1 = e.total_energy_at(e.now());
  EXPECT_NEAR((E1 - E0) / E0, 0.0, 1e-10) << "E0 " << E0 << " E1 " << E1;
  // particles stay inside the cylinder and above the base, never overlap beyond round-off
  const auto &P = e.particles();
  for (int i = 0; i < int(P.size()); ++i) {
    const Particle a = e.state_at(i, e.now());
    EXPECT_LE(std::hypot(a.x, a.y), s.radius - 0.5 + 1e-9);
    EXPECT_GE(a.z, 0.5 - 1e-9);
    for (int j = i + 1; j < int(P.size()); ++j) {
      const Particle b = e.state_at(j, e.now());
      const double d2 = (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                        (a.z - b.z) * (a.z - b.z);
      EXPECT_GE(d2, 1.0 - 1e-9) << i << " " << j;
    }
  }
}

TEST(Physics, LedgerBalancesAtRoundOffAndBetaInRange)
{
  Engine e(small_scene());
  ASSERT_TRUE(e.run_until(kInf));
  const Results r = e.results();
  EXPECT_LT(std::fabs(r.par_residual), 1e-12);
  EXPECT_LT(std::fabs(r.perp_residual), 1e-12);
  EXPECT_GT(r.beta, 0.0);
  EXPECT_LT(r.beta, 1.0);
  EXPECT_GT(r.beta_wall, 0.0);
  EXPECT_LT(r.beta_wall, 1.0);
  EXPECT_LT(r.D_pp_par, 0.0);
  EXPECT_GT(r.D_pp_perp, 0.0);
  EXPECT_LT(r.D_pw, 0.0);
  EXPECT_GT(r.P_b, 0.0);
  EXPECT_LT(r.D_pp, 0.0);
  // steady state: mean base force = N m g (within 3 %), beta ~ beta_wall
  EXPECT_NEAR(r.base_force_mean / 200.0, 1.0, 0.03);
  EXPECT_NEAR(r.beta, r.beta_wall, 4 * std::hypot(r.beta_err, r.beta_wall_err) + 0.01);
  EXPECT_GT(r.beta_err, 0.0);
  EXPECT_GT(r.n_pp, 10000u);
  // uniform samples over the whole-period window [start, end)
  const Window w = small_scene().window();
  EXPECT_EQ(r.samples, uint64_t(std::ceil((w.end - w.start) / 0.1 - 1e-9)));
  EXPECT_NEAR(r.time, w.end - w.start, 1e-12);
  // D(z) integrates to D_pp (collisions within zmax)
  EXPECT_GT(r.T[2], r.T[0]);    // anisotropy: T_z > T_x
}

// The averaging window is whole base periods, as python/granvib/scene.py averaging_window()
TEST(Physics, AveragingWindowIsWholeBasePeriods)
{
  Scene s;    // headline: 100 + 400 at nu = 1.13, 10 blocks
  s.equilibrate = 100.0;
  s.average = 400.0;
  Window w = s.window();
  EXPECT_EQ(w.blocks, 10);
  EXPECT_EQ(w.periods_per_block, 45);    // round(452 / 10)
  EXPECT_EQ(w.start_blocks, 3);          // 3 * 45 / 1.13 = 119.47 >= 100
  EXPECT_NEAR(w.start, 135.0 / 1.13, 1e-12);
  EXPECT_NEAR(w.end, 585.0 / 1.13, 1e-12);
  s.average = 5.0;    // 5.65 periods < 10 blocks: 6 blocks of one period
  s.equilibrate = 0.0;
  w = s.window();
  EXPECT_EQ(w.blocks, 6);
  EXPECT_EQ(w.periods_per_block, 1);
  EXPECT_EQ(w.start, 0.0);
  // engine: blocks, samples and the reported window follow it
  Scene t = small_scene();
  Engine e(t);
  ASSERT_TRUE(e.run_until(kInf));
  EXPECT_DOUBLE_EQ(e.t_start(), t.window().start);
  EXPECT_DOUBLE_EQ(e.t_end(), t.window().end);
  EXPECT_NE(e.summary_json(1.0, 1, 1).find("\"periods_per_block\": 6"), std::string::npos);
}

// The wall needs no TC model: grazing particles slide (slide.h). The run ends, the ledger closes
// at round-off, the sliding particles are on the circle and the base's mean force is N m g.
TEST(Physics, WallGrazingSlidesWithoutTC)
{
  Scene s = small_scene();
  s.tc = 0.0;
  Engine e(s);
  ASSERT_TRUE(e.run_until(kInf));
  const Results r = e.results();
  EXPECT_GT(r.n_slide, 5u);
  EXPECT_EQ(r.n_tc_wall, 0u);
  EXPECT_LT(std::fabs(r.par_residual), 1e-12);
  EXPECT_LT(std::fabs(r.perp_residual), 1e-12);
  EXPECT_NEAR(r.base_force_mean / 200.0, 1.0, 0.03);
  for (int i = 0; i < int(e.particles().size()); ++i)
    if (sliding(e.particles()[size_t(i)])) {
      const Particle a = e.state_at(i, e.now());
      EXPECT_NEAR(std::hypot(a.x, a.y), 4.5, 1e-12);
      EXPECT_NEAR(a.x * a.vx + a.y * a.vy, 0.0, 1e-11);
    }
}

// A pair collapse (strongly inelastic particles, no TC model) stops the run with the remedy
TEST(Physics, CollapseStopsRunWithoutTC)
{
  Scene s = small_scene();
  s.tc = 0.0;
  s.restitution = 0.3;
  Engine e(s);
  try {
    e.run_until(kInf);
    FAIL() << "expected a collapse";
  } catch (const CollapseError &ex) {
    const std::string m = ex.what();
    EXPECT_NE(m.find("particle"), std::string::npos);
    EXPECT_NE(m.find("[hard] tc"), std::string::npos);
  }
}

TEST(Physics, FullyInelasticStopsEvenWithTC)
{
  Scene s = small_scene();    // tc = 1e-4
  s.restitution = s.wall_restitution = s.base_restitution = 0.0;
  Engine e(s);
  EXPECT_THROW(e.run_until(kInf), CollapseError);
}

// The TC model's clocks, counted independently through the collision hook: with "pairs" (the
// default) a pair collision is elastic iff a partner had a pair collision less than tc ago, and
// no wall or base collision is (grazing particles slide); with per-kind clocks also a wall (base)
// collision iff the particle had a wall (base) collision less than tc ago;
// with the shared clock any earlier collision of either partner counts. Strong driving
// (v_b = 7.86), where particles slide along the wall with a wall hit every ~tc: the shared
// clock makes many more pair collisions elastic (a bias of D_pp, doc/edmd.md "TC model").
namespace {
struct TcCount {
  const Engine *e = nullptr;
  double tc = 0.0;
  bool shared = false;
  std::vector<double> pair, wall, base, any;
  uint64_t pp = 0, pw = 0, pb = 0, n_pp = 0;
  static void hook(void *ctx, int kind, int i, int j, double t)
  {
    auto &c = *static_cast<TcCount *>(ctx);
    const bool in = t >= c.e->t_start() && t < c.e->t_end();
    auto recent = [&](const std::vector<double> &clk, int k) { return t - clk[k] < c.tc; };
    if (kind == kPair) {
      const auto &clk = c.shared ? c.any : c.pair;
      if (in) {
        ++c.n_pp;
        c.pp += recent(clk, i) || recent(clk, j);
      }
      c.pair[i] = c.pair[j] = c.any[i] = c.any[j] = t;
    } else {
      auto &own = kind == kWall ? c.wall : c.base;
      if (in) (kind == kWall ? c.pw : c.pb) += recent(c.shared ? c.any : own, i);
      own[i] = c.any[i] = t;
    }
  }
};
}    // namespace

TEST(Physics, TCClocksPerKindAndShared)
{
  uint64_t elastic_pp[3] = {0, 0, 0}, n_pp[3] = {0, 0, 0};
  for (int mode = 0; mode < 3; ++mode) {
    const bool shared = mode == 1, pairs = mode == 2;
    Scene s = small_scene();
    s.frequency = 5.65;    // v_b = 7.86
    s.equilibrate = 10;
    s.average = 20;
    s.tc = 1e-3;
    s.tc_clocks = shared ? "shared" : pairs ? "pairs" : "per-kind";
    Engine e(s);
    e.tuning.reorder_every = 0;    // the hook's clocks are indexed by particle number
    TcCount c;
    c.e = &e;
    c.tc = s.tc;
    c.shared = shared;
    for (auto *v : {&c.pair, &c.wall, &c.base, &c.any}) v->assign(s.particles, -kInf);
    e.hooks.on_collision = &TcCount::hook;
    e.hooks.on_collision_ctx = &c;
    e.run_until(kInf);
    const Results r = e.results();
    EXPECT_EQ(r.n_pp, c.n_pp) << s.tc_clocks;
    EXPECT_EQ(r.n_tc_pp, c.pp) << s.tc_clocks;
    if (pairs) {    // walls and base exact: slides instead of elastic grazing hits
      EXPECT_EQ(r.n_tc_wall, 0u);
      EXPECT_EQ(r.n_tc_base, 0u);
      EXPECT_GT(r.n_slide, 20u);
      EXPECT_LT(r.n_wall, 50 * r.n_pp);
    } else {
      EXPECT_EQ(r.n_tc_wall, c.pw) << s.tc_clocks;
      EXPECT_EQ(r.n_tc_base, c.pb) << s.tc_clocks;
      EXPECT_GT(r.n_tc_wall, r.n_wall / 2) << s.tc_clocks;    // sliding: most wall hits elastic
    }
    elastic_pp[mode] = r.n_tc_pp;
    n_pp[mode] = r.n_pp;
  }
  // (with reordering, as in production runs: shared 163 of 2871 pair collisions elastic,
  // per-kind 26 of 3112; small.toml, same settings)
  EXPECT_GT(double(elastic_pp[1]) / n_pp[1], 3.0 * double(elastic_pp[0]) / n_pp[0]);
}

TEST(Physics, ProfilesIntegrateToLedger)
{
  Scene s = small_scene();
  s.average = 10;
  Engine e(s);
  ASSERT_TRUE(e.run_until(kInf));
  const std::string csv = e.profiles_z_csv();
  std::istringstream is(csv);
  std::string line;
  std::getline(is, line);
  EXPECT_EQ(line, "z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp,eta_err,T_x_err,T_y_err,T_z_err,D_pp_par_err,"
                  "D_pp_perp_err,T_rot,T_rot_err");
  double spar = 0, sperp = 0, seta = 0;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    double z, eta, tx, ty, tz, dp, dq;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &z, &eta, &tx, &ty, &tz,
                          &dp, &dq) >= 2,
              true);
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &z, &eta, &tx, &ty, &tz, &dp,
                    &dq) == 7) {
      spar += dp * s.dz;
      sperp += dq * s.dz;
    }
    seta += eta * s.dz;
  }
  const Results r = e.results();
  EXPECT_NEAR(spar / r.D_pp_par, 1.0, 1e-3);
  EXPECT_NEAR(sperp / r.D_pp_perp, 1.0, 1e-2);
  // Int eta dz * pi R^2 / (pi/6) = N (particles within zmax)
  EXPECT_NEAR(seta * 3.14159265358979 * 25.0 * 6.0 / 3.14159265358979, 200.0, 2.0);
}

// No missed collisions in driven inelastic runs: at many instants nobody overlaps another
// particle, the wall or the base by more than round-off (sawtooth and sine bases).
TEST(Physics, NoOverlapsDuringDrivenRuns)
{
  for (const char *wave : {"sawtooth", "sine"}) {
    Scene s = small_scene();
    s.waveform = wave;
    s.frequency = 2.26;    // v_b = 3.14: vigorous driving, many base hits while descending
    Engine e(s);
    granvib::BaseMotion bm;
    bm.waveform = s.waveform == "sine" ? granvib::Waveform::Sine : granvib::Waveform::Sawtooth;
    bm.amplitude = s.amplitude;
    bm.frequency = s.frequency;
    int checks = 0;
    for (double t = 0.5; t < 30.0; t += 0.731) {
      e.run_until(t);
      const double tn = e.now();
      const int n = int(e.particles().size());
      std::vector<Particle> st(n);
      for (int i = 0; i < n; ++i) st[i] = e.state_at(i, tn);
      const double zb = bm.z(tn);
      for (int i = 0; i < n; ++i) {
        ASSERT_LE(std::hypot(st[i].x, st[i].y), s.radius - 0.5 + 1e-9) << wave << " t " << tn;
        ASSERT_GE(st[i].z - 0.5 - zb, -1e-9) << wave << " t " << tn << " i " << i;
        for (int j = i + 1; j < n; ++j) {
          const double d2 = (st[i].x - st[j].x) * (st[i].x - st[j].x) +
                            (st[i].y - st[j].y) * (st[i].y - st[j].y) +
                            (st[i].z - st[j].z) * (st[i].z - st[j].z);
          ASSERT_GE(d2, 1.0 - 1e-9) << wave << " t " << tn << " pair " << i << " " << j;
        }
      }
      ++checks;
    }
    EXPECT_GT(checks, 30);
    EXPECT_GT(e.ledger().n_base, 50u) << wave;    // averaging from t = 24.3 (whole periods)
  }
}
