// GRANVIB EDMD: exact event-driven engine for inelastic hard spheres in a vibrated cylinder.
//
// Units d = m = 1, lengths in d, times in sqrt(d/g) when gravity = 1. z is measured from the mean
// base height; the base surface is at z_b(t) (BaseMotion, z0 = 0); a particle touches it when its
// centre is at z_b + 1/2, and touches the wall when its centre is at r = R - 1/2.
//
// Scheduling: every particle stores its state at its own time t_i (lazy update) and its single
// earliest predicted event; the event calendar gives the global minimum. An event with a partner
// is stale when the partner's collision counter changed since the prediction. All predictions
// are computed from canonical reference times (predict.h), so any correct scheduler produces
// bit-identical event times (the reference scheduler in the tests relies on it).
//
// The parts, one job each: records.h (particle and event records), cell_grid.h (cell lists),
// predict.h (predictors, the neighbour scan), calendar.h (the event calendar), collide.h
// (collisions, TC model, collapse detector), rough.h (Walton's rule for rough spheres of any
// sizes and masses), tally.h (ledger, blocks, bins, samples), output.h
// (summary.json and the profile CSVs), checkpoint.h (save, load, check). The Engine owns the
// parts and runs the event loop.
#ifndef GRANVIB_EDMD_ENGINE_H
#define GRANVIB_EDMD_ENGINE_H

#include "boundary.h"
#include "calendar.h"
#include "calendar_prefetch.h"
#include "cell_grid.h"
#include "collide.h"
#include "granvib_physics.h"
#include "predict.h"
#include "records.h"
#include "rough.h"
#include "scene.h"
#include "tail.h"
#include "tally.h"

#include <cstdint>
#include <string>
#include <vector>

namespace granvib::edmd {

class Engine {
public:
  explicit Engine(const Scene &scene);    // the scene's initial state (initial.h)
  // explicit initial state; ext: each particle's species, radius and spin (empty: species 0,
  // no spin)
  Engine(const Scene &scene, std::vector<Particle> init, std::vector<Extra> ext = {});

  const Scene &scene() const { return scene_; }
  double now() const { return now_; }
  // averaging window [t_start, t_end): whole base periods (Scene::window)
  double t_start() const { return win_.start; }
  double t_end() const { return win_.end; }
  const Window &window() const { return win_; }
  bool started() const { return started_; }
  bool finished() const { return ended_; }
  uint64_t events() const { return events_; }
  // the next snapshot's index k (at t = k [run] snapshot_interval; checkpointed); none when
  // the interval is 0 or the run has passed its last one
  uint64_t next_snapshot() const { return next_snap_; }
  double snapshot_time(uint64_t k) const { return double(k) * scene_.snapshot_interval; }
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
  // each particle's spin, radius and species (records.h), in the particles' numbering
  const HugeVec<Extra> &extras() const { return ext_; }
  // a species' radius, mass and moment of inertia
  const Kind &kind(int species) const { return kinds_[size_t(species)]; }
  double mass(int i) const { return poly_ ? kinds_[size_t(ext_[size_t(i)].species)].m : 1.0; }
  // the bed has rough contacts (spins change) / spheres of several sizes or masses
  bool rough() const { return rough_; }
  bool polydisperse() const { return poly_; }
  // the contact law of a pair of species, of the wall and of the base
  const ContactLaw &pair_law(int si, int sj) const { return laws_[size_t(si * ns_ + sj)]; }
  const ContactLaw &wall_law() const { return wall_law_; }
  const ContactLaw &base_law() const { return base_law_; }

  // --- building blocks shared with the reference scheduler in the tests ---
  // earliest collision time of pair (i, j) (kInf if none), canonical reference time
  double predict_pair(int i, int j) const
  {
    if (poly_) {
      const double s = ext_[size_t(i)].r + ext_[size_t(j)].r;
      return edmd::predict_pair(p_[i], p_[j], g_, s * s);
    }
    return predict_pair_any(p_[i], p_[j], g_);
  }
  // earliest wall contact of i (kInf if none, or sliding), from t_i (in a tail: its end)
  double predict_wall(int i) const
  {
    if (poly_) return bnd_.has_wall() ? edmd::predict_wall(p_[i], wall_reach(i)) : kInf;
    return sliding(p_[i]) ? kInf
           : in_tail(p_[i]) ? tails_.end(i, p_[i])
                            : bnd_.wall_time(p_[i]);
  }
  // earliest base contact of i from t_i; *vb receives the base velocity at contact
  // (riding: the end of its stroke, and the base's velocity after it)
  double predict_base(int i, double *vb) const
  {
    if (poly_) {
      const Particle s = base_view(i);
      return predict_base_any(s, base_, g_, vb);
    }
    return in_tail(p_[i]) ? tails_.base(i, p_[i], base_, g_, now_, vb)
                          : predict_base_any(p_[i], base_, g_, vb);
  }
  // apply a collision at time t (advances the particles, updates ledger and counters)
  void apply_pair(int i, int j, double t);
  void apply_wall(int i, double t);
  void apply_base(int i, double t, double vb);
  void apply_pair_special(int i, int j, double t);

  const Ledger &ledger() const { return tally_.led; }
  const Tally &tally() const { return tally_; }
  Results results() const;

  // Hooks: on_collision is called after each collision with (ctx, type, i, j, t) (tests);
  // on_snapshot with (ctx, k, t) at t = k [run] snapshot_interval, k = 0, 1, ... while t <= the
  // window's end (a global action, like the sampling: every event before t has been applied,
  // none at or after it, and state_at(i, t) gives the particles' states; nothing changes the
  // trajectory); poll every 4096 events by run_until (the profile bins are complete then, so it
  // may save a checkpoint); returning true interrupts the run.
  struct Hooks {
    void (*on_collision)(void *, int, int, int, double) = nullptr;
    void *on_collision_ctx = nullptr;
    void (*on_snapshot)(void *, uint64_t, double) = nullptr;
    void *on_snapshot_ctx = nullptr;
    bool (*poll)(void *) = nullptr;
    void *poll_ctx = nullptr;
  };
  Hooks hooks;

  // Speed only: no value changes the trajectory.
  struct Tuning {
    // renumber particles in cell order every this many events (memory locality; 0 = never).
    // Deterministic, so checkpoints and resumes are unaffected. Default 16 N for N > 50000,
    // else 128 N.
    uint64_t reorder_every = 0;
    // software prefetch of the next events' data: 0 = none, 1 = per event, their particle,
    // event, calendar entries and cell heads; 2 = per calendar bucket, staged over the next five
    // buckets (also the first members of their 27 cells and their pair partners' cells), with
    // deferred calendar insertion and wide buckets. Default 2 for N > 50000 (data beyond the
    // caches), 1 for N > 4000, else 0 (the data fit in a 1 MB L2; prefetching costs ~180
    // instructions/event). May change at any time (the calendar layout follows at its next
    // rebuild).
    int prefetch_depth = 1;
    // calendar: mean events popped per bucket (0 = the default) and levels (Calendar::Layout),
    // from the next rebuild (rebuild_calendar, or the next renumbering). Tests use extreme
    // values to reach the slot chunks, a large heap and the overflow spills.
    double bucket_events = 0.0;
    int calendar_coarse = -1;
    // screen a neighbour scan's candidates four at a time (AVX2, where the CPU has it and the
    // build has no FMA contraction): the same values bit for bit (tests compare both)
    bool simd_scan = true;
    // follow a wall hit's further hits inside the predictions (tail.h) instead of as events;
    // the same trajectory bit for bit (tests). Used only where the wall's restitution does not
    // depend on the particle's history (no TC model at the wall); false: every hit an event.
    // Default: on for base speeds >= 4 sqrt(g d) (strong driving), where they cut the events.
    bool wall_tails = true;
    // a tail starts at a hit whose rebound makes an angle below this with the wall (a grazing
    // sequence, many hits to follow); a steeper rebound crosses the bed and meets others first
    double tail_alpha = 0.05;
  };
  Tuning tuning;
  void rebuild_calendar();

  // Sliding on the wall (slide.h): a wall hit whose rebound makes an angle below this with the
  // wall starts the particle sliding (kSlideAlpha: the rest of the chord sequence is within
  // round-off of the circle; larger values shortcut the sequence earlier, at a position error
  // of about R alpha^2 / 2; 0: never, the sequence is followed hit by hit). Not stored in
  // checkpoints: the tests set it.
  double slide_alpha = kSlideAlpha;
  int sliding_now() const { return n_sliding_; }    // particles sliding at now
  // Riding on the base (slide.h): a base hit whose relative rebound speed is below this times
  // sqrt(g) (kRideU: the rest of the bounces within round-off of the base), and whose remaining
  // bounces end within the stroke, starts riding; 0: never. Not stored in checkpoints.
  double ride_u = kRideU;
  int riding_now() const { return n_riding_; }    // particles riding at now
  int tails_now() const { return n_tail_; }        // particles in a tail at now
  // apply every tail's hits before now (the trajectory is unchanged; tests compare logs)
  void land_tails();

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
    uint64_t slide_ends = 0;      // pair collisions that ended a particle's sliding
    uint64_t ride_ends = 0;       // rides ended (pair collisions and stroke ends)
    uint64_t search_stops = 0;    // a curved pair search stopped at its step cap: re-predicted
    uint64_t tail_hits = 0;       // wall hits followed inside the predictions (tail.h)
  };
  SchedStats sched_stats() const;

  // profiles and summary (output.h)
  int nr() const { return tally_.nr(); }
  int nzb() const { return tally_.nzb(); }
  // the (lateral, z) map: profiles_rz.csv in the cylinder, profiles_xz.csv in the periodic box
  // (Boundary::map_file)
  std::string profiles_map_csv() const;
  const Boundary &boundary() const { return bnd_; }
  std::string profiles_z_csv() const;
  std::string summary_json(double wall_seconds, uint64_t events, uint64_t collisions) const;

  // checkpoint (checkpoint.h): written to path + ".tmp", then renamed; a load throws
  // std::runtime_error naming the file and what is wrong with it
  void save(const std::string &path) const;
  static Engine load(const std::string &path);
  // The checkpointed state, each field once, in the file's order: v.pod(x) for a plain value,
  // v.vec(x) for an array (the checkpoint's writer and reader are the visitors). The rest is
  // rebuilt from these and the scene on load (restore).
  template <class V> void fields(V &v) { visit(*this, v); }
  template <class V> void fields(V &v) const { visit(*this, v); }

  // the wall-clock time and events of earlier run segments (kept in checkpoints, so that a
  // resumed run reports the whole run's speed)
  struct RunClock {
    double wall_seconds = 0.0;
    uint64_t events = 0;
  };
  RunClock &run_clock() { return clock_; }
  const RunClock &run_clock() const { return clock_; }

private:
  template <class Self, class V> static void visit(Self &e, V &v)
  {
    v.pod(e.now_);
    v.pod(e.started_);
    v.pod(e.ended_);
    v.pod(e.next_sample_);
    v.pod(e.next_snap_);
    v.pod(e.events_);
    v.pod(e.collisions_);
    v.pod(e.clock_.wall_seconds);
    v.pod(e.clock_.events);
    v.pod(e.stuck_events_);
    v.pod(e.stuck_t_);
    v.pod(e.grid_.nz);
    v.vec(e.p_);
    v.vec(e.ext_);
    v.vec(e.sched_);
    v.vec(e.grid_.head);
    e.tally_.fields(v);
  }
  // after the fields are read: their consistency checked, the calendar, caches and scan
  // buffers rebuilt (checkpoint.cpp)
  void restore(const std::string &path);
  Engine() = default;
  void init_common();
  void predict_all();      // every particle's first event, and the calendar
  void reset_singles();    // all wall/base caches invalid
  void build_cells();
  void setup_scan();    // the scan buffers for the particles (and their images)
  void reorder();
  void grow_z(int iz);
  // predictions
  // the particle's wall/base cache entry, computed if invalid
  const SingleCache &singles(int i)
  {
    SingleCache &sc = single_[size_t(i)];
    if (std::isnan(sc.tw)) {
      const Particle &a = p_[size_t(i)];
      if (special(a))    // one test on the free particles' path
        fill_singles_special(i);
      else if (poly_)
        fill_singles_poly(i);
      else
        fill_singles(sc, a, bnd_.rw, base_, g_);
      if (!bnd_.has_wall()) sc.tw = kInf;
    }
    return sc;
  }
  void fill_singles_special(int i);    // sliding, riding or in a tail
  void fill_singles_poly(int i);       // a polydisperse bed: at the particle's own radius
  // polydisperse: the radius at which particle i's centre touches the wall, and the particle
  // as the base's predictor sees it (a unit sphere: its centre lowered by r - 1/2)
  double wall_reach(int i) const { return bnd_.R - ext_[size_t(i)].r; }
  Particle base_view(int i) const
  {
    Particle s = p_[size_t(i)];
    s.z -= ext_[size_t(i)].r - 0.5;
    return s;
  }
  // the rough or polydisperse collisions (rough.h): pair, wall, base
  bool rough_pair(int i, int j, double t, double c, EnergySplit *de, RoughChange *rc);
  double rough_wall(int i, double t, double c, RoughChange *rc);
  double rough_base(int i, double t, double c, double vb, double *impulse, RoughChange *rc);
  double predict_cell_special(int i, int *face) const;
  void predict(int i);
  void predict_stale(int i);
  void predict_after_cross(int i, int face);
  bool finish_memo(int i, const PairMemo &m);
  void scan(int i, int n, double bound, PairMemo *m)
  {
    scan_.scan(p_.data(), i, n, bound, now_, g_, tuning.simd_scan, curved_now(), &tails_, m);
  }
  // periodic box: the members of the cells each_cell lists (f(cell, sx, sy), CellGrid's
  // each_image_*), as copies at their images next to particle i, scanned (PairScan::images)
  template <class EachCell> void scan_images(int i, double bound, PairMemo *m, EachCell each_cell);
  void count_sliding();
  bool curved_now() const { return n_sliding_ + n_riding_ + n_tail_ > 0; }
  void setup_tails();
  bool tails_allowed() const { return tuning.wall_tails && (rules_.tc <= 0.0 || rules_.tc_pairs); }
  // a tail's hits before t applied, the tail ended (nothing for a particle not in a tail)
  void land(int i, double t)
  {
    if (in_tail(p_[size_t(i)])) land_tail(i, t);
  }
  void land_tail(int i, double t);
  void start_tail(Particle &a) { a.count |= kTailBit, ++n_tail_; }
  void book_ride(Particle &a, double t);    // a riding particle's base work up to t
  void queue(int i) { cal_.update(i, tuning.prefetch_depth >= 2); }
  // events
  void apply_cell(int i, int face);
  void note_collision(int i, double t, EventType kind);
  void end_contact_states(Particle &a, Particle &b);
  bool in_window() const { return started_ && !ended_; }
  int step(double t_stop);    // 0 = stop, 1 = global action, 2 = particle event
  double next_global() const;
  void handle_global(double t);
  // prefetching (Tuning::prefetch_depth; calendar_prefetch.h)
  EventData event_data() const
  {
    return {cal_, p_.data(), sched_.data(), single_.data(), grid_};
  }

  Scene scene_;
  Window win_;    // scene_.window(), fixed at construction
  Base base_;
  Fall g_{1.0};    // gravity, and the base riders move with
  Boundary bnd_;    // the lateral boundary: the cylinder wall or the periodic box
  CollisionRules rules_;
  HugeVec<Particle> p_;
  HugeVec<Extra> ext_;    // each particle's spin, radius and species
  std::vector<Kind> kinds_;    // per species
  std::vector<ContactLaw> laws_;    // per pair of species (ns_ x ns_)
  ContactLaw wall_law_, base_law_;
  int ns_ = 1;
  bool rough_ = false, poly_ = false;
  bool rough_wall_ = false, rough_base_ = false, rough_pairs_ = false;
  // the collisions that take the rough or polydisperse rules (or book per-species shares)
  bool special_pairs_ = false;
  bool contact_at_centres_ = false;    // [bins] attribution = "particles"
  HugeVec<Sched> sched_;    // per particle: its event and pair memo
  HugeVec<SingleCache> single_;
  HugeVec<Particle> images_;    // periodic box: the scan's image copies (scan_images)
  CellGrid grid_;
  PairScan scan_;
  Calendar cal_;
  Tally tally_;
  SchedStats stats_;    // the engine's own counters (the calendar keeps its own)
  RunClock clock_;
  // time & phases
  double now_ = 0.0;
  bool started_ = false, ended_ = false;
  double next_sample_ = 0.0;
  uint64_t next_snap_ = 0;    // the next snapshot's index (Hooks::on_snapshot)
  uint64_t events_ = 0, collisions_ = 0;
  int n_sliding_ = 0;    // particles sliding (their flag in the counter: kSlideBit)
  int n_riding_ = 0;     // particles riding (kRideBit)
  int n_tail_ = 0;       // particles in a tail (kTailBit)
  Tails tails_;
  // collapse detector (simulated time stopped advancing)
  uint64_t stuck_events_ = 0;
  double stuck_t_ = -1.0;
};

}    // namespace granvib::edmd

#endif
