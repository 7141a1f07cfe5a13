// GRANVIB EDMD benchmark (not a test): events/s and collisions/s for the paper's N = 2100 scene
// at v_b = 1.57 and 15.7, and the cost per event for N = 700 ... 210000 (wider cylinders at the
// headline areal density, so the bed height stays the same).
//   granvib-edmd-bench [--repeat K] [--sizes 700,2100,21000,210000] [--measure T] [--warm T]
//                      [--reorder K] [--prefetch K] [--tail-alpha A] [--no-headline] [--no-strong]
//                      [--no-high] [--no-periodic] [--verbose]
// (--tail-alpha: Engine::Tuning::tail_alpha; 0 = no tails, every wall hit an event)
// (--no-strong: without the v_b = 15.7 headline case; --no-high: without the high flights, the
// headline base under gravity 0.01; --no-periodic: without the headline bed in a periodic box;
// --no-rough: without the rough (mu = 0.3, beta_0 = 0.4) and the bidisperse headline beds)
// Each case: equilibrate, then time run_until over `measure` simulated time units (includes the
// averaging bookkeeping: ledger, binning, sampling). Process CPU time; medians over K repeats
// (different seeds). Under `valgrind --tool=callgrind --collect-atstart=no` only the timed
// run_until calls are collected (instructions/event = Ir / the printed event count).
#include "engine.h"

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_TOGGLE_COLLECT
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

using namespace granvib::edmd;

namespace {
struct Sample {
  double eps, cps, ns_per_event, ns_per_coll, sim_per_s, events;
};

double g_reorder = 0;    // --reorder K: renumber every K N events (0 = engine default)
int g_prefetch = -1;     // --prefetch K: Engine::prefetch_depth (-1 = engine default)
double g_tail_alpha = -1;    // --tail-alpha A: Engine::Tuning::tail_alpha (0: no tails)
bool g_verbose = false;  // --verbose: one line per repeat

Sample run_case(Scene s, double warm, double measure)
{
  s.equilibrate = warm;
  s.average = measure * 1.5;
  s.sample_interval = 0.1;
  // on the heap, as in granvib-edmd
  auto ep = std::make_unique<Engine>(s);
  Engine &e = *ep;
  if (g_reorder > 0) e.tuning.reorder_every = uint64_t(g_reorder * double(s.particles));
  if (g_prefetch >= 0) e.tuning.prefetch_depth = g_prefetch;
  if (g_tail_alpha == 0) e.tuning.wall_tails = false;
  if (g_tail_alpha > 0) e.tuning.tail_alpha = g_tail_alpha;
  e.run_until(warm + 0.25 * measure);
  const uint64_t ev0 = e.events(), co0 = e.collisions();
  // process CPU time: less sensitive than wall time to the other jobs on this shared machine
  const std::clock_t c0 = std::clock();
  CALLGRIND_TOGGLE_COLLECT;
  e.run_until(warm + 1.25 * measure);
  CALLGRIND_TOGGLE_COLLECT;
  const double dt = double(std::clock() - c0) / CLOCKS_PER_SEC;
  const double ev = double(e.events() - ev0), co = double(e.collisions() - co0);
  if (g_verbose)
    std::printf("  seed %lld: %.0f events, %.0f collisions, %.4f s, %.1f ns/event, %.3e coll/s\n",
                (long long)s.seed, ev, co, dt, 1e9 * dt / ev, co / dt);
  return {ev / dt, co / dt, 1e9 * dt / ev, 1e9 * dt / co, measure / dt, ev};
}

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void report(const char *name, long long n, double vb, const std::vector<Sample> &ss)
{
  std::vector<double> a, b, c, d;
  double events = 0;
  for (const auto &x : ss) {
    a.push_back(x.eps);
    b.push_back(x.cps);
    c.push_back(x.ns_per_event);
    d.push_back(x.ns_per_coll);
    events += x.events;
  }
  std::printf("%-18s N=%-7lld v_b=%-5.3g events/s=%9.3e collisions/s=%9.3e ns/event=%7.1f "
              "ns/collision=%7.1f (median of %zu; best %.3e coll/s; %.0f events timed)\n",
              name, n, vb, median(a), median(b), median(c), median(d), ss.size(),
              *std::max_element(b.begin(), b.end()), events);
  std::fflush(stdout);
}
}    // namespace

int main(int argc, char **argv)
{
  int repeat = 3;
  double measure = 20.0, warm = 30.0;
  bool headline = true, strong = true, high = true, periodic = true, rough = true;
  std::vector<long long> sizes = {700, 2100, 21000, 210000};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc)
      repeat = std::atoi(argv[++i]);
    else if (a == "--measure" && i + 1 < argc)
      measure = std::atof(argv[++i]);
    else if (a == "--warm" && i + 1 < argc)
      warm = std::atof(argv[++i]);
    else if (a == "--reorder" && i + 1 < argc)
      g_reorder = std::atof(argv[++i]);
    else if (a == "--prefetch" && i + 1 < argc)
      g_prefetch = std::atoi(argv[++i]);
    else if (a == "--tail-alpha" && i + 1 < argc)
      g_tail_alpha = std::atof(argv[++i]);
    else if (a == "--verbose")
      g_verbose = true;
    else if (a == "--no-headline")
      headline = false;
    else if (a == "--no-strong")
      strong = false;
    else if (a == "--no-high")
      high = false;
    else if (a == "--no-periodic")
      periodic = false;
    else if (a == "--no-rough")
      rough = false;
    else if (a == "--sizes" && i + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++i]);
      std::string tok;
      while (std::getline(ss, tok, ',')) sizes.push_back(std::atoll(tok.c_str()));
    } else {
      std::fprintf(stderr,
                   "usage: %s [--repeat K] [--measure T] [--warm T] [--sizes a,b,c] "
                   "[--reorder K] [--prefetch K] [--tail-alpha A] [--no-headline] [--no-strong] "
                   "[--no-high] [--no-periodic] [--no-rough] [--verbose]\n",
                   argv[0]);
      return 2;
    }
  }
  Scene head;    // defaults = the paper's headline system
  head.tc = 1e-4;
  std::printf("# GRANVIB EDMD benchmark: headline scene (N=2100 R=14.5 A=0.348 c=0.91 c_w=0.68 "
              "c_b=0.88, [hard] tc=1e-4), one core\n");
  // one case: `rep` seeds of the headline scene as `edit` changes it, reported as one line
  const auto bench = [&](const char *name, long long n, double vb, int rep, double w, auto edit) {
    std::vector<Sample> ss;
    for (int k = 0; k < rep; ++k) {
      Scene s = head;
      s.seed = 1 + k;
      edit(s);
      ss.push_back(run_case(s, w, measure));
    }
    report(name, n, vb, ss);
  };
  if (headline) bench("headline", 2100, 1.57, repeat, 50.0, [](Scene &) {});
  if (headline && strong)
    bench("headline nu=11.3", 2100, 15.7, repeat, 50.0, [](Scene &s) {
      s.frequency = 11.3;
      s.zmax = 200;
    });
  if (headline && high)
    // high flights: the headline base under gravity 0.01 (v_b / g = 157: flights of ~300 time
    // units, ~340 base periods, up to ~120 d high)
    bench("high flights g=0.01", 2100, 1.57, repeat, 50.0, [](Scene &s) {
      s.gravity = 0.01;
      s.zmax = 500;
      s.dz = 2.0;
    });
  if (headline && periodic)
    // the headline bed in a box periodic in x and y of the cylinder's cross-section
    bench("periodic box", 2100, 1.57, repeat, 50.0, [](Scene &s) {
      s.geometry = "periodic";
      s.box_x = s.box_y = std::sqrt(granvib::kPi) * s.radius;
    });
  if (headline && rough) {
    // rough spheres (Walton: mu = 0.3, beta_0 = 0.4) on pairs, wall and base
    bench("rough mu=0.3 b0=0.4", 2100, 1.57, repeat, 50.0, [](Scene &s) {
      s.friction = s.wall_friction = s.base_friction = 0.3;
      s.tangential_restitution = s.wall_tangential_restitution = s.base_tangential_restitution = 0.4;
    });
    // bidisperse: a quarter of the spheres of diameter 1.5 (mass 3.375)
    bench("bidisperse d=1,1.5", 2100, 1.57, repeat, 50.0, [](Scene &s) {
      SpeciesKeys a, b;
      a.name = "small", a.count = 1575, a.diameter = 1.0, a.mass = 1.0;
      b.name = "large", b.count = 525, b.diameter = 1.5, b.mass = 3.375;
      s.species = {a, b};
    });
  }
  for (long long n : sizes)
    // one repeat for the largest (minutes each); the radius grows with sqrt(N): the same
    // particles per base area
    bench("width scaling", n, 1.57, n > 50000 ? 1 : repeat, warm, [n](Scene &s) {
      s.particles = n;
      s.radius = 14.5 * std::sqrt(double(n) / 2100.0);
    });
  return 0;
}
