// The machine's memory hierarchy as the EDMD engine sees it: the latency of a random dependent
// load (pointer chase over one random cycle of 64-byte lines) against the working-set size, and
// the throughput of K independent chases at once (memory-level parallelism). The arrays are 2 MB
// aligned and advised as huge pages, as the engine's (huge_alloc), so page walks are not
// measured. It explains the cost per event at large N (doc/performance.md). Then the engine's
// own pattern: bursts of software prefetches
// (prefetcht0 on x86) of lines at random places, one at a time or in groups of g adjacent
// lines (g = 2, 3, 4: a particle's hot and cold lines, a stack of cell heads), each burst
// timed by itself; so the cost of a line that is fetched next to another can be compared with
// one that is not.
//
//   granvib-memlat [--sizes 1,2,4,6,8,16,32,64] [--chains 1,2,4,8,16,32] [--loads M]
//                  [--burst LINES]
//
// Output: one line per size (ns per dependent load), then one line per chain count at the
// largest size (ns per line with K chases in flight), then one line per group size g (ns per
// burst of LINES lines and per group of g lines; LINES below 4: no burst test).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <vector>
#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace {
std::vector<long> parse_list(const char *s)
{
  std::vector<long> v;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) v.push_back(std::atol(tok.c_str()));
  return v;
}

struct Chase {
  uint64_t *a = nullptr;
  size_t lines = 0;
  std::vector<size_t> order;    // the cycle: line order[k] points to line order[k + 1]
  explicit Chase(size_t bytes)
  {
    constexpr size_t kHuge = size_t(2) << 20;
    lines = bytes / 64;
    const size_t size = (lines * 64 + kHuge - 1) / kHuge * kHuge;
    a = static_cast<uint64_t *>(std::aligned_alloc(kHuge, size));
    if (!a) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    madvise(a, size, MADV_HUGEPAGE);
#endif
    std::memset(a, 0, size);
    order.resize(lines);
    for (size_t k = 0; k < lines; ++k) order[k] = k;
    std::mt19937_64 rng(1);
    for (size_t k = lines - 1; k > 0; --k) std::swap(order[k], order[rng() % (k + 1)]);
    for (size_t k = 0; k < lines; ++k) a[order[k] * 8] = order[(k + 1) % lines] * 8;
  }
  ~Chase() { std::free(a); }
  Chase(const Chase &) = delete;
  Chase &operator=(const Chase &) = delete;
  // ns per load with `chains` chases interleaved, `loads` loads in all
  double run(int chains, long loads) const
  {
    std::vector<size_t> p(static_cast<size_t>(chains));
    for (int k = 0; k < chains; ++k) p[size_t(k)] = order[lines / size_t(chains) * size_t(k)] * 8;
    const long iters = loads / chains;
    const auto t0 = std::chrono::steady_clock::now();
    for (long it = 0; it < iters; ++it)
      for (int k = 0; k < chains; ++k) p[size_t(k)] = a[p[size_t(k)]];
    const auto t1 = std::chrono::steady_clock::now();
    size_t sink = 0;
    for (size_t v : p) sink += v;
    if (sink == size_t(-1)) std::puts("");    // keeps the loads
    return std::chrono::duration<double, std::nano>(t1 - t0).count() / double(iters * chains);
  }
  // median ns to issue one burst of prefetches of `count` lines in groups of g adjacent ones
  // at random places (the bursts of 200 rounds; the lines are drawn afresh each round, so that
  // the burst finds few of them in the caches)
  double burst(int count, int g) const
  {
    std::mt19937_64 rng(uint64_t(count) * 7 + uint64_t(g));
    std::vector<double> t;
    std::vector<size_t> at(size_t(count / g));
    for (int round = 0; round < 200; ++round) {
      for (size_t &x : at) x = rng() % (lines - size_t(g)) * 8;
      const auto t0 = std::chrono::steady_clock::now();
      for (size_t x : at)
        for (int k = 0; k < g; ++k) prefetch(a + x + size_t(k) * 8);
      const auto t1 = std::chrono::steady_clock::now();
      t.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
      // let the burst complete before the next one (its misses would crowd the next)
      volatile uint64_t sink = 0;
      for (int k = 0; k < 20000; ++k) sink = sink + uint64_t(k);
    }
    std::nth_element(t.begin(), t.begin() + long(t.size() / 2), t.end());
    return t[t.size() / 2];
  }
  static void prefetch(const void *p)
  {
#if defined(__x86_64__) || defined(__i386__)
    asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char *>(p)));
#else
    __builtin_prefetch(p);
#endif
  }
};
}    // namespace

int main(int argc, char **argv)
{
  std::vector<long> sizes = {1, 2, 4, 6, 8, 16, 32, 64}, chains = {1, 2, 4, 8, 16, 32};
  long loads = 20000000, burst = 192;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sizes" && i + 1 < argc)
      sizes = parse_list(argv[++i]);
    else if (a == "--chains" && i + 1 < argc)
      chains = parse_list(argv[++i]);
    else if (a == "--loads" && i + 1 < argc)
      loads = std::atol(argv[++i]);
    else if (a == "--burst" && i + 1 < argc)
      burst = std::atol(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: %s [--sizes MB,...] [--chains K,...] [--loads M] [--burst LINES]\n",
                   argv[0]);
      return 2;
    }
  }
  if (sizes.empty() || loads < 1) return 2;
  std::printf("# random dependent loads (one chase), huge pages advised\n");
  long largest = 0;
  for (long mb : sizes) {
    if (mb < 1) continue;
    largest = std::max(largest, mb);
    const Chase c(size_t(mb) << 20);
    c.run(1, loads / 10);    // warm
    std::printf("size %4ld MB: %7.1f ns/load\n", mb, c.run(1, loads));
  }
  std::printf("# %ld MB, K independent chases at once\n", largest);
  const Chase c(size_t(largest) << 20);
  c.run(1, loads / 10);
  for (long k : chains)
    if (k >= 1 && k <= 256) std::printf("chains %3ld: %7.2f ns/line\n", k, c.run(int(k), loads));
  if (burst >= 4) {
    std::printf(
        "# %ld MB, a burst of %ld prefetched lines in groups of g adjacent ones (median of 200)\n",
        largest, burst);
    for (int g = 1; g <= 4; ++g) {
      const long groups = burst / g;
      const double ns = c.burst(int(groups * g), g);
      std::printf("group %d: %8.1f ns/burst %6.2f ns/line %6.2f ns/group\n", g, ns,
                  ns / double(groups * g), ns / double(groups));
    }
  }
  return 0;
}
