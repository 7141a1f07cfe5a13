// Checkpoint/resume continues bit for bit the uninterrupted trajectory.
#include "test_util.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <gtest/gtest.h>
#include <string>
#include <tuple>
#include <unistd.h>
#include <vector>

using namespace granvib::edmd;

namespace {
Scene ck_scene(bool periodic = false)
{
  Scene s;
  s.particles = 150;
  s.radius = 4.5;
  if (periodic) {    // a periodic box of the same cross-section
    s.geometry = "periodic";
    s.box_x = 8.0;
    s.box_y = 8.0;
  }
  s.seed = 17;
  s.equilibrate = 5;
  s.average = 10;
  s.sample_interval = 0.25;
  s.blocks = 4;
  s.zmax = 15;
  s.tc = 1e-4;
  return s;
}
// what is summed collision by collision in time order: counts, flows, block errors
void expect_same_ledger(const Results &a, const Results &b)
{
  EXPECT_EQ(a.n_pp, b.n_pp);
  EXPECT_EQ(a.n_wall, b.n_wall);
  EXPECT_EQ(a.n_base, b.n_base);
  EXPECT_EQ(a.n_cell, b.n_cell);
  EXPECT_EQ(a.P_b, b.P_b);
  EXPECT_EQ(a.D_pp_par, b.D_pp_par);
  EXPECT_EQ(a.D_pp_perp, b.D_pp_perp);
  EXPECT_EQ(a.D_pw, b.D_pw);
  EXPECT_EQ(a.beta, b.beta);
  EXPECT_EQ(a.beta_err, b.beta_err);
  // (the same double, or both NaN: a periodic box's beta_wall)
  EXPECT_EQ(std::memcmp(&a.beta_wall_err, &b.beta_wall_err, sizeof(double)), 0);
  EXPECT_EQ(a.base_force_mean, b.base_force_mean);
  EXPECT_EQ(a.P_b_err, b.P_b_err);
  EXPECT_EQ(a.D_pp_par_err, b.D_pp_par_err);
  EXPECT_EQ(a.base_force_err, b.base_force_err);
}
void expect_same(const Results &a, const Results &b)
{
  expect_same_ledger(a, b);
  // sums over the particles (in particle order)
  EXPECT_EQ(a.delta_Phi, b.delta_Phi);
  EXPECT_EQ(a.delta_K_par, b.delta_K_par);
  EXPECT_EQ(a.T[2], b.T[2]);
}
}    // namespace

// (in the cylinder and in the periodic box, whose scans need their image buffers on load)
TEST(Checkpoint, ResumeIsBitForBit)
{
  for (bool periodic : {false, true}) {
    Engine full(ck_scene(periodic));
    ASSERT_TRUE(full.run_until(kInf));
    const std::string path = "edmd_ck_test_" + std::to_string(::getpid()) + ".bin";
    for (double split : {2.5, 7.5}) {    // during the transient and during averaging
      Engine first(ck_scene(periodic));
      ASSERT_FALSE(first.run_until(split));
      first.save(path);
      Engine second = Engine::load(path);
      EXPECT_EQ(second.now(), first.now());
      ASSERT_TRUE(second.run_until(kInf));
      expect_same(full.results(), second.results());
      EXPECT_EQ(full.profiles_map_csv(), second.profiles_map_csv());
      EXPECT_EQ(full.profiles_z_csv(), second.profiles_z_csv());
      // (all but performance, whose scheduler counters are the process's own)
      const auto state = [](const Engine &e) {
        const std::string j = e.summary_json(1, 1, 1);
        const size_t a = j.find("\n  \"performance\""), b = j.find('\n', a + 1);
        return j.substr(0, a) + j.substr(b);
      };
      EXPECT_EQ(state(full), state(second));
      EXPECT_EQ(full.events(), second.events());
    }
    std::remove(path.c_str());
  }
}

// A checkpoint saved from the poll hook in the middle of run_until, as granvib-edmd writes its
// periodic ones, during averaging: the pair collisions' bin updates wait in a batch
// (Engine::flush_bins), which must be applied before poll, so that the saved profile sums are
// complete (without that flush save throws, or a resumed run loses the pending updates).
TEST(Checkpoint, SavedFromPollMidRun)
{
  Engine full(ck_scene());
  ASSERT_TRUE(full.run_until(kInf));
  struct Ctx {
    Engine *e;
    std::string path;
    int saves;
  };
  Ctx ctx{nullptr, "edmd_ck_poll_" + std::to_string(::getpid()) + ".bin", 0};
  Engine first(ck_scene());
  ctx.e = &first;
  first.hooks.poll_ctx = &ctx;
  first.hooks.poll = [](void *p) {
    Ctx &c = *static_cast<Ctx *>(p);
    if (c.e->now() < 7.5) return false;    // once, in the averaging window
    c.e->save(c.path);
    ++c.saves;
    return true;
  };
  ASSERT_FALSE(first.run_until(kInf));
  ASSERT_EQ(ctx.saves, 1);
  Engine second = Engine::load(ctx.path);
  std::remove(ctx.path.c_str());
  ASSERT_TRUE(second.run_until(kInf));
  expect_same(full.results(), second.results());
  EXPECT_EQ(full.profiles_map_csv(), second.profiles_map_csv());
  EXPECT_EQ(full.profiles_z_csv(), second.profiles_z_csv());
}

// Renumbering the particles in cell order (Engine::reorder, every 128 N or 16 N events) changes
// the numbering, not the trajectory: the same collisions and ledger bit for bit; the profiles
// and temperatures sum the particles in another order (round-off).
TEST(Scheduler, RenumberingKeepsTheTrajectory)
{
  Engine plain(ck_scene()), renumbered(ck_scene());
  plain.tuning.reorder_every = 0;
  renumbered.tuning.reorder_every = 97;    // often, at odd event counts
  ASSERT_TRUE(plain.run_until(kInf));
  ASSERT_TRUE(renumbered.run_until(kInf));
  const Results a = plain.results(), b = renumbered.results();
  EXPECT_GT(a.n_pp, 1000u);
  expect_same_ledger(a, b);
  EXPECT_NEAR(a.delta_Phi, b.delta_Phi, 1e-9 * std::fabs(a.delta_Phi) + 1e-9);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.T[k], b.T[k], 1e-12 * a.T[k]);
}

// The numbering is cell order (layers, then rows, then columns) at the start and right after a
// renumbering (Engine::cell_order; fails with the keys sorted the other way round or the
// renumbering skipped)
TEST(Scheduler, ParticlesAreNumberedInCellOrder)
{
  const auto in_order = [](const Engine &e) {
    const auto &p = e.particles();
    for (size_t k = 1; k < p.size(); ++k) {
      const auto key = [&](size_t i) { return std::make_tuple(p[i].iz, p[i].iy, p[i].ix); };
      if (key(k) < key(k - 1)) return false;
    }
    return true;
  };
  Engine e(ck_scene());
  EXPECT_TRUE(in_order(e));
  e.tuning.reorder_every = 0;
  e.run_events(3000);
  EXPECT_FALSE(in_order(e));    // the particles have moved (else the check below is empty)
  e.tuning.reorder_every = 500;
  e.run_events(500);    // renumbered after the last of them
  EXPECT_TRUE(in_order(e));
}

// A checkpoint every 50 events (400 loads): each load restores the events (partner counters)
// and pair memos, recomputes the pending base events' base velocities (they live in the wall/base
// cache, which is not stored) and starts with every other wall/base cache invalid, and the
// continued run must give the uninterrupted run's collisions bit for bit (fails if the loaded
// base events lose their base velocity: checked). It does not reach one failure mode, a stale
// event decided from the memo with an invalid wall/base cache: a memo from a full scan has its
// horizon at or below the wall time, so a skipped wall contact is always rescanned; only a memo
// whose scans dropped no candidate can hide it, which neither this scene nor 10 / 20 particles
// with a load every 10 / 25 events produce (an engine with that fault passes them all).
TEST(Checkpoint, FrequentReloadsKeepTheTrajectory)
{
  Scene s;
  s.particles = 40;
  s.radius = 2.5;    // narrow: many wall contacts
  s.wall_restitution = 0.7;
  s.seed = 23;
  s.equilibrate = 1e9;
  s.average = 1.0;
  s.tc = 1e-4;
  s.zmax = 5;
  constexpr uint64_t kEvents = 20000, kEvery = 50;
  Engine full(s);
  full.tuning.reorder_every = 0;
  std::vector<test::CollisionRec> a, b;
  full.hooks.on_collision = test::log_collision;
  full.hooks.on_collision_ctx = &a;
  full.run_events(kEvents);
  const std::string path = "edmd_ck_reload_" + std::to_string(::getpid()) + ".bin";
  Engine cur(s);
  cur.tuning.reorder_every = 0;
  int loads = 0;
  while (cur.events() < kEvents) {
    cur.hooks.on_collision = test::log_collision;
    cur.hooks.on_collision_ctx = &b;
    cur.run_events(std::min<uint64_t>(kEvery, kEvents - cur.events()));
    cur.save(path);
    cur = Engine::load(path);
    cur.tuning.reorder_every = 0;
    ++loads;
  }
  std::remove(path.c_str());
  EXPECT_GT(loads, 300);
  size_t walls = 0;
  for (const test::CollisionRec &h : a) walls += h.type == kWall;
  EXPECT_GT(walls, 300u);
  ASSERT_EQ(a.size(), b.size());
  const size_t same = test::same_prefix(a, b);
  EXPECT_EQ(same, a.size()) << "first difference at collision " << same;
}

// Layers are innermost in the cell index, so a grid that grows upwards is re-laid out and every
// cell index renumbered (Engine::grow_z). Right after each growth the state is saved and loaded:
// the load's consistency check (every particle in the list of its own cell, once) fails if the
// re-layout lost or misplaced a list, and the resumed run must still match the uninterrupted
// one bit for bit.
TEST(Checkpoint, GridGrowthKeepsTheCellLists)
{
  Scene s = ck_scene();
  s.amplitude = 0.2;    // v_b = 4 A nu = 8: throws particles high, so the grid grows
  s.frequency = 10.0;
  s.temperature = 1.0;
  Engine full(s), cur(s);
  const std::string path = "edmd_ck_grow_" + std::to_string(::getpid()) + ".bin";
  uint64_t grows = 0;    // (the statistics start from zero in a loaded engine)
  for (int k = 0; k < 200000 && grows < 3; ++k) {
    cur.run_events(1);
    if (cur.sched_stats().grid_grows == 0) continue;
    ++grows;
    cur.save(path);
    ASSERT_NO_THROW(cur = Engine::load(path)) << "after growth " << grows;
  }
  std::remove(path.c_str());
  EXPECT_GE(grows, 2u) << "the grid did not grow: the test tests nothing";
  full.run_events(cur.events());
  ASSERT_EQ(full.events(), cur.events());
  for (size_t i = 0; i < full.particles().size(); ++i) {
    EXPECT_EQ(full.particles()[i].x, cur.particles()[i].x) << "particle " << i;
    EXPECT_EQ(full.particles()[i].cell, cur.particles()[i].cell) << "particle " << i;
  }
}

TEST(Checkpoint, RejectsGarbage)
{
  const std::string path = "edmd_ck_garbage_" + std::to_string(::getpid()) + ".bin";
  {
    FILE *f = std::fopen(path.c_str(), "wb");
    std::fputs("not a checkpoint at all", f);
    std::fclose(f);
  }
  EXPECT_THROW(Engine::load(path), std::runtime_error);
  std::remove(path.c_str());
}

// A checkpoint whose cell lists or indices were corrupted (a flipped link, a wrong cell, an
// event partner beyond N) is refused at load, naming what failed, instead of a removal walking
// off a list or a scan reading outside the arrays later (a self-link would make it loop).
TEST(Checkpoint, RejectsInconsistentState)
{
  Scene s = ck_scene();
  Engine e(s);
  e.run_events(2000);
  const std::string path = "edmd_ck_bad_" + std::to_string(::getpid()) + ".bin";
  e.save(path);
  std::vector<char> good;
  {
    FILE *f = std::fopen(path.c_str(), "rb");
    ASSERT_NE(f, nullptr);
    char buf[4096];
    size_t k;
    while ((k = std::fread(buf, 1, sizeof buf, f)) > 0) good.insert(good.end(), buf, buf + k);
    std::fclose(f);
  }
  // particle 0's record: the particle array is stored as written in memory
  const char *rec = reinterpret_cast<const char *>(&e.particles()[0]);
  const auto it = std::search(good.begin(), good.end(), rec, rec + sizeof(Particle));
  ASSERT_NE(it, good.end());
  const size_t p0 = size_t(it - good.begin());
  const size_t n = e.particles().size();
  // the extras follow (size, data), then the scheduling records: size, data (the event first in
  // each)
  const size_t ev0 = p0 + n * sizeof(Particle) + sizeof(uint64_t) + n * sizeof(Extra) +
                     sizeof(uint64_t);
  const auto expect_refused = [&](const char *what, size_t off, const void *val, size_t len,
                                  const std::string &msg) {
    std::vector<char> bad = good;
    std::memcpy(bad.data() + off, val, len);
    FILE *f = std::fopen(path.c_str(), "wb");
    std::fwrite(bad.data(), 1, bad.size(), f);
    std::fclose(f);
    try {
      Engine::load(path);
      ADD_FAILURE() << what << ": loaded";
    } catch (const std::runtime_error &err) {
      EXPECT_NE(std::string(err.what()).find(msg), std::string::npos) << what << ": " << err.what();
    }
  };
  const int32_t self = 0, other = int32_t(n) + 5;
  expect_refused("self link", p0 + offsetof(Particle, next), &self, 4, "in the list of cell");
  const int32_t cell = e.particles()[0].cell + 1;
  expect_refused("wrong cell", p0 + offsetof(Particle, cell), &cell, 4, "cell of particle 0");
  const int32_t pair = kPair;
  std::vector<char> ev(sizeof(Event));
  std::memcpy(ev.data(), good.data() + ev0, sizeof(Event));
  std::memcpy(ev.data() + offsetof(Event, type), &pair, 4);
  std::memcpy(ev.data() + offsetof(Event, partner), &other, 4);
  expect_refused("event partner", ev0, ev.data(), ev.size(), "event of particle 0");
  // the untouched file still loads
  {
    FILE *f = std::fopen(path.c_str(), "wb");
    std::fwrite(good.data(), 1, good.size(), f);
    std::fclose(f);
  }
  EXPECT_NO_THROW(Engine::load(path));
  std::remove(path.c_str());
}
