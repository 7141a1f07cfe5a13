// A box periodic in x and y ([system] geometry = "periodic"): the wrapped cell neighbourhoods, the
// pair images and the crossings of the box's sides, against a brute-force search over the images,
// and the invariants the geometry has exactly (no overlaps, horizontal momentum, energy when
// elastic, the ledger with E_pw = 0).
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {
Scene periodic_scene(int n = 60, double lx = 5.0, double ly = 6.0)
{
  Scene s;
  s.geometry = "periodic";
  s.box_x = lx;
  s.box_y = ly;
  s.particles = n;
  s.seed = 7;
  s.temperature = 1.0;
  s.restitution = 0.9;
  s.equilibrate = 1e9;    // nothing global happens during the checks
  s.average = 1.0;
  s.zmax = 5;
  return s;
}

// elastic pairs and base on a resting base: energy is conserved
Scene elastic_periodic_scene(int n, double lx, double ly)
{
  Scene s = periodic_scene(n, lx, ly);
  s.restitution = 1.0;
  s.base_restitution = 1.0;
  s.amplitude = 0.0;
  return s;
}

// the nearest image's centre distance^2 of every pair, its minimum
double min_pair_distance2(const Engine &e, double t)
{
  const Scene &s = e.scene();
  const int n = int(e.particles().size());
  std::vector<Particle> q(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) q[size_t(i)] = e.state_at(i, t);
  double best = kInf;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      double dx = q[size_t(j)].x - q[size_t(i)].x, dy = q[size_t(j)].y - q[size_t(i)].y;
      dx -= s.box_x * std::nearbyint(dx / s.box_x);
      dy -= s.box_y * std::nearbyint(dy / s.box_y);
      const double dz = q[size_t(j)].z - q[size_t(i)].z;
      best = std::min(best, dx * dx + dy * dy + dz * dz);
    }
  return best;
}
}    // namespace

TEST(Periodic, GridWrapsAndEachNeighbourOnce)
{
  const Scene s = periodic_scene();
  CellGrid g;
  g.setup(s);
  ASSERT_TRUE(g.periodic);
  EXPECT_EQ(g.nx, 4);
  EXPECT_EQ(g.ny, 5);
  EXPECT_DOUBLE_EQ(g.nx * g.cx, s.box_x);
  HugeVec<Particle> none;
  CellTiles old;
  g.grow(3, none, &old);
  // a corner cell: its 27 neighbours are 27 distinct cells, the wrapped ones with a shift of
  // one box length towards the corner's side
  std::vector<int> cells;
  int shifted = 0;
  g.each_image_neighbour(0, g.ny - 1, 1, [&](int c, double sx, double sy) {
    cells.push_back(c);
    shifted += sx != 0.0 || sy != 0.0;
    EXPECT_TRUE(sx == 0.0 || sx == -s.box_x);
    EXPECT_TRUE(sy == 0.0 || sy == s.box_y);
  });
  std::sort(cells.begin(), cells.end());
  EXPECT_EQ(std::unique(cells.begin(), cells.end()) - cells.begin(), 27);
  EXPECT_EQ(shifted, 15);    // 3 layers x (3 + 3 - 1) wrapped columns
  // the plane beyond an x face crossed from the last column: the first column, shifted
  int planes = 0;
  g.each_image_in_plane(g.nx - 1, 2, 1, 1, [&](int c, double sx, double sy) {
    int ix, iy, iz;
    g.tiles.coords(c, &ix, &iy, &iz);
    EXPECT_EQ(ix, 0);
    EXPECT_EQ(sx, s.box_x);
    EXPECT_EQ(sy, 0.0);
    ++planes;
  });
  EXPECT_EQ(planes, 9);
}

// Every pair event of the fast engine against a brute-force search over every pair and its nine
// images (the stored states are the fast engine's own, so the search sees the same numbers):
// no collision is missed or early, none across the box's sides either.
TEST(Periodic, NoOverlapsMomentumAndCrossings)
{
  Scene s = periodic_scene();
  Engine e(s);
  e.ride_u = 0.0;
  const int n = int(s.particles);
  double px0 = 0, py0 = 0;
  for (int i = 0; i < n; ++i) px0 += e.particles()[size_t(i)].vx, py0 += e.particles()[size_t(i)].vy;
  std::vector<double> x_prev(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) x_prev[size_t(i)] = e.particles()[size_t(i)].x;
  int wraps = 0;
  for (int chunk = 0; chunk < 200; ++chunk) {
    e.run_events(100);
    const double t = e.now();
    ASSERT_GT(min_pair_distance2(e, t), 1.0 - 1e-9) << "overlap at t = " << t;
    double px = 0, py = 0;
    for (int i = 0; i < n; ++i) {
      const Particle a = e.state_at(i, t);
      px += a.vx, py += a.vy;
      ASSERT_GE(a.x, -0.5 * s.box_x - 1e-9);
      ASSERT_LE(a.x, 0.5 * s.box_x + 1e-9);
      ASSERT_GE(a.y, -0.5 * s.box_y - 1e-9);
      ASSERT_LE(a.y, 0.5 * s.box_y + 1e-9);
      wraps += std::fabs(a.x - x_prev[size_t(i)]) > 0.5 * s.box_x;
      x_prev[size_t(i)] = a.x;
    }
    EXPECT_NEAR(px, px0, 1e-11);    // pairs conserve it, the base acts along z only
    EXPECT_NEAR(py, py0, 1e-11);
  }
  EXPECT_GT(wraps, 20);
  EXPECT_GT(e.collisions(), 5000u);
}

// The fast scheduler against a brute-force one over the pairs' images: the same collisions in
// the same order at the same times, to round-off (the fast engine moves a particle's stored state
// by a box length when it leaves the box, the reference keeps it unwrapped; in this elastic gas
// the difference grows from 1e-16 at collision 80 to 1e-12 at 280, so 250 are compared).
TEST(Periodic, MatchesBruteForceOverImages)
{
  const Scene s = elastic_periodic_scene(40, 5.0, 4.5);
  Engine fast(s);
  fast.ride_u = 0.0;
  fast.tuning.reorder_every = 0;
  const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
  std::vector<CollisionRec> flog, rlog;
  fast.hooks.on_collision = log_collision;
  fast.hooks.on_collision_ctx = &flog;
  while (flog.size() < 250) fast.run_events(1);
  fast.hooks.on_collision = nullptr;

  Engine ref(s, init);
  ref.ride_u = 0.0;
  ref.hooks.on_collision = log_collision;
  ref.hooks.on_collision_ctx = &rlog;
  const int n = int(init.size());
  double now = 0.0;
  while (rlog.size() < flog.size()) {
    double best = kInf, vb_best = 0;
    int type = 0, bi = -1, bj = -1;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j)
        for (int kx = -1; kx <= 1; ++kx)
          for (int ky = -1; ky <= 1; ++ky) {
            Particle b = ref.particles()[size_t(j)];
            b.x += kx * s.box_x;
            b.y += ky * s.box_y;
            const double tp = predict_pair(ref.particles()[size_t(i)], b, s.gravity);
            if (tp < best) best = tp, type = kPair, bi = i, bj = j;
          }
      double vb = 0;
      const double tb = ref.predict_base(i, &vb);
      if (tb < best) best = tb, type = kBase, bi = i, bj = -1, vb_best = vb;
    }
    ASSERT_LT(best, kInf);
    now = std::max(now, best);
    if (type == kPair)
      ref.apply_pair(bi, bj, now);
    else
      ref.apply_base(bi, now, vb_best);
  }
  ref.hooks.on_collision = nullptr;
  int pairs = 0;
  for (size_t k = 0; k < flog.size(); ++k) {
    ASSERT_EQ(flog[k].type, rlog[k].type) << "collision " << k;
    ASSERT_EQ(flog[k].i, rlog[k].i) << "collision " << k;
    ASSERT_EQ(flog[k].j, rlog[k].j) << "collision " << k;
    ASSERT_NEAR(flog[k].t, rlog[k].t, 1e-9 * (1.0 + rlog[k].t)) << "collision " << k;
    pairs += flog[k].type == kPair;
  }
  EXPECT_GT(pairs, 150);
}

// Elastic pairs and base, a resting base: the total energy stays constant to round-off; the
// ledger's channels close with no wall term.
TEST(Periodic, ElasticEnergyAndLedger)
{
  const Scene s = elastic_periodic_scene(80, 6.0, 6.0);
  Engine e(s);
  const double e0 = e.total_energy_at(0.0);
  e.run_events(30000);
  EXPECT_NEAR(e.total_energy_at(e.now()), e0, 1e-11 * e0);

  Scene d = periodic_scene(80, 6.0, 6.0);
  d.equilibrate = 5.0;
  d.average = 80.0;
  d.blocks = 4;
  Engine r(d);
  while (!r.run_until(1e9)) {
  }
  const Results R = r.results();
  EXPECT_EQ(R.n_wall, 0u);
  EXPECT_EQ(R.D_pw, 0.0);
  EXPECT_GT(R.n_pp, 10000u);
  EXPECT_LT(std::fabs(R.par_residual), 1e-12);
  EXPECT_LT(std::fabs(R.perp_residual), 1e-12);
}
