// GRANVIB EDMD: the event calendar (calendar.h): build, slot growth, spills, deferred insertion.
#include "calendar.h"

namespace granvib::edmd {

namespace {
// mean number of events popped per bucket (callgrind, N = 2100: 1 - 2 best)
constexpr double kQueuePerBucket = 2.0;
// wide buckets (prefetch depth 2, N > 50000): each stage of the engine's per-bucket prefetch
// covers more events (N = 210000: 4 against 2 1.069x faster, 8 against 4 1.022x unresolved)
constexpr double kQueuePerBucketDeep = 4.0;
// one level, narrow buckets: at most this many slots (512 kB, in L2). N = 21000: 8192 slots of
// ~8 events 0.999x the time of a linked-list calendar, 32768 of ~2 0.885x
constexpr int kSlotCap = 8192;
// two levels by default: coarse slots of this many buckets, 2x as many fine slots (8 kB), where
// there are at least kCoarseMin coarse slots (N = 210000, time ratios: G = 64 against 256
// 0.92 - 0.96, 32 against 64 1.06 - 1.15, 1024 against 256 1.04)
constexpr int kCoarseBuckets = 64, kCoarseMin = 16;
}    // namespace

void Calendar::build(const Sched *sched, int n, uint64_t events, double now, const Layout &layout)
{
  ev_ = sched;
  double rate = 0.0;
  if (events > events0_ && now > t0_) rate = double(events - events0_) / (now - t0_);
  if (!(rate > 0.0)) {
    double sum = 0.0;
    int cnt = 0;
    for (int i = 0; i < n; ++i)
      if (sched[i].ev.t < kInf) sum += sched[i].ev.t - now, ++cnt;
    rate = (cnt > 0 && sum > 0.0) ? double(cnt) * cnt / sum : 1.0;
  }
  events0_ = events;
  t0_ = now;
  // nb >= N buckets of about per_bucket events each; narrow buckets: at most kSlotCap slots of
  // up to 4x as many events (the same calendar window N / rate in fewer, fuller slots, so that
  // the slots stay in L2: 64 bytes each)
  int nb = 1;
  while (nb < n) nb *= 2;
  // two levels: the same bucket width and calendar window (nb buckets) in 2 G fine slots and
  // nb / G coarse ones
  int g = layout.coarse >= 0
              ? layout.coarse
              : (layout.wide && nb >= kCoarseMin * kCoarseBuckets ? kCoarseBuckets : 0);
  if (g < 8 || (g & (g - 1)) != 0 || nb < 2 * g) g = 0;
  nb_ = nb;
  if (g > 0)
    nb_ = 2 * g;
  else if (!layout.wide)
    while (nb_ > kSlotCap && nb_ * 4 > nb) nb_ /= 2;
  const double per_bucket = layout.bucket_events > 0.0 ? layout.bucket_events
                            : layout.wide              ? kQueuePerBucketDeep
                                                       : kQueuePerBucket;
  inv_w_ = rate / (per_bucket * double(g > 0 ? 1 : nb / nb_));
  cur_ = int64_t(std::floor(now * inv_w_));
  nc_ = g > 0 ? nb / g : 0;
  gbits_ = 0;
  while ((1 << gbits_) < g) ++gbits_;
  fend_ = ((cur_ >> gbits_) + 2) << gbits_;    // (two levels only)
  spill_mask_ = int64_t(g > 0 ? nb : nb_) - 1;
  slot_.assign(size_t(nb_) + 1 + size_t(nc_), QSlot{0, -1, {}});
  cn_.assign(size_t(nc_), 0);
  pool_.clear();
  free_ = -1;
  loc_.assign(size_t(n), -1);
  heap_.clear();
  inlists_ = 0;
  pend_n_ = pend_head_ = 0;
  built_ = true;
  for (int i = 0; i < n; ++i) insert(i);
}

// insert with two levels (out of line: inlined, it made the engine's per-event update too large
// to inline at one level, +2 % instructions in the headline window)
__attribute__((noinline)) void Calendar::insert_two(int i, double x)
{
  int s, code;
  int32_t *n;    // the record's entry count
  if (x < double(fend_)) {
    s = code = int(int64_t(x) & (nb_ - 1));    // fine
    n = &slot_[size_t(s)].n;
    ++inlists_;
  } else if (x < double(fend_ + (int64_t(nc_) << gbits_))) {
    // coarse: the record's count is in cn_ (small, in cache), so the append only stores into
    // the record, which is mostly not in cache; only a full record is read (grow)
    const int k = int(int64_t(x) & ((int64_t(nc_) << gbits_) - 1));
    s = nb_ + 1 + (k >> gbits_);
    code = nb_ + 1 + k;
    n = &cn_[size_t(k >> gbits_)];
    ++inlists_;
  } else {
    s = code = nb_;    // overflow
    n = &slot_[size_t(s)].n;
  }
  push(s, *n, i);
  loc_[size_t(i)] = code;
}

// a full slot: its entries move into a chunk from the pool (linked from the slot)
__attribute__((noinline)) void Calendar::grow(int s)
{
  ++stats_.slot_grows;
  int c = free_;
  if (c >= 0)
    free_ = pool_[size_t(c)].more;
  else {
    c = int(pool_.size());
    pool_.push_back(QSlot{});
  }
  QSlot &b = slot_[size_t(s)];
  pool_[size_t(c)] = b;
  b.n = 0;
  b.more = c;
}

void Calendar::take(int s)
{
  const bool ring = s < nb_;
  each(s, [&](int k) {
    if (loc_[size_t(k)] != s) {    // dead, or k's second entry here
      ++stats_.dead_entries;
      return;
    }
    loc_[size_t(k)] = -2;
    if (ring) --inlists_;
    heap_.push_back(HeapEntry{ev_[size_t(k)].ev.t, k, ev_[size_t(k)].ev.cell});
    heap_up(int(heap_.size()) - 1);
  });
  clear(s);
}

void Calendar::clear(int s)
{
  QSlot &b = slot_[size_t(s)];
  for (int c = b.more; c >= 0;) {
    const int nx = pool_[size_t(c)].more;
    pool_[size_t(c)].more = free_;
    free_ = c;
    c = nx;
  }
  b.n = 0;
  b.more = -1;
}

// move the overflow slot's live events back into the calendar (every nb buckets, or when only
// it is left)
void Calendar::spill()
{
  ++stats_.spills;
  std::vector<int32_t> l;
  each(nb_, [&](int k) {
    if (loc_[size_t(k)] != nb_) {
      ++stats_.dead_entries;
      return;
    }
    loc_[size_t(k)] = -1;    // a second entry of k is skipped
    l.push_back(k);
  });
  clear(nb_);
  for (int k : l) insert(k);
}

// two levels: the coarse slot of buckets fend_ .. fend_ + G - 1 into the fine slots. An entry is
// live iff its particle's loc_ names a bucket of this slot (a dead entry, or a second entry of
// the particle here, is skipped), and that bucket is its fine slot: the events are not read.
void Calendar::spill_coarse()
{
  ++stats_.coarse_spills;
  const int64_t cb = fend_ >> gbits_;
  const int cs = int(cb & (nc_ - 1)), lo = nb_ + 1 + (cs << gbits_), g = 1 << gbits_;
  const int fine0 = int((cb << gbits_) & (nb_ - 1));
  // first the entries (a walk along the chunks) with their loc_ lines prefetched, then the
  // moves: the loc_ lines are misses at large N, and they overlap that way
  spill_.clear();
  slot_[size_t(nb_ + 1 + cs)].n = cn_[size_t(cs)];
  cn_[size_t(cs)] = 0;
  each(nb_ + 1 + cs, [&](int k) {
    prefetch(&loc_[size_t(k)]);
    spill_.push_back(k);
  });
  for (const int k : spill_) {
    const int code = loc_[size_t(k)] - lo;
    if (code < 0 || code >= g) {
      ++stats_.dead_entries;
      continue;
    }
    const int s = fine0 + code;
    append(s, k);
    loc_[size_t(k)] = s;
  }
  clear(nb_ + 1 + cs);
  fend_ += g;
}

__attribute__((noinline)) void Calendar::defer(int i)
{
  if (nc_ > 0) {    // two levels: an insertion only stores into its record (counts in cn_);
    // deferring these as well did not pay (N = 210000: 0.974x and 1.156x the time)
    insert(i);
    return;
  }
  // insert's bucket classification (kept there as is: a shared helper cost the inlined
  // insert 2.4e6 instructions in the N = 2100 callgrind window)
  const double x = ev_[i].ev.t * inv_w_;
  if (x < double(cur_ + 1)) {
    insert(i);
    return;
  }
  prefetch(&slot_[x < double(cur_ + nb_) ? size_t(int64_t(x) & (nb_ - 1)) : size_t(nb_)]);
  if (pend_n_ == kPend) {
    const int o = pend_[pend_head_];
    pend_head_ = (pend_head_ + 1) & (kPend - 1);
    --pend_n_;
    if (o >= 0) insert(o);
  }
  pend_[(pend_head_ + pend_n_) & (kPend - 1)] = i;
  ++pend_n_;
  loc_[size_t(i)] = -3;
}

void Calendar::flush()
{
  for (int k = 0; k < pend_n_; ++k) {
    const int o = pend_[(pend_head_ + k) & (kPend - 1)];
    if (o >= 0) insert(o);
  }
  pend_n_ = 0;
  pend_head_ = 0;
}

int Calendar::jump()
{
  double tmin = kInf;
  bool any = false;
  each(nb_, [&](int k) {
    if (loc_[size_t(k)] != nb_) return;
    any = true;
    tmin = std::min(tmin, ev_[size_t(k)].ev.t);
  });
  if (!any) return -1;
  const double x = tmin * inv_w_;
  if (x < 4e15)
    cur_ = std::max(cur_, int64_t(x));
  else    // events at infinity only: take them all into the heap
    cur_ = int64_t(4e15);
  // (the lists hold no live entry: the fine and coarse ranges restart from the new bucket)
  if (nc_ > 0) fend_ = ((cur_ >> gbits_) + 2) << gbits_;
  if (!(x < 4e15)) {
    take(nb_);
    return 1;
  }
  spill();
  return 0;
}

}    // namespace granvib::edmd
