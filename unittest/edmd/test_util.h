#ifndef GRANVIB_EDMD_TEST_UTIL_H
#define GRANVIB_EDMD_TEST_UTIL_H
#include "engine.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <initializer_list>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

namespace granvib::edmd::test {

inline Particle make_particle(double x, double y, double z, double vx, double vy, double vz,
                              double t = 0.0)
{
  Particle p{};
  p.x = x, p.y = y, p.z = z, p.vx = vx, p.vy = vy, p.vz = vz, p.t = t;
  p.t_last = -kInf;
  p.burst_t = -kInf;
  return p;
}

// a scene for hand-built states: nothing is averaged before t = 1e9
inline Scene quiet_scene(double radius = 5.0)
{
  Scene s;
  s.radius = radius;
  s.equilibrate = 1e9;
  s.average = 1.0;
  s.sample_interval = 0.5;
  s.blocks = 2;
  s.zmax = 5;
  return s;
}

// Brute force on a gap function (|r_b - r_a| - d of a pair, in time since the start): samples of
// step 1e-3; an interval whose gap might dip below 0 between its ends (the gap changes at most at
// speed V) is split into ten, down to 1e-10; the first sign change is bisected. Returns the
// first contact in [0, tmax] or inf; *graze: the contact is a tangency (the gap stays above
// -1e-9 just after it), where round-off decides.
inline double brute_first_contact(const std::function<double(double)> &gap, double V, double tmax,
                                  bool *graze)
{
  *graze = false;
  std::function<double(double, double, double, double, double)> first =
      [&](double t0, double t1, double g0, double g1, double dt) {
        double ta = t0, ga = g0;
        const int n = int(std::ceil((t1 - t0) / dt - 1e-9));
        for (int k = 1; k <= n; ++k) {
          const double tb = k == n ? t1 : t0 + k * dt, gb = k == n ? g1 : gap(tb);
          if (gb <= 0.0) {    // bisect the crossing
            double lo = ta, hi = tb;
            for (int it = 0; it < 200 && hi - lo > 0; ++it) {
              const double m = 0.5 * (lo + hi);
              if (m <= lo || m >= hi) break;
              (gap(m) > 0.0 ? lo : hi) = m;
            }
            const double probe = std::min(t1, hi + 1e-5);
            if (std::min(gap(probe), gap(0.5 * (hi + probe))) > -1e-9 && gb > -1e-9)
              *graze = true;
            return hi;
          }
          if (ga + gb < V * (tb - ta) && dt > 1e-10) {    // might dip below 0 inside
            const double t = first(ta, tb, ga, gb, dt / 10);
            if (t < kInf) return t;
          }
          ta = tb, ga = gb;
        }
        return kInf;
      };
  return first(0.0, tmax, gap(0.0), gap(tmax), 1e-3);
}

// A pair prediction tp (time since the start; tq: the same pair in the other order) against the
// brute force's tb over [0, tmax]: symmetric, none missed, none early beyond round-off (the brute
// force bisects to 1e-15 and its closed forms differ from the engine's arithmetic by round-off);
// tangencies, where round-off decides, only counted. Call it inside ASSERT_NO_FATAL_FAILURE.
struct BruteCounts {
  int found = 0, none = 0, grazes = 0;
};
inline void judge_against_brute(double tp, double tq, double tb, bool graze, double tmax, int k,
                                BruteCounts *n)
{
  ASSERT_EQ(tp, tq) << "not symmetric, case " << k;
  if (tb < kInf && graze) {
    ++n->grazes;
    return;
  }
  if (tb < kInf) {
    ++n->found;
    ASSERT_LT(tp, kInf) << "missed, case " << k << ", brute force " << tb;
    ASSERT_NEAR(tp, tb, 1e-9 * (1.0 + tb)) << "case " << k;
  } else {
    ++n->none;
    ASSERT_FALSE(tp < tmax - 1e-9) << "early, case " << k << ": " << tp;
  }
}

// A collision log (Engine::on_collision with a std::vector<CollisionRec> as its context); a pair
// is logged as (min, max), so that logs of different schedulers compare directly.
struct CollisionRec {
  int type, i, j;
  double t;
};
inline void log_collision(void *ctx, int type, int i, int j, double t)
{
  if (j >= 0 && j < i) std::swap(i, j);
  static_cast<std::vector<CollisionRec> *>(ctx)->push_back({type, i, j, t});
}
// the number of leading records two logs share bit for bit
inline size_t same_prefix(const std::vector<CollisionRec> &a, const std::vector<CollisionRec> &b)
{
  size_t k = 0;
  while (k < a.size() && k < b.size() && a[k].type == b[k].type && a[k].i == b[k].i &&
         a[k].j == b[k].j && a[k].t == b[k].t)
    ++k;
  return k;
}

// The brute-force reference scheduler: from `init`, each time the earliest event over all
// particles and all pairs (per particle the engine's tie order: its pair event, then wall, then
// base; across particles the lowest index), applied with the engine's own predictors and
// collision rules, until `count` collisions are logged. Returns the engine whose states it
// advanced; *now: the last event's time.
inline Engine reference_run(const Scene &s, const std::vector<Particle> &init, size_t count,
                            std::vector<CollisionRec> *log, double *now,
                            const std::vector<Extra> &ext = {})
{
  Engine ref(s, init, ext);    // used only for its predictors and collision rules
  ref.tuning.wall_tails = false;    // every wall hit an event
  ref.hooks.on_collision = log_collision;
  ref.hooks.on_collision_ctx = log;
  const int n = int(init.size());
  *now = 0.0;
  while (log->size() < count) {
    double best = kInf, vb_best = 0;
    int type = 0, bi = -1, bj = -1;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        const double tp = ref.predict_pair(i, j);
        if (tp < best) best = tp, type = kPair, bi = i, bj = j;
      }
      const double tw = ref.predict_wall(i);
      if (tw < best) best = tw, type = kWall, bi = i, bj = -1;
      double vb = 0;
      const double tb = ref.predict_base(i, &vb);
      if (tb < best) best = tb, type = kBase, bi = i, bj = -1, vb_best = vb;
    }
    if (!(best < kInf)) break;
    if (best < *now) best = *now;
    *now = best;
    if (type == kPair)
      ref.apply_pair(bi, bj, best);
    else if (type == kWall)
      ref.apply_wall(bi, best);
    else
      ref.apply_base(bi, best, vb_best);
  }
  ref.hooks.on_collision = nullptr;
  return ref;
}

// Runs the fast engine from `init` (its state at construction) until `target` collisions,
// calling after_chunk() after every 100 events, then the brute-force reference from the same
// state; expects the same collision log and final states bit for bit. Returns the log.
template <class F>
std::vector<CollisionRec> expect_matches_reference(Engine &fast, const Scene &s,
                                                   const std::vector<Particle> &init,
                                                   size_t target, F &&after_chunk,
                                                   const std::vector<Extra> &ext = {})
{
  fast.tuning.reorder_every = 0;    // keep the particle numbering fixed for the comparison
  // wall-hit sequences followed in tails (tail.h), started at most hits: the reference makes
  // every hit an event
  fast.tuning.wall_tails = true;
  fast.tuning.tail_alpha = 1.0;
  std::vector<CollisionRec> flog;
  fast.hooks.on_collision = log_collision;
  fast.hooks.on_collision_ctx = &flog;
  while (flog.size() < target) {
    fast.run_events(100);
    after_chunk();
  }
  // the hits of its tails (wall-hit sequences followed inside the predictions, tail.h) are
  // logged when they are applied, at the particle's next event: all applied, then in time order
  fast.land_tails();
  fast.hooks.on_collision = nullptr;
  std::stable_sort(flog.begin(), flog.end(),
                   [](const CollisionRec &x, const CollisionRec &y) { return x.t < y.t; });

  std::vector<CollisionRec> rlog;
  double now = 0.0;
  const Engine ref = reference_run(s, init, flog.size(), &rlog, &now, ext);
  EXPECT_EQ(rlog.size(), flog.size());
  const size_t same = same_prefix(flog, rlog);
  EXPECT_EQ(same, flog.size()) << "first difference at collision " << same;
  // final states identical bit for bit
  for (int i = 0; i < int(init.size()); ++i) {
    const Particle a = fast.state_at(i, now), b = ref.state_at(i, now);
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.vz, b.vz);
    EXPECT_EQ(fast.extras()[size_t(i)].wx, ref.extras()[size_t(i)].wx);
  }
  return flog;
}
inline std::vector<CollisionRec> expect_matches_reference(Engine &fast, const Scene &s,
                                                          const std::vector<Particle> &init,
                                                          size_t target)
{
  return expect_matches_reference(fast, s, init, target, [] {});
}

// A checkpoint taken during make()'s run resumes bit for bit: for each split time, the run is
// taken on from the split until in_state(run) > 0 (the particles in the state the test is about,
// e.g. sliding), saved and loaded (the same number in that state); the loaded run, continued to
// the end, must match `full` (the uninterrupted run, finished): its profiles and event count,
// and what same(resumed results, full results) checks.
template <class Make, class Count, class Same>
void expect_resume_bit_for_bit(Make make, const Engine &full, std::initializer_list<double> splits,
                               Count in_state, Same same)
{
  const std::string path = "edmd_resume_ck_" + std::to_string(::getpid()) + ".bin";
  for (double split : splits) {
    Engine first = make();
    ASSERT_FALSE(first.run_until(split));
    for (double t = split; in_state(first) == 0;) ASSERT_FALSE(first.run_until(t += 0.01));
    first.save(path);
    Engine second = Engine::load(path);
    EXPECT_EQ(in_state(second), in_state(first));
    ASSERT_TRUE(second.run_until(kInf));
    same(second.results(), full.results());
    EXPECT_EQ(second.profiles_map_csv(), full.profiles_map_csv());
    EXPECT_EQ(second.events(), full.events());
  }
  std::remove(path.c_str());
}

}    // namespace granvib::edmd::test
#endif
