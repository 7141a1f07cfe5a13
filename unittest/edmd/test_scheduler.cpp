// The fast scheduler (cells, event calendar, lazy invalidation) against a brute-force O(N^2)
// reference scheduler built from the same predictors and collision rules: same trajectory.
#include "test_util.h"

#include <algorithm>
#include <cstdio>
#include <gtest/gtest.h>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {
using Rec = CollisionRec;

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
  const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
  const std::vector<Rec> flog = expect_matches_reference(fast, s, init, 10000);
  int kinds[5] = {0, 0, 0, 0, 0};
  for (const Rec &r : flog) kinds[r.type]++;
  EXPECT_GT(kinds[kPair], 1000);
  EXPECT_GT(kinds[kWall], 100);
  EXPECT_GT(kinds[kBase], 100);
  // the pair memo decided stale events and cell crossings, and fell back to full scans, during
  // the comparison (so the reference checks those paths; doc/edmd.md "Pair memo")
  const Engine::SchedStats &st = fast.sched_stats();
  EXPECT_GT(st.stale_memo, 100u);
  EXPECT_GT(st.stale_rescan, 10u);
  EXPECT_GT(st.cross_memo, 1000u);
  EXPECT_GT(st.cross_rescan, 10u);
  EXPECT_GT(st.full_scans, st.stale_rescan + st.cross_rescan);
}

// Prefetch depth 2 (the default above N = 50000) also changes the calendar: insertions into later
// buckets are deferred by Engine::kPend insertions (q_defer), and removals may hit a pending entry.
// Same reference trajectory.
TEST(Scheduler, DeferredCalendarInsertionsMatchReference)
{
  const Scene s = scene50();
  Engine fast(s);
  fast.tuning.prefetch_depth = 2;
  const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
  expect_matches_reference(fast, s, init, 10000);
}

// The neighbour scan's screen runs four candidates at a time (AVX2) where the CPU has it; the
// scalar screen is the fallback. Both give the reference trajectory (the reference evaluates
// predict_pair, scalar), so each is checked here whatever the CPU (on one without AVX2 both
// runs take the scalar path).
TEST(Scheduler, ScalarAndVectorScreensMatchReference)
{
  const Scene s = scene50();
  for (const bool simd : {false, true}) {
    SCOPED_TRACE(simd ? "vector screen" : "scalar screen");
    Engine fast(s);
    fast.tuning.simd_scan = simd;
    const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
    expect_matches_reference(fast, s, init, 3000);
  }
}

// The calendar's slots hold particle indices and forget removals (lazy: an entry is live while
// the particle's qloc_ names the slot). Extreme bucket widths reach its rare paths: ~50 events a
// bucket fill slots into pool chunks and keep the whole system in the heap; ~0.002 send most
// events to the overflow slot and its re-spills. Same reference trajectory at depths 0 and 2.
TEST(Scheduler, ExtremeCalendarBucketsMatchReference)
{
  const Scene s = scene50();
  for (const double per_bucket : {50.0, 0.002})
    for (const int depth : {0, 2}) {
      SCOPED_TRACE(testing::Message() << "events per bucket " << per_bucket << ", depth " << depth);
      Engine fast(s);
      fast.tuning.prefetch_depth = depth;
      fast.tuning.bucket_events = per_bucket;
      fast.rebuild_calendar();
      const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
      expect_matches_reference(fast, s, init, 3000);
      const Engine::SchedStats &st = fast.sched_stats();
      EXPECT_GT(st.dead_entries, 500u);
      if (per_bucket > 1.0)
        EXPECT_GT(st.slot_grows, 100u);
      else
        EXPECT_GT(st.spills, 100u);
    }
}

// Two calendar levels (Engine::calendar_coarse; the default at depth 2 for large N): fine slots
// for the next buckets, coarse slots of G buckets beyond them, moved into the fine slots without
// reading the events (the bucket is in qloc_). Here G = 8 (16 fine and 8 coarse slots for 50
// particles), at the default bucket width and at the extreme ones above: ~50 events a bucket
// (slot chunks, the coarse slots' long lists), ~0.002 (overflow re-spills). Same reference
// trajectory at depths 0 and 2.
TEST(Scheduler, TwoLevelCalendarMatchesReference)
{
  const Scene s = scene50();
  for (const double per_bucket : {0.0, 50.0, 0.002})
    for (const int depth : {0, 2}) {
      SCOPED_TRACE(testing::Message() << "events per bucket " << per_bucket << ", depth " << depth);
      Engine fast(s);
      fast.tuning.prefetch_depth = depth;
      fast.tuning.bucket_events = per_bucket;
      fast.tuning.calendar_coarse = 8;
      fast.rebuild_calendar();
      const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
      expect_matches_reference(fast, s, init, 3000);
      const Engine::SchedStats &st = fast.sched_stats();
      EXPECT_GT(st.coarse_spills, 10u);    // 3000 events are 7.5 coarse slots at 50 a bucket
      EXPECT_GT(st.dead_entries, 100u);
      if (per_bucket > 1.0) {
        EXPECT_GT(st.slot_grows, 100u);
      } else if (per_bucket > 0.0) {
        EXPECT_GT(st.spills, 100u);
      }
    }
}

// Wide cells (a wide dilute cylinder caps the grid at 1024 columns: edge 2.5 d here) holding 13
// particles: still the reference trajectory, and a checkpoint continues it bit for bit.
TEST(Scheduler, CrowdedWideCellsMatchReference)
{
  Scene s = scene50();
  s.radius = 40.0;
  std::vector<Particle> init;
  const double z0 = -s.amplitude - 1.0 + 3.0 * (1.0 + 1e-9) + 0.1;    // all in cell layer 3
  for (int i = 0; i < 3; ++i)    // 9 + 4 centres in the cell x, y in [0, 2.5), mutual distance > 1
    for (int j = 0; j < 3; ++j)
      init.push_back(make_particle(0.05 + 1.2 * i, 0.05 + 1.2 * j, z0, 0.3 * (j - 1), 0.2 * i,
                                   0.1 * (i + j)));
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      init.push_back(
          make_particle(0.65 + 1.2 * i, 0.65 + 1.2 * j, z0 + 0.6, 0.1 * i, -0.2 * j, 0.5));
  Engine fast(s, init);
  expect_matches_reference(fast, s, init, 2000);
  const std::string path = "edmd_cells_test_" + std::to_string(::getpid()) + ".bin";
  fast.save(path);
  Engine back = Engine::load(path);
  std::remove(path.c_str());
  back.tuning.reorder_every = 0;    // as `fast` (renumbering is not part of the checkpoint)
  fast.run_events(5000);
  back.run_events(5000);
  for (int i = 0; i < int(init.size()); ++i) {
    EXPECT_EQ(fast.particles()[i].x, back.particles()[i].x);
    EXPECT_EQ(fast.particles()[i].vz, back.particles()[i].vz);
  }
}

// The tiled cell index (CellTiles): a bijection onto the padded grid, neighbour steps and the
// scans' cell enumerations (27 neighbours, the plane beyond a face) that agree with it
// everywhere, and the fewer head lines per 27-cell neighbourhood that it is for.
TEST(CellTiles, IndexStepsAndLines)
{
  for (const auto &[nx, ny] : std::vector<std::pair<int, int>>{
           {1, 1}, {2, 3}, {28, 28}, {29, 31}, {30, 30}, {61, 45}}) {
    SCOPED_TRACE(std::to_string(nx) + " x " + std::to_string(ny));
    const int layers = 4;    // iz = -1 .. 2
    const CellTiles t(nx, ny, layers);
    EXPECT_NE(t.stack % 1024, 0) << "a stack stride of a multiple of 4 kB";
    std::vector<char> used(t.ncells(), 0);
    for (int iz = -1; iz < layers - 1; ++iz)
      for (int iy = -1; iy <= ny; ++iy)
        for (int ix = -1; ix <= nx; ++ix) {
          const int c = t.cell_of(ix, iy, iz);
          ASSERT_GE(c, 0);
          ASSERT_LT(size_t(c), used.size());
          ASSERT_FALSE(used[size_t(c)]) << "two cells share the index " << c;
          used[size_t(c)] = 1;
          int jx, jy, jz;
          t.coords(c, &jx, &jy, &jz);
          ASSERT_EQ(jx, ix);
          ASSERT_EQ(jy, iy);
          ASSERT_EQ(jz, iz);
        }
    static constexpr int kStep[6][3] = {{-1, 0, 0}, {1, 0, 0},  {0, -1, 0},
                                        {0, 1, 0},  {0, 0, -1}, {0, 0, 1}};
    double lines = 0;
    int cells = 0, most = 0;
    for (int iz = 0; iz < layers - 2; ++iz)
      for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
          const int c = t.cell_of(ix, iy, iz);
          for (int f = 0; f < 6; ++f)
            ASSERT_EQ(c + t.face_offset(c, f),
                      t.cell_of(ix + kStep[f][0], iy + kStep[f][1], iz + kStep[f][2]))
                << "cell " << ix << " " << iy << " " << iz << " face " << f;
          std::vector<int> seen, want, got;    // 64-byte lines of int32 heads; scan order
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                want.push_back(t.cell_of(ix + dx, iy + dy, iz + dz));
                const int line = want.back() / 16;
                // the three layers of a column: adjacent lines
                ASSERT_EQ(line, t.cell_of(ix + dx, iy + dy, iz - 1) / 16 + dz + 1);
                if (std::find(seen.begin(), seen.end(), line) == seen.end()) seen.push_back(line);
              }
          t.each_neighbour(c, [&](int k) { got.push_back(k); });
          ASSERT_EQ(got, want) << "neighbours of " << ix << " " << iy << " " << iz;
          // the plane beyond each face, in the scan order z, y, x of the cells it holds
          for (int f = 0; f < 6; ++f) {
            const int *s = kStep[f];
            want.clear();
            got.clear();
            for (int dz = -1; dz <= 1; ++dz)
              for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                  // the cells one step beyond the face: along its normal only that step
                  if ((s[0] && dx) || (s[1] && dy) || (s[2] && dz)) continue;
                  want.push_back(t.cell_of(ix + (s[0] ? s[0] : dx), iy + (s[1] ? s[1] : dy),
                                           iz + (s[2] ? s[2] : dz)));
                }
            ASSERT_EQ(want.size(), 9u);
            t.each_in_plane(c, f, [&](int k) { got.push_back(k); });
            ASSERT_EQ(got, want) << "plane beyond face " << f << " of " << ix << " " << iy << " "
                                 << iz;
          }
          lines += double(seen.size());
          most = std::max(most, int(seen.size()));
          ++cells;
        }
    EXPECT_LE(most, 12);
    // 6.75 on average over a grid of whole tiles; rows along x would give about 10.1
    if (nx >= 28) {
      EXPECT_LT(lines / cells, 7.0);
    }
  }
}
