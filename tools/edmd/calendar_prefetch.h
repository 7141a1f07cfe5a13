// GRANVIB EDMD: prefetching the data of the calendar's next events (memory latency at large N;
// Engine::Tuning::prefetch_depth): their particles, events and pair memos, wall/base caches,
// calendar locations, and the cell heads and first members around the cells they will scan.
//
// Depth 1 (prefetch_next): while an event is processed, the data of the next ones (the other
// entries of the small heap, else the first entry of the next bucket's slot) are prefetched:
// their particle, event and calendar entries and the tiles of cell heads around their cells.
//
// Depth 2 (prefetch_ahead): when the calendar enters a new bucket, the events of the next five
// buckets (about 4 - 20 events ahead at 4 events per bucket) are prefetched in stages, one
// bucket apart, so that each stage's loads find the previous stage's lines: bucket cur + 5 its
// slot record, cur + 4 its entries' calendar locations (which tell the live entries from the
// dead), cur + 3 the live ones' events and hot lines, cur + 2 the particles' other entries,
// their pair partners and the cell heads around the cell each will scan (scan_cell), cur + 1
// the first members of those 27 cells and of the partners' 27 cells. Entries in a slot's pool
// chunks are not prefetched (at depth 2 slots of 14 hold a bucket's ~7 entries). Measured
// alternatives (doc/performance.md): a fourth stage for the cells' second members cost 5 %,
// dropping the partners' cells 9 %; spreading the stages over more buckets, or running them
// after the bucket's first event, lost. Events inserted since their bucket's stages are not
// prefetched (few: most events are predicted far ahead); the per-event prefetch (depth 1) is
// off.
#ifndef GRANVIB_EDMD_CALENDAR_PREFETCH_H
#define GRANVIB_EDMD_CALENDAR_PREFETCH_H

#include "calendar.h"
#include "cell_grid.h"
#include "records.h"

namespace granvib::edmd {

// what an event's processing reads: the calendar and the per-particle arrays (the engine's)
struct EventData {
  const Calendar &cal;
  const Particle *p;
  const Sched *sched;
  const SingleCache *single;
  const CellGrid &grid;
};

inline void prefetch_particle(const EventData &d, int j)
{
  prefetch(&d.p[size_t(j)]);
  prefetch(reinterpret_cast<const char *>(&d.p[size_t(j)]) + 64);
  prefetch(&d.sched[size_t(j)]);    // event and memo
  prefetch(&d.single[size_t(j)]);
  prefetch(d.cal.loc_ptr(j));
}

// The cell whose 27-cell neighbourhood an event will scan: a crossing scans the plane beyond the
// face, one layer past its old neighbourhood, so the new cell (kept inside the grid: the top
// layer and the padding have no neighbours beyond them).
inline int scan_cell(const EventData &d, const Event &e)
{
  if (e.type != kCell) return e.cell;
  // (x and y neighbours of a cell a particle can enter exist: it is never in the padding; above
  // the grid's top layer each stack has a spare empty one)
  return e.cell + d.grid.face_offset(e.cell, e.partner);
}

// depth 1: per event, the next ones' data
inline void prefetch_next(const EventData &d)
{
  const auto &heap = d.cal.heap();
  const size_t hs = heap.size();
  for (size_t k = 1; k < hs && k < 3; ++k) {
    prefetch_particle(d, heap[k].i);
    d.grid.prefetch_heads(heap[k].cell);
  }
  if (hs < 3) {
    const Calendar::QSlot &b = d.cal.slot(int((d.cal.cur() + 1) & (d.cal.slots() - 1)));
    if (b.n > 0) prefetch_particle(d, b.e[0]);
  }
}

// depth 2: per bucket, the next five buckets' events in stages (calendar_prefetch.cpp)
void prefetch_ahead(const EventData &d);

}    // namespace granvib::edmd

#endif
