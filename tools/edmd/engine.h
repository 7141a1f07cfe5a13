// GRANVIB EDMD: exact event-driven engine for inelastic hard spheres in a vibrated cylinder.
//
// Units d = m = 1, lengths in d, times in sqrt(d/g) when gravity = 1. z is measured from the mean
// base height; the base surface is at z_b(t) (BaseMotion, z0 = 0); a particle touches it when its
// centre is at z_b + 1/2, and touches the wall when its centre is at r = R - 1/2.
//
// Scheduling: every particle stores its state at its own time t_i (lazy update) and its single
// earliest predicted event; an event calendar (buckets + a small heap) gives the global minimum.
// An event with a partner is stale when the partner's collision counter changed since the
// prediction.
// All predictions are computed from canonical reference times (a pair from max(t_i, t_j), a
// single particle from t_i), never from "now", so any correct scheduler produces bit-identical
// event times (the reference scheduler in the tests relies on it).
#ifndef GRANVIB_EDMD_ENGINE_H
#define GRANVIB_EDMD_ENGINE_H

#include "cell_tiles.h"
#include "granvib_physics.h"
#include "scene.h"

#include <cstdint>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace granvib::edmd {

constexpr double kInf = std::numeric_limits<double>::infinity();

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
  uint32_t count;                // collision counter (invalidates partners' predictions)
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
};
static_assert(sizeof(Particle) == 128, "Particle: a hot and a cold cache line");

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
// and written together: every prediction ends in finish_memo, which writes both)
struct alignas(64) Sched {
  Event ev;
  PairMemo memo;
};
static_assert(sizeof(Sched) == 64, "Sched: one cache line");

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

struct Ledger {
  KSum pp_par, pp_perp, pw, pb, base_impulse;
  uint64_t n_pp = 0, n_wall = 0, n_base = 0, n_cell = 0, n_stale = 0;
  uint64_t n_tc_pp = 0, n_tc_wall = 0, n_tc_base = 0;    // collisions the TC model made elastic
};

struct Energies {
  double K_par = 0, K_perp = 0, Phi = 0;
};

struct Results {
  double time = 0;    // averaging window length
  uint64_t n_pp = 0, n_wall = 0, n_base = 0, n_cell = 0, n_stale = 0;
  uint64_t n_tc_pp = 0, n_tc_wall = 0, n_tc_base = 0;
  double P_b = 0, D_pp = 0, D_pp_par = 0, D_pp_perp = 0, D_pw = 0;
  double delta_Phi = 0, delta_K_par = 0, delta_K_perp = 0;
  double beta = 0, beta_err = 0, beta_wall = 0, beta_wall_err = 0;
  double par_residual = 0, perp_residual = 0;    // relative
  double par_residual_abs = 0, perp_residual_abs = 0;
  double base_force_mean = 0;
  double T[3] = {0, 0, 0};
  uint64_t samples = 0;
};

class Engine {
public:
  explicit Engine(const Scene &scene);    // random initial state from the scene's seed
  Engine(const Scene &scene, std::vector<Particle> init);    // explicit initial state

  const Scene &scene() const { return scene_; }
  double now() const { return now_; }
  // averaging window [t_start, t_end): whole base periods (Scene::window)
  double t_start() const { return win_.start; }
  double t_end() const { return win_.end; }
  const Window &window() const { return win_; }
  bool finished() const { return ended_; }
  uint64_t events() const { return events_; }
  uint64_t collisions() const { return collisions_; }

  // Process events and global actions (sampling, window start/end) up to simulated time t_stop
  // (events at exactly t_stop are left for later). Returns true when the run has finished.
  bool run_until(double t_stop);
  // Process at most n events (for the tests); stops at the end of the run.
  void run_events(uint64_t n);

  // Evaluate particle i at time t (no state change).
  Particle state_at(int i, double t) const;
  Energies energies_at(double t) const;
  double total_energy_at(double t) const;
  const HugeVec<Particle> &particles() const { return p_; }

  // --- building blocks shared with the reference scheduler in the tests ---
  // earliest collision time of pair (i, j) (kInf if none), canonical reference time
  double predict_pair(int i, int j) const;
  // earliest wall contact of i (kInf if none), from t_i
  double predict_wall(int i) const;
  // earliest base contact of i from t_i; *vb receives the base velocity at contact
  double predict_base(int i, double *vb) const;
  // apply a collision at time t (advances the particles, updates ledger and counters)
  void apply_pair(int i, int j, double t);
  void apply_wall(int i, double t);
  void apply_base(int i, double t, double vb);
  // ledger state
  const Ledger &ledger() const { return led_; }
  Results results() const;
  // the per-event log hook (tests): called after each collision with (type, i, j, t)
  void (*on_collision)(void *, int, int, int, double) = nullptr;
  void *on_collision_ctx = nullptr;

  // how the scheduler re-predicted after stale events and cell crossings (all events since
  // construction; diagnostics and tests, not part of the state)
  struct SchedStats {
    uint64_t full_scans = 0;      // 27-cell scans, all causes
    uint64_t stale_memo = 0;      // stale event decided from the pair memo
    uint64_t stale_rescan = 0;    // stale event beyond the memo's horizon: full scan
    uint64_t cross_memo = 0;      // cell crossing: 9 new cells merged into the memo
    uint64_t cross_rescan = 0;    // cell crossing beyond the memo's horizon: full scan
    uint64_t slot_grows = 0;      // calendar: a full slot moved into a pool chunk
    uint64_t spills = 0;          // calendar: overflow slot re-spilled
    uint64_t coarse_spills = 0;    // calendar: a coarse slot moved into the fine slots
    uint64_t dead_entries = 0;    // calendar: dead entries skipped (lazy removal)
    uint64_t grid_grows = 0;      // cells: layers added during the run (heads re-laid out)
  };
  const SchedStats &sched_stats() const { return stats_; }

  // profiles
  int nr() const { return nr_; }
  int nzb() const { return nzb_; }
  std::string profiles_rz_csv() const;
  std::string profiles_z_csv() const;
  std::string summary_json(double wall_seconds, uint64_t events, uint64_t collisions) const;

  // checkpoint
  void save(const std::string &path) const;
  static Engine load(const std::string &path);

  // accumulated wall time of earlier segments (stored in checkpoints)
  double wall_before = 0.0;
  uint64_t events_before = 0;

  // renumber particles in cell order every this many events (memory locality; 0 = never).
  // Deterministic, so checkpoints and resumes are unaffected. Default 16 N for N > 50000, else
  // 128 N.
  uint64_t reorder_every = 0;
  // software prefetch of the next events' data: 0 = none, 1 = per event, their particle, event,
  // calendar entries and cell heads; 2 = per calendar bucket, staged over the next five buckets
  // (also the first members of their 27 cells and their pair partners' cells, prefetch_ahead),
  // with deferred calendar insertion and wider buckets. Default 2 for N > 50000 (data beyond
  // the caches), 1 for N > 4000, else 0 (the data fit in a 1 MB L2; prefetching costs ~180
  // instructions/event). Speed only: it may change at any time (the bucket width follows at
  // the next calendar rebuild).
  int prefetch_depth = 1;
  // calendar: mean events popped per bucket (0 = the engine's choice, kQueuePerBucket; where
  // tree_build caps the slot count, times the same factor as the default); speed only, from the
  // next rebuild (rebuild_calendar, or the next renumbering). Tests use extreme
  // values to reach the slot chunks, a large heap and the overflow spills.
  double bucket_events = 0.0;
  // calendar levels: 0 = one level; G (a power of two, >= 8) = two levels, a ring of 2 G fine
  // slots for the next G ... 2 G buckets and coarse slots of G buckets each beyond them (an
  // insertion stores into one of nb / G records instead of reading a random one of nb); -1 = the
  // engine's choice (two levels, G = kCoarseBuckets, at depth 2). Speed only, from the next
  // rebuild.
  int calendar_coarse = -1;
  void rebuild_calendar() { tree_build(); }
  // screen a neighbour scan's candidates four at a time (AVX2, where the CPU has it and the
  // build has no FMA contraction): speed only, the same values bit for bit (tests compare both)
  bool simd_scan = true;
  // called every 4096 events by run_until; returning true interrupts the run
  bool (*poll)(void *) = nullptr;
  void *poll_ctx = nullptr;

private:
  Engine() = default;
  void init_common();
  void check_loaded(const std::string &path) const;    // load: a state the engine could make
  void predict_all();      // every particle's first event, and the calendar
  void reset_singles();    // all wall/base caches invalid
  void random_start();
  void build_cells();
  std::vector<int> cell_order() const;
  void reorder();
  void grow_z(int iz);
  void cell_insert(int i, int c);
  void cell_remove(int i);
  void predict(int i);
  void predict_after_cross(int i, int face);
  void size_scan();
  inline int gather_cell(int c, int n);
  // padded grid (CellTiles): columns -1 .. nx, rows -1 .. ny, layers -1 .. nz - 1 (the
  // padding is empty, and the top layer nz - 1 is kept empty), so every 27-cell neighbourhood
  // exists
  CellTiles tiles_;
  int cell_of(int ix, int iy, int iz) const { return tiles_.cell_of(ix, iy, iz); }
  size_t ncells() const { return tiles_.ncells(); }
  int face_offset(int c, int face) const { return tiles_.face_offset(c, face); }
  // the key of the cell order in which particles are numbered (rows along x, then y, then z:
  // the numbering does not depend on the tiling)
  int64_t order_key(const Particle &a) const
  {
    return (int64_t(a.iz) * (ny_ + 2) + a.iy) * (nx_ + 2) + a.ix;
  }
  void scan_pairs(int i, int n, double bound, PairMemo *m);
  template <bool kFresh> void scan_pairs_t(int i, int n, double bound, PairMemo *m);
  double predict_cell(int i, int *face) const;
  // event calendar
  void tree_update(int i);    // (re)queue particle i's event ev_[i]
  void tree_build();          // rebuild the calendar from ev_ (bucket width from the event rate)
  inline int queue_top();     // particle with the earliest (time, index) event
  inline void q_insert(int i);
  inline void prefetch_next() const;
  void prefetch_ahead() const;    // depth 2, once per bucket: out of line
  inline void prefetch_particle(int j) const;
  inline void prefetch_heads(int c) const;
  inline void prefetch_members(int c) const;
  inline int scan_cell(const Event &e) const;
  inline void q_remove(int i);
  void q_defer(int i);    // depth 2: out of line, so that tree_update stays inlined
  void q_flush();
  inline void heap_up(int k);
  inline void heap_down(int k);
  void q_spill();
  void apply_cell(int i, int face);
  void note_collision(int i, double t, EventType kind);
  void handle_global(double t);
  int step(double t_stop);    // 0 = stop, 1 = global action, 2 = particle event
  double next_global() const;
  void sample(double t);
  void bin_pp(double x, double y, double z, const EnergySplit &de);
  // the TC clock a collision of this kind reads and sets (per-kind, or the shared t_last)
  double Particle::*tc_clock(EventType kind) const;
  double restitution_tc(int i, int j, double c, double t, EventType kind) const;

  Scene scene_;
  Window win_;    // scene_.window(), fixed at construction
  BaseMotion base_;
  bool sine_ = false;
  double g_ = 1.0, rw_ = 0.0, c_ = 1.0, cw_ = 1.0, cb_ = 1.0, tc_ = 0.0;
  bool tc_shared_ = false;    // [hard] tc_clocks = "shared" (Luding & McNamara's one clock)
  bool attribute_particles_ = false;    // [bins] attribution = "particles"
  HugeVec<Particle> p_;
  HugeVec<Sched> sched_;    // per particle: its event and pair memo
  SchedStats stats_;
  inline void memo_drop_stale(PairMemo &m) const;
  bool finish_memo(int i, const PairMemo &m);
  void predict_stale(int i);
  // wall and base predictions depend only on the particle's own trajectory: cached until its
  // next collision (recomputing them gives the same bits, so the cache is not checkpointed)
  // The base contact is computed lazily: ts (when the particle first descends to the top of
  // the base's range, z = A + 1/2, a lower bound of the contact) is cheap; the exact tb only when
  // ts is not later than the particle's other candidate events (tb = inf until then). 32 bytes:
  // tw = NaN marks an invalid entry.
  struct SingleCache {
    double tw, tb, vb, ts;
  };
  HugeVec<SingleCache> single_;
  inline const SingleCache &singles(int i);
  // Event calendar (after Smallenburg's EDMD): bucket b = floor(t / w) of width w; events in
  // buckets cur+1 .. cur+nb-1 are listed in slot b mod nb, later ones in an overflow slot (slot
  // nb, re-spilled every nb buckets); events with b <= cur are in a binary heap ordered by
  // (time, index). Pop order = (time, index) order, the same as any exact priority queue, so the
  // structure (and w) is not part of the state (not checkpointed).
  // A slot is a 64-byte record of particle indices (more in chunks from a pool when it fills),
  // appended to and never searched: removal is lazy. qloc_[i] says where i's one live event is
  // (a slot, -2 heap, -3 pending in q_defer, -1 none); an entry k of slot s is live iff
  // qloc_[k] == s (so a dead entry, or a second entry of k in s, is skipped when the slot is
  // taken). The time is read from ev_ when an entry moves into the heap.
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
  std::vector<HeapEntry> heap_;
  HugeVec<QSlot> qslot_, qpool_;
  int32_t qfree_ = -1;    // free chunks of qpool_, linked by more
  HugeVec<int32_t> qloc_;
  void q_append(int s, int i);
  inline void q_push(int s, int32_t &n, int i);
  void q_grow(int s);
  void q_take(int s);    // slot s's live events into the heap, then q_clear
  void q_clear(int s);
  template <class F> void q_each(int s, F f) const;
  static constexpr int kPend = 8;    // deferred insertions (q_defer), a FIFO ring; -1: removed
  int32_t pend_[kPend] = {};
  int pend_n_ = 0, pend_head_ = 0;
  int64_t qcur_ = 0, qinlists_ = 0;
  int qnb_ = 1;
  // two levels (calendar_coarse): qnb_ = 2 G fine slots hold the buckets qcur_ + 1 .. qfend_ - 1
  // (qfend_ a multiple of G), the qnc_ coarse slots (records qnb_ + 1 ...) the next qnc_ G buckets;
  // a coarse entry's qloc_ is qnb_ + 1 + its bucket mod qnc_ G, so that its fine slot is known
  // without its event. qnc_ = 0: one level.
  int qgbits_ = 0, qnc_ = 0;
  int64_t qfend_ = 0, qspill_mask_ = 0;    // qspill_mask_: the overflow re-spill period - 1
  void q_spill_coarse();
  std::vector<int32_t> qspill_;    // q_spill_coarse: the coarse slot's entries
  std::vector<int32_t> qcn_;       // coarse records' entry counts (their n is set at a spill)
  void q_insert_two(int i, double x);
  double qinv_w_ = 1.0;
  bool qbuilt_ = false;
  uint64_t q_events0_ = 0;
  double q_t0_ = 0.0;
  // cells
  int nx_ = 1, ny_ = 1, nz_ = 1;
  double cx_ = 1, cy_ = 1, cz_ = 1, x0_ = 0, y0_ = 0, z0_ = 0;
  // cell lists: head_ over the padded grid, the (only) link in the particle's hot line (a
  // neighbour scan reads that line anyway)
  HugeVec<int32_t> head_;
  std::vector<int32_t> scan_idx_, scan_sel_;    // neighbour scan: candidates, survivors
  std::vector<double> scan_[4];      // neighbour scan survivors: t_ref, b, r^2 - 1, discriminant
  // time & phases
  double now_ = 0.0;
  bool started_ = false, ended_ = false;
  double next_sample_ = 0.0;
  uint64_t events_ = 0, collisions_ = 0;
  Energies e_start_, e_end_;
  Ledger led_;
  // blocks
  std::vector<double> blk_par_, blk_perp_, blk_pw_, blk_pb_;
  // bins
  int nr_ = 0, nzb_ = 0;
  // a bin's sums, one record per bin and kind of update (a sample writes four sums of a bin, a
  // pair collision two: one line each instead of four and two at large R, where the bins
  // outgrow L2; doc/edmd.md "Eleventh round")
  struct BinSample {
    double n, v2[3];    // particle count and sum of v_a^2 over the samples
  };
  struct BinPP {
    double par, perp;    // D_pp_par, D_pp_perp sums
  };
  std::vector<BinSample> bin_s_;
  std::vector<BinPP> bin_d_;
  // pair collisions' bin updates wait here and are applied a batch at a time, in order (the
  // same sums to the bit): a batch's updates are independent, so their cache misses overlap,
  // where one at each collision stalls it. Empty whenever run_until / run_events return or call
  // poll (so save and the profiles read complete sums).
  static constexpr int kBinPend = 32;
  struct BinUpdate {
    size_t b;
    double par, perp;
  };
  BinUpdate bin_pend_[kBinPend];
  int bin_pend_n_ = 0;
  void flush_bins();
  void check_bins_flushed() const;
  struct BinFlush {    // flushes on every way out of run_until / run_events
    Engine *e;
    ~BinFlush() { e->flush_bins(); }
  };
  // bin (ir, iz) of the arrays above: z-major, so that a sample's sweep over the particles (in
  // cell order, z slowest) stays in a few z rows of each array
  size_t bin_index(int ir, int iz) const { return size_t(iz) * size_t(nr_) + size_t(ir); }
  double tsum_[3] = {0, 0, 0};
  uint64_t nsamples_ = 0;
  // collapse detector
  uint64_t stuck_events_ = 0;
  double stuck_t_ = -1.0;
};

}    // namespace granvib::edmd

#endif
