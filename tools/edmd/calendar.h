// GRANVIB EDMD: the event calendar (after Smallenburg's EDMD). It orders the particles by their
// events' (time, index), read from the particles' scheduling records (Sched); it holds no times
// of its own outside the heap. Pop order = (time, index) order, the same as any exact priority
// queue, so its structure (and bucket width) is not part of the state (not checkpointed).
//
// Bucket b = floor(t / w) of width w; events in buckets cur+1 .. cur+nb-1 are listed in slot
// b mod nb, later ones in an overflow slot (slot nb, re-spilled every nb buckets); events with
// b <= cur are in a binary heap ordered by (time, index). A slot is a 64-byte record of particle
// indices (more in chunks from a pool when it fills), appended to and never searched: removal is
// lazy. loc(i) says where i's one live event is (a slot, -2 heap, -3 pending, -1 none); an entry
// k of slot s is live iff loc(k) == s (so a dead entry, or a second entry of k in s, is skipped
// when the slot is taken). The time is read from the record when an entry moves into the heap.
//
// Two levels (coarse = G, a power of two >= 8): nb = 2 G fine slots hold the buckets cur + 1 ..
// fend - 1 (fend a multiple of G), nc coarse slots (records nb + 1 ...) the next nc G buckets; a
// coarse entry's loc is nb + 1 + its bucket mod nc G, so that its fine slot is known without its
// event, and a coarse slot moves into the fine slots without reading any event. An insertion
// then stores into one of nb / G records instead of reading a random one of nb.
//
// Deferred insertion (defer): an event for a later bucket is queued into its slot kPend
// insertions later, and its slot record is prefetched now (the record is a miss at large N, and
// the time is known only when the prediction ends). The pending events all lie in buckets after
// the current one, so they cannot be the next event while the heap is not empty; they are queued
// before the calendar moves on.
#ifndef GRANVIB_EDMD_CALENDAR_H
#define GRANVIB_EDMD_CALENDAR_H

#include "records.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace granvib::edmd {

class Calendar {
public:
  struct Stats {
    uint64_t slot_grows = 0;       // a full slot moved into a pool chunk
    uint64_t spills = 0;           // overflow slot re-spilled
    uint64_t coarse_spills = 0;    // a coarse slot moved into the fine slots
    uint64_t dead_entries = 0;     // dead entries skipped (lazy removal)
  };
  // How the calendar is laid out (speed only: any values give the same pop order).
  struct Layout {
    // mean events popped per bucket (0 = the default: kQueuePerBucket, kQueuePerBucketDeep when
    // `wide`)
    double bucket_events = 0.0;
    // levels: 0 = one, G = two (a power of two >= 8), -1 = two with kCoarseBuckets when `wide`
    // and there are at least kCoarseMin coarse slots, else one
    int coarse = -1;
    // wide buckets, no slot cap, two levels by default (prefetch depth 2: data beyond the caches)
    bool wide = false;
  };
  static constexpr int kSlotEntries = 14;
  struct alignas(64) QSlot {
    int32_t n, more;    // entries here; the next chunk (pool index, -1: none)
    int32_t e[kSlotEntries];
  };
  static_assert(sizeof(QSlot) == 64, "QSlot: one cache line");
  struct HeapEntry {
    double t;
    int32_t i, cell;    // particle, its cell at prediction (prefetching)
  };

  // (Re)build from the events of the n records at sched (kept: read until the next build). The
  // bucket width gives about `bucket_events` events per bucket at the event rate since the last
  // build (events processed in all, now), or, at the first build, N / the mean time to the next
  // event.
  void build(const Sched *sched, int n, uint64_t events, double now, const Layout &layout);
  bool built() const { return built_; }
  // (re)queue i's event (deferred: see above)
  void update(int i, bool deferred)
  {
    if (!built_) return;    // during construction
    remove(i);
    if (deferred)
      defer(i);
    else
      insert(i);
  }
  void insert(int i);
  void remove(int i);
  // The particle with the earliest (time, index) event, -1 if none; on_bucket() is called each
  // time the calendar enters a new bucket.
  template <class F> int top(F &&on_bucket);
  // every heap entry's cell, for a renumbering of the cells: f(int32_t &cell)
  template <class F> void each_heap_cell(F f)
  {
    for (auto &e : heap_) f(e.cell);
  }
  const Stats &stats() const { return stats_; }

  // read-only views for prefetching
  int64_t cur() const { return cur_; }
  int slots() const { return nb_; }    // fine slots (a power of two)
  const QSlot &slot(int s) const { return slot_[size_t(s)]; }
  int32_t loc(int i) const { return loc_[size_t(i)]; }
  const int32_t *loc_ptr(int i) const { return &loc_[size_t(i)]; }
  const std::vector<HeapEntry> &heap() const { return heap_; }

private:
  static bool less(double ta, int ia, double tb, int ib)
  {
    return ta < tb || (ta == tb && ia < ib);
  }
  void heap_up(int k);
  void heap_down(int k);
  void insert_two(int i, double x);
  void push(int s, int32_t &n, int i);
  void append(int s, int i) { push(s, slot_[size_t(s)].n, i); }
  void grow(int s);
  void take(int s);     // slot s's live events into the heap, then clear
  void clear(int s);    // empty slot s: its chunks back to the pool
  template <class F> void each(int s, F f) const;
  void defer(int i);
  void flush();
  void spill();
  void spill_coarse();
  // only the overflow slot (far future) is left: to its earliest bucket. Returns -1 when it
  // holds no live event, 1 when its events (all at infinity) went into the heap, else 0.
  int jump();

  const Sched *ev_ = nullptr;
  Stats stats_;
  std::vector<HeapEntry> heap_;
  HugeVec<QSlot> slot_, pool_;
  int32_t free_ = -1;    // free chunks of pool_, linked by more
  HugeVec<int32_t> loc_;
  static constexpr int kPend = 8;    // deferred insertions, a FIFO ring; -1: removed
  int32_t pend_[kPend] = {};
  int pend_n_ = 0, pend_head_ = 0;
  int64_t cur_ = 0, inlists_ = 0;
  int nb_ = 1;
  int gbits_ = 0, nc_ = 0;    // two levels: log2 G and the coarse slots (nc_ = 0: one level)
  int64_t fend_ = 0, spill_mask_ = 0;    // spill_mask_: the overflow re-spill period - 1
  std::vector<int32_t> spill_;    // spill_coarse: the coarse slot's entries
  std::vector<int32_t> cn_;       // coarse records' entry counts (their n is set at a spill)
  double inv_w_ = 1.0;
  bool built_ = false;
  uint64_t events0_ = 0;
  double t0_ = 0.0;
};

inline void Calendar::heap_up(int k)
{
  const HeapEntry e = heap_[size_t(k)];
  while (k > 0) {
    const int p = (k - 1) >> 1;
    if (!less(e.t, e.i, heap_[size_t(p)].t, heap_[size_t(p)].i)) break;
    heap_[size_t(k)] = heap_[size_t(p)];
    k = p;
  }
  heap_[size_t(k)] = e;
}

inline void Calendar::heap_down(int k)
{
  const HeapEntry e = heap_[size_t(k)];
  const int n = int(heap_.size());
  for (;;) {
    int c = 2 * k + 1;
    if (c >= n) break;
    if (c + 1 < n && less(heap_[size_t(c + 1)].t, heap_[size_t(c + 1)].i, heap_[size_t(c)].t,
                          heap_[size_t(c)].i))
      ++c;
    if (!less(heap_[size_t(c)].t, heap_[size_t(c)].i, e.t, e.i)) break;
    heap_[size_t(k)] = heap_[size_t(c)];
    k = c;
  }
  heap_[size_t(k)] = e;
}

// append i to record s, whose entry count is n (the record's own, or a coarse record's cn_)
inline void Calendar::push(int s, int32_t &n, int i)
{
  QSlot &b = slot_[size_t(s)];
  if (n == kSlotEntries) {
    b.n = n;    // grow moves the record's entries
    grow(s);
    n = 0;
  }
  b.e[n++] = i;
}

inline void Calendar::insert(int i)
{
  const double t = ev_[i].ev.t;
  const double x = t * inv_w_;    // bucket floor(x), monotonic in t
  if (x < double(cur_ + 1)) {
    loc_[size_t(i)] = -2;
    heap_.push_back(HeapEntry{t, i, ev_[i].ev.cell});
    heap_up(int(heap_.size()) - 1);
    return;
  }
  if (nc_ > 0) {
    insert_two(i, x);
    return;
  }
  int s;
  if (x < double(cur_ + nb_)) {
    s = int(int64_t(x) & (nb_ - 1));
    ++inlists_;
  } else {
    s = nb_;    // overflow
  }
  append(s, i);
  loc_[size_t(i)] = s;
}

inline void Calendar::remove(int i)
{
  const int s = loc_[size_t(i)];
  if (s == -2) {
    // the heap holds the current bucket's few events (most often i is the top: just popped)
    int k = 0;
    while (heap_[size_t(k)].i != i) ++k;
    const HeapEntry last = heap_.back();
    heap_.pop_back();
    if (k < int(heap_.size())) {
      heap_[size_t(k)] = last;
      heap_up(k);
      heap_down(k);
    }
  } else if (s == -3) {
    for (int k = 0; k < pend_n_; ++k) {
      int32_t &o = pend_[(pend_head_ + k) & (kPend - 1)];
      if (o == i) o = -1;
    }
  } else if (s >= 0 && s != nb_) {
    --inlists_;    // its entry stays, dead (lazy removal)
  }
  loc_[size_t(i)] = -1;
}

template <class F> void Calendar::each(int s, F f) const
{
  const QSlot *b = &slot_[size_t(s)];
  for (;;) {
    for (int k = 0; k < b->n; ++k) f(b->e[k]);
    if (b->more < 0) break;
    b = &pool_[size_t(b->more)];
  }
}

template <class F> inline int Calendar::top(F &&on_bucket)
{
  while (heap_.empty()) {
    if (pend_n_ > 0) flush();
    if (inlists_ == 0) {
      const int r = jump();
      if (r < 0) return -1;
      if (r > 0) break;
      continue;
    }
    ++cur_;
    if ((cur_ & spill_mask_) == 0) spill();
    if (nc_ > 0 && fend_ - cur_ <= (int64_t(1) << gbits_)) spill_coarse();
    take(int(cur_ & (nb_ - 1)));
    on_bucket();
  }
  return heap_[0].i;
}

}    // namespace granvib::edmd

#endif
