// The event calendar on its own (tools/edmd/calendar.h), against a sorted reference (std::set of
// (time, index)): the same pop order under every layout (one level, wide buckets with deferred
// insertion, two levels, extreme bucket widths that reach the slot chunks, a large heap and the
// overflow spills), with updates of popped and of arbitrary particles, events at infinity and
// rebuilds in the middle, as DynamO tests its sorters alone.
#include "calendar.h"

#include <gtest/gtest.h>

#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

using namespace granvib::edmd;

namespace {

struct Case {
  const char *name;
  double bucket_events;
  int coarse;
  bool wide, deferred;
};

class Harness {
public:
  Harness(int n, uint64_t seed, const Case &c) : sched_(size_t(n)), rng_(seed), c_(c)
  {
    for (int i = 0; i < n; ++i) set_time(i, draw(0.0));
    build();
  }
  void build()
  {
    Calendar::Layout l;
    l.bucket_events = c_.bucket_events;
    l.coarse = c_.coarse;
    l.wide = c_.wide;
    cal_.build(sched_.data(), int(sched_.size()), events_, now_, l);
  }
  // one step: the top must be the reference's first entry; the popped particle and (sometimes) a
  // partner get new events at or after now, as the engine's predictions do
  ::testing::AssertionResult step()
  {
    const int i = cal_.top([] {});
    if (ref_.empty()) {
      if (i == -1) return ::testing::AssertionSuccess();
      return ::testing::AssertionFailure() << "top " << i << " from an empty calendar";
    }
    const auto first = *ref_.begin();
    if (i != first.second)
      return ::testing::AssertionFailure()
             << "event " << events_ << ": top " << i << " at t = " << (i >= 0 ? time(i) : -1.0)
             << ", reference " << first.second << " at t = " << first.first;
    if (first.first < kInf) now_ = first.first;
    ++events_;
    update(i, draw(now_));
    if (U(rng_) < 0.5) {
      const int j = int(rng_() % sched_.size());
      update(j, draw(now_));
    }
    return ::testing::AssertionSuccess();
  }
  uint64_t events() const { return events_; }
  const Calendar &calendar() const { return cal_; }

private:
  double time(int i) const { return sched_[size_t(i)].ev.t; }
  // now + an exponential delay (mean 1 / N: about one event per unit of time per particle);
  // sometimes much later (the overflow slot and the coarse slots), sometimes exactly now (ties,
  // ordered by index), rarely never (infinity)
  double draw(double now)
  {
    const double u = U(rng_);
    if (u < 0.002) return kInf;
    if (u < 0.02) return now;
    const double mean = (u < 0.03 ? 50.0 : 1.0) / double(sched_.size());
    return now + std::exponential_distribution<double>(1.0 / mean)(rng_);
  }
  void set_time(int i, double t)
  {
    ref_.erase({time(i), i});
    sched_[size_t(i)].ev.t = t;
    sched_[size_t(i)].ev.cell = i;
    ref_.insert({t, i});
  }
  void update(int i, double t)
  {
    set_time(i, t);
    cal_.update(i, c_.deferred);
  }
  static double U(std::mt19937_64 &r) { return std::uniform_real_distribution<double>(0, 1)(r); }

  std::vector<Sched> sched_;
  std::set<std::pair<double, int>> ref_;
  std::mt19937_64 rng_;
  Case c_;
  Calendar cal_;
  double now_ = 0.0;
  uint64_t events_ = 0;
};

const Case kCases[] = {
    {"one level", 0.0, 0, false, false},
    {"one level, deferred", 0.0, 0, false, true},
    {"wide, deferred", 0.0, 0, true, true},
    {"two levels", 0.0, 8, true, true},
    {"two levels, default G", 0.0, -1, true, true},
    {"narrow buckets (overflow spills)", 0.01, 0, false, true},
    {"wide buckets (slot chunks, big heap)", 200.0, 0, false, false},
    {"two levels, wide buckets", 50.0, 8, true, true},
};

}    // namespace

TEST(Calendar, PopOrderMatchesSortedReference)
{
  for (const Case &c : kCases)
    for (int n : {1, 7, 300, 5000}) {
      Harness h(n, 12345 + uint64_t(n), c);
      for (int k = 0; k < 40000; ++k) ASSERT_TRUE(h.step()) << c.name << ", N = " << n;
    }
}

// Rebuilding (as a renumbering or a change of layout does) keeps the order
TEST(Calendar, RebuildsKeepTheOrder)
{
  for (const Case &c : kCases) {
    Harness h(2000, 777, c);
    for (int k = 0; k < 30000; ++k) {
      if (k % 4999 == 0) h.build();
      ASSERT_TRUE(h.step()) << c.name;
    }
  }
}

// The layouts the cases are meant to reach are reached (otherwise the cases above test less than
// they claim)
TEST(Calendar, CasesReachTheirPaths)
{
  const auto run = [](const Case &c, int n) {
    Harness h(n, 99, c);
    for (int k = 0; k < 40000; ++k) EXPECT_TRUE(h.step());
    return h.calendar().stats();
  };
  EXPECT_GT(run(kCases[5], 5000).spills, 10u);
  EXPECT_GT(run(kCases[6], 5000).slot_grows, 10u);
  EXPECT_GT(run(kCases[3], 5000).coarse_spills, 10u);
  EXPECT_GT(run(kCases[4], 5000).coarse_spills, 10u);
  EXPECT_GT(run(kCases[0], 5000).dead_entries, 10u);
}
