// GRANVIB EDMD: the staged prefetch of the next buckets' events (calendar_prefetch.h).
#include "calendar_prefetch.h"

namespace granvib::edmd {

__attribute__((noinline)) void prefetch_ahead(const EventData &d)
{
  const Calendar &cal = d.cal;
  const int64_t mask = cal.slots() - 1, cur = cal.cur();
  const int s1 = int((cur + 1) & mask), s2 = int((cur + 2) & mask);
  const int s3 = int((cur + 3) & mask);
  const Calendar::QSlot &b1 = cal.slot(s1), &b2 = cal.slot(s2), &b3 = cal.slot(s3);
  const Particle *pp = d.p;
  for (int q = 0; q < b1.n; ++q) {
    const int k = b1.e[q];
    if (cal.loc(k) != s1) continue;    // dead entry
    const Event &e = d.sched[size_t(k)].ev;
    d.grid.prefetch_members(pp, scan_cell(d, e));
    if (e.type == kPair) d.grid.prefetch_members(pp, pp[size_t(e.partner)].cell);
  }
  for (int q = 0; q < b2.n; ++q) {
    const int k = b2.e[q];
    if (cal.loc(k) != s2) continue;
    prefetch_particle(d, k);
    const Event &e = d.sched[size_t(k)].ev;
    d.grid.prefetch_heads(scan_cell(d, e));
    if (e.type == kPair) prefetch_particle(d, e.partner);
  }
  for (int q = 0; q < b3.n; ++q) {
    const int k = b3.e[q];
    if (cal.loc(k) != s3) continue;
    prefetch(&d.sched[size_t(k)].ev);
    prefetch(&pp[size_t(k)]);
  }
  const Calendar::QSlot &b4 = cal.slot(int((cur + 4) & mask));
  for (int q = 0; q < b4.n; ++q) prefetch(cal.loc_ptr(b4.e[q]));
  prefetch(&cal.slot(int((cur + 5) & mask)));
}

}    // namespace granvib::edmd
