// The fast scheduler (cells, tournament tree, lazy invalidation) against a brute-force O(N^2)
// reference scheduler built from the same predictors and collision rules: same trajectory.
#include "test_util.h"

#include <gtest/gtest.h>
#include <vector>

using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {
struct Rec {
  int type, i, j;
  double t;
};
void logger(void *ctx, int type, int i, int j, double t)
{
  if (j >= 0 && j < i) std::swap(i, j);
  static_cast<std::vector<Rec> *>(ctx)->push_back({type, i, j, t});
}

Scene scene50()
{
  Scene s;
  s.particles = 50;
  s.radius = 2.5;
  s.wall_restitution = 0.9;
  s.seed = 99;
  s.temperature = 1.0;
  s.equilibrate = 1e9;    // nothing global happens during the comparison
  s.average = 1.0;
  s.tc = 1e-3;
  s.zmax = 5;
  return s;
}
}    // namespace

TEST(Scheduler, FastMatchesBruteForceReference)
{
  const Scene s = scene50();
  Engine fast(s);
  fast.reorder_every = 0;    // keep the particle numbering fixed for the comparison
  const std::vector<Particle> init = fast.particles();
  std::vector<Rec> flog;
  fast.on_collision = logger;
  fast.on_collision_ctx = &flog;
  const size_t target = 10000;
  while (flog.size() < target) fast.run_events(100);

  Engine ref(s, init);    // used only for its predictors and collision rules
  std::vector<Rec> rlog;
  ref.on_collision = logger;
  ref.on_collision_ctx = &rlog;
  const int n = int(init.size());
  double now = 0.0;
  while (rlog.size() < flog.size()) {
    double best = kInf, vb_best = 0;
    int type = 0, bi = -1, bj = -1;
    for (int i = 0; i < n; ++i) {
      const double tw = ref.predict_wall(i);
      if (tw < best) best = tw, type = kWall, bi = i, bj = -1;
      double vb = 0;
      const double tb = ref.predict_base(i, &vb);
      if (tb < best) best = tb, type = kBase, bi = i, bj = -1, vb_best = vb;
      for (int j = i + 1; j < n; ++j) {
        const double tp = ref.predict_pair(i, j);
        if (tp < best) best = tp, type = kPair, bi = i, bj = j;
      }
    }
    ASSERT_LT(best, kInf);
    if (best < now) best = now;
    now = best;
    if (type == kPair)
      ref.apply_pair(bi, bj, now);
    else if (type == kWall)
      ref.apply_wall(bi, now);
    else
      ref.apply_base(bi, now, vb_best);
  }
  size_t same = 0;
  for (; same < flog.size(); ++same) {
    const Rec &a = flog[same], &b = rlog[same];
    if (a.type != b.type || a.i != b.i || a.j != b.j || a.t != b.t) break;
  }
  EXPECT_EQ(same, flog.size()) << "first difference at collision " << same << ": fast ("
                               << flog[same].type << "," << flog[same].i << "," << flog[same].j
                               << "," << flog[same].t << ") ref (" << rlog[same].type << ","
                               << rlog[same].i << "," << rlog[same].j << "," << rlog[same].t
                               << ")";
  int kinds[5] = {0, 0, 0, 0, 0};
  for (const Rec &r : flog) kinds[r.type]++;
  EXPECT_GT(kinds[kPair], 1000);
  EXPECT_GT(kinds[kWall], 100);
  EXPECT_GT(kinds[kBase], 100);
  // final states identical bit for bit
  for (int i = 0; i < n; ++i) {
    const Particle a = fast.state_at(i, now), b = ref.state_at(i, now);
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.vz, b.vz);
  }
}
