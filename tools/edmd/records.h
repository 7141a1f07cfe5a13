// GRANVIB EDMD: the records the engine's parts share: a particle's stored state, its predicted
// event and pair memo, the wall/base prediction cache, compensated sums, ballistic flight and
// the memory helpers (huge-page arrays, a prefetch the optimiser keeps).
//
// Units d = m = 1, lengths in d, times in sqrt(d/g) when gravity = 1. z is measured from the mean
// base height; a particle touches the base when its centre is at z_b + 1/2 and the wall when its
// centre is at r = R - 1/2.
#ifndef GRANVIB_EDMD_RECORDS_H
#define GRANVIB_EDMD_RECORDS_H

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <vector>

namespace granvib::edmd {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Memory for the large per-particle and per-cell arrays: blocks of 2 MB and more are 2 MB
// aligned and advised as transparent huge pages (Linux, THP mode "madvise" or "always"), so that
// the random accesses of a large bed (N = 210000: ~60 MB) walk fewer page tables; smaller blocks
// are 64-byte aligned. Freed with std::free.
void *huge_alloc(size_t bytes);
template <class T> struct HugeAlloc {
  using value_type = T;
  HugeAlloc() = default;
  template <class U> HugeAlloc(const HugeAlloc<U> &) {}
  T *allocate(size_t n) { return static_cast<T *>(huge_alloc(n * sizeof(T))); }
  void deallocate(T *p, size_t) { std::free(p); }
  bool operator==(const HugeAlloc &) const { return true; }
  bool operator!=(const HugeAlloc &) const { return false; }
};
template <class T> using HugeVec = std::vector<T, HugeAlloc<T>>;

enum EventType : int32_t { kNone = 0, kPair = 1, kWall = 2, kBase = 3, kCell = 4 };

struct alignas(64) Particle {
  // hot part (one cache line): read by every pair prediction
  double x, y, z, vx, vy, vz;    // state at time t
  double t;                      // time of the stored state
  uint32_t count;                // collision counter (low kCountBits; invalidates partners'
                                 // predictions) and state flags (the bits above: kStateFlags)
  int32_t next;                  // next member of the particle's cell list (-1: last)
  // cold part
  double t_last;                 // TC model clock: time of the last pair collision (per-kind
                                 // clocks) or of the last collision of any kind (shared)
  double t_wall, t_base;         // per-kind TC clocks of wall and base collisions
  int32_t ix, iy, iz;            // cell coordinates
  int32_t cell;                  // linear cell index
  // collapse detector: collisions in the current burst window
  double burst_t;
  uint32_t burst_n;
  uint32_t id;    // its index in the initial state (kept through renumbering; snapshots' id - 1)
  // riding on the base (slide.h): from when its base work is not booked yet
  double ride_t;
};
static_assert(sizeof(Particle) == 128, "Particle: a hot and a cold cache line");

// What a particle carries beyond a smooth unit sphere, beside it in Engine's array of them
// (renumbered with the particles, checkpointed): its spin (constant between collisions: no
// torque acts in flight) and its species (its radius kept here too, for the neighbour scans of
// a polydisperse bed). Read only by rough collisions, polydisperse predictions and the outputs.
struct Extra {
  double wx = 0.0, wy = 0.0, wz = 0.0;    // angular velocity
  double r = 0.5;                         // radius
  int32_t species = 0;                    // index into Scene::species (0 without [[species]])
  int32_t pad = 0;
};
static_assert(sizeof(Extra) == 40, "Extra: spin, radius, species");

// A species' constants: radius, mass, moment of inertia ([particle] inertia m r^2)
struct Kind {
  double r = 0.5, m = 1.0, I = 0.1;
};

// Particle::count holds the collision counter in its low kCountBits bits and the state flags
// (sliding, riding, in a tail: slide.h, tail.h) in the bits above, so that every prediction
// reads both in its one hot line and a flag change (always at a collision) also invalidates the
// partners' predictions. The counter advances only through bump, which wraps within its bits
// (after 2^29 collisions it starts again at 0; a partner's stored counter could match again only
// if the particle collided 2^29 times while the prediction waited) and never touches a flag.
constexpr int kCountBits = 29;
constexpr uint32_t kCountMask = (uint32_t(1) << kCountBits) - 1u;
constexpr uint32_t kStateFlags = ~kCountMask;
inline uint32_t collisions_of(const Particle &a) { return a.count & kCountMask; }
inline void bump(Particle &a) { a.count = (a.count & kStateFlags) | ((a.count + 1u) & kCountMask); }

// (a base event's base velocity is the particle's wall/base cache entry vb, SingleCache)
struct Event {
  double t = kInf;
  int32_t type = kNone;
  int32_t partner = -1;       // pair partner or cell face (0..5)
  uint32_t pcount = 0;        // partner's counter at prediction
  int32_t cell = -1;          // the particle's cell at prediction (prefetching only)
};
static_assert(sizeof(Event) == 24, "Event: 24 bytes, so that it shares a line with the memo");

// The best two pair events of the particle's neighbour scans since its last collision (the
// full scan after it, and the 9-cell scans of its cell crossings), with the horizon h: every
// other pair of those scans whose partner has not collided since collides at t >= h (a partner
// that has collided since holds its own prediction of the pair: it scanned the particle then).
// So after a stale event or a cell crossing the particle's next pair event is the first stored
// entry whose partner still has the stored counter, as long as the event chosen is <= h;
// otherwise the 27 cells are scanned again. Entries are sorted (t1 <= t2); k = -1 is empty.
struct PairMemo {
  double t1, t2, h;
  int32_t k1, k2;
  uint32_t c1, c2;
};
constexpr PairMemo kNoMemo{kInf, kInf, -kInf, -1, -1, 0, 0};

// A particle's scheduling record: its event and its pair memo, one cache line (they are read
// and written together: every prediction ends in Engine::finish_memo, which writes both)
struct alignas(64) Sched {
  Event ev;
  PairMemo memo;
};
static_assert(sizeof(Sched) == 64, "Sched: one cache line");

// Wall and base predictions depend only on the particle's own trajectory: cached until its next
// collision (recomputing them gives the same bits, so the cache is not checkpointed). The base
// contact is computed lazily: ts (when the particle first descends to the top of the base's
// range, z = A + 1/2, a lower bound of the contact) is cheap; the exact tb only when ts is not
// later than the particle's other candidate events (tb = inf until then). tw = NaN marks an
// invalid entry.
struct SingleCache {
  double tw, tb, vb, ts;
};
constexpr SingleCache kNoSingles{kNaN, kInf, 0, 0};

// Thrown when the trajectory collapses with tc = 0.
struct CollapseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Neumaier-compensated sum
struct KSum {
  double s = 0.0, c = 0.0;
  void add(double x)
  {
    const double t = s + x;
    if (std::fabs(s) >= std::fabs(x))
      c += (s - t) + x;
    else
      c += (x - t) + s;
    s = t;
  }
  double value() const { return s + c; }
};

// ballistic free flight of a lazily stored particle to time t (the one form of this arithmetic:
// advance, state_at and sampling give the same bits)
struct Motion {
  double x, y, z, vx, vy, vz;
};
inline Motion motion_at(const Particle &q, double t, double g)
{
  const double d = t - q.t;
  return {q.x + q.vx * d, q.y + q.vy * d, q.z + (q.vz * d - 0.5 * g * d * d),
          q.vx,           q.vy,           q.vz - g * d};
}
inline void set_motion(Particle &a, const Motion &m, double t)
{
  a.x = m.x, a.y = m.y, a.z = m.z, a.vx = m.vx, a.vy = m.vy, a.vz = m.vz;
  a.t = t;
}
inline void advance(Particle &a, double t, double g) { set_motion(a, motion_at(a, t, g), t); }

// A prefetch the optimiser keeps: gcc 12 deletes __builtin_prefetch inside loops that have no
// other effect (a loop of prefetches counts as side-effect free and is removed at -O2); a
// volatile asm is always emitted. Diagnostics only: built with -DGRANVIB_PREFETCH_AS_LOAD a
// prefetch is a one-byte load, so that a cache simulation (bench/edmd/cache_lines.py, which
// ignores prefetches) counts the lines the prefetches bring in on their own source lines and
// leaves to the other loads only the misses no prefetch covered.
inline void prefetch(const void *p)
{
#if defined(GRANVIB_PREFETCH_AS_LOAD) && (defined(__x86_64__) || defined(__i386__))
  asm volatile("movb %0, %%al" : : "m"(*static_cast<const char *>(p)) : "al");
#elif defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char *>(p)));
#else
  __builtin_prefetch(p);
#endif
}

}    // namespace granvib::edmd

#endif
