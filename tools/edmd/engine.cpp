// GRANVIB EDMD engine: construction, the prediction of each particle's next event, the event
// loop and the averaging window's phases. The parts are in their own files (engine.h).
#include "engine.h"

#include "initial.h"
#include "output.h"

#include <algorithm>
#include <cmath>
#include <new>
#include <stdexcept>
#include <utility>

namespace granvib::edmd {

// ------------------------------------------------------------------------------------------
// construction
// ------------------------------------------------------------------------------------------
Engine::Engine(const Scene &scene) : scene_(scene)
{
  init_common();
  // the scene's initial state, in cell order (initial.h)
  std::vector<Extra> ext;
  const std::vector<Particle> init = initial_state(scene_, &ext);
  p_.assign(init.begin(), init.end());
  ext_.assign(ext.begin(), ext.end());
  for (size_t i = 0; i < p_.size(); ++i) p_[i].id = uint32_t(i);
  build_cells();
  predict_all();
}

Engine::Engine(const Scene &scene, std::vector<Particle> init, std::vector<Extra> ext)
    : scene_(scene)
{
  init_common();
  p_.assign(init.begin(), init.end());
  if (ext.empty()) ext.assign(p_.size(), Extra{});
  if (ext.size() != p_.size())
    throw std::invalid_argument("Engine: " + std::to_string(ext.size()) + " extras for " +
                                std::to_string(p_.size()) + " particles");
  for (Extra &x : ext) {
    if (x.species < 0 || x.species >= ns_)
      throw std::invalid_argument("Engine: species " + std::to_string(x.species) +
                                  " of a particle is not one of the scene's " +
                                  std::to_string(ns_));
    x.r = kinds_[size_t(x.species)].r;
  }
  ext_.assign(ext.begin(), ext.end());
  for (size_t i = 0; i < p_.size(); ++i) p_[i].id = uint32_t(i);
  scene_.particles = static_cast<long long>(p_.size());
  count_sliding();
  build_cells();
  predict_all();
}

// no wall/base prediction known yet (singles() computes them)
void Engine::reset_singles() { single_.assign(p_.size(), kNoSingles); }

void Engine::setup_tails() { tails_.setup(p_.size(), bnd_, g_, rules_.cw, slide_alpha); }

void Engine::predict_all()
{
  setup_tails();
  sched_.assign(p_.size(), Sched{Event{}, kNoMemo});
  reset_singles();
  for (int i = 0; i < int(p_.size()); ++i) predict(i);
  rebuild_calendar();
}

void Engine::rebuild_calendar()
{
  Calendar::Layout layout;
  layout.bucket_events = tuning.bucket_events;
  layout.coarse = tuning.calendar_coarse;
  layout.wide = tuning.prefetch_depth >= 2;
  cal_.build(sched_.data(), int(p_.size()), events_, now_, layout);
}

void Engine::init_common()
{
  const Scene &s = scene_;
  base_.waveform = waveform_of(s.waveform);
  base_.amplitude = s.amplitude;
  base_.frequency = s.frequency;
  base_.z0 = 0.0;
  base_.phase = s.base_phase;
  g_ = Fall(s.gravity, base_);
  bnd_.setup(s);
  rules_.setup(s);
  grid_.setup(s);
  win_ = s.window();
  // species and contact laws (rough.h)
  ns_ = s.n_species();
  kinds_.assign(size_t(ns_), Kind{});
  for (int k = 0; k < ns_; ++k) {
    const double r = 0.5 * s.diameter_of(k), m = s.mass_of(k);
    kinds_[size_t(k)] = Kind{r, m, s.inertia * m * r * r};
  }
  laws_.assign(size_t(ns_ * ns_), ContactLaw{});
  for (int a = 0; a < ns_; ++a)
    for (int b = 0; b < ns_; ++b) {
      const Scene::Contact c = s.pair_contact(a, b);
      laws_[size_t(a * ns_ + b)] = ContactLaw{c.restitution, c.friction, c.tangential_restitution};
    }
  wall_law_ = ContactLaw{s.wall_restitution, s.wall_friction, s.wall_tangential_restitution};
  base_law_ = ContactLaw{s.base_restitution, s.base_friction, s.base_tangential_restitution};
  rough_ = s.rough();
  poly_ = s.polydisperse();
  rough_wall_ = wall_law_.rough() && bnd_.has_wall();
  rough_pairs_ = false;
  for (const ContactLaw &l : laws_) rough_pairs_ = rough_pairs_ || l.rough();
  special_pairs_ = poly_ || rough_pairs_ || ns_ > 1;
  contact_at_centres_ = s.attribution == "particles";
  rough_base_ = base_law_.rough();
  // the exact continuations (sliding on the wall, riding on the base, the wall's tails) are
  // those of smooth unit spheres: a rough wall or base, or spheres of other sizes, take the TC
  // model there instead (validate_run asks for [hard] tc > 0), with a wall clock
  if (poly_ || rough_wall_) slide_alpha = 0.0, rules_.tc_pairs = false;
  if (poly_ || rough_base_) ride_u = 0.0;
  tally_.setup(s, win_);
  next_sample_ = win_.start;
  // renumbering every 16 N events costs more than it gains at N <= 50000 in a fluidised bed
  // (without it N = 700 / 2100 / 21000 run 2 / 5 / 6 % faster), but the dilute, tall bed of
  // strong driving needs it (v_b = 15.7: none is 5 % slower than 16 N and 11 % slower than
  // 128 N); 128 N costs the headline 1.4 %
  tuning.reorder_every =
      uint64_t(s.particles > 50000 ? 16 : 128) * uint64_t(std::max<long long>(s.particles, 64));
  // the second stage where the data outgrow the caches, none where they fit in L2 (at
  // N = 210000 depth 2 beats 1 and 0; at N = 21000 depth 1 beats 0 by 9 %; at N = 2100 no
  // prefetching is 2.5 % faster than depth 1)
  tuning.prefetch_depth = s.particles > 50000 ? 2 : s.particles > 4000 ? 1 : 0;
  // tails where grazing sequences are long and common: strong driving (N = 700, v_b = 15.7:
  // wall events per pair collision 34 -> 5, the same speed); at v_b = 1.57 they save nothing
  // (the headline: wall hits are 5 % of the collisions, few of them grazing) and cost 6 %
  // (bench/edmd, paired)
  tuning.wall_tails = base_speed(s) >= 4.0 && !(poly_ || rough_wall_);
}

void Engine::setup_scan()
{
  scan_.resize(p_.size());
  scan_.radii = poly_ ? ext_.data() : nullptr;
  if (grid_.periodic) images_.resize(p_.size() + 8);
}

void Engine::build_cells()
{
  setup_scan();
  grid_.build(p_);
}

template <class EachCell> void Engine::scan_images(int i, double bound, PairMemo *m, EachCell each_cell)
{
  Particle *img = images_.data();
  int32_t *idx = scan_.idx();
  int n = 0;
  each_cell([&](int c, double sx, double sy) {
    for (int k = grid_.head[size_t(c)]; k >= 0; k = p_[size_t(k)].next) {
      Particle &q = img[n];
      q = p_[size_t(k)];
      q.x += sx;
      q.y += sy;
      q.next = k;
      idx[n] = n;
      ++n;
    }
  });
  img[n] = p_[size_t(i)];    // the particle itself: the scan's own (and padding) entry
  img[n].next = i;
  scan_.images = true;
  scan_.scan(img, n, n, bound, now_, g_, tuning.simd_scan, curved_now(), nullptr, m);
  scan_.images = false;
}

void Engine::reorder()
{
  const size_t n = p_.size();
  const std::vector<int> order = grid_.order(p_);
  std::vector<int> newof(n);
  for (size_t k = 0; k < n; ++k) newof[size_t(order[k])] = int(k);
  HugeVec<Particle> q(n);
  HugeVec<Sched> e(n);
  HugeVec<SingleCache> sc(n);
  HugeVec<Extra> x(n);
  for (size_t k = 0; k < n; ++k) {
    const size_t o = size_t(order[k]);
    q[k] = p_[o];
    x[k] = ext_[o];
    e[k] = sched_[o];
    if (e[k].ev.type == kPair) e[k].ev.partner = newof[size_t(e[k].ev.partner)];
    PairMemo &m = e[k].memo;
    if (m.k1 >= 0) m.k1 = newof[size_t(m.k1)];
    if (m.k2 >= 0) m.k2 = newof[size_t(m.k2)];
    sc[k] = single_[o];
  }
  p_.swap(q);
  ext_.swap(x);
  scan_.radii = poly_ ? ext_.data() : nullptr;
  sched_.swap(e);
  single_.swap(sc);
  tails_.invalidate();    // (keyed by the stored states: recomputed, the same bits)
  grid_.relink(p_);
  rebuild_calendar();
}

// more layers renumber the cells that particles, events and heap entries hold
void Engine::grow_z(int iz)
{
  CellTiles old;
  if (!grid_.grow(iz, p_, &old)) return;
  const auto renumber = [&](int32_t &c) { c = grid_.renumber(old, c); };
  for (auto &r : sched_) renumber(r.ev.cell);
  cal_.each_heap_cell(renumber);
  ++stats_.grid_grows;
}

// ------------------------------------------------------------------------------------------
// kinematics
// ------------------------------------------------------------------------------------------
Particle Engine::state_at(int i, double t) const
{
  Particle a = p_[size_t(i)];
  set_motion(a, in_tail(a) ? tails_.motion(i, a, t, g_) : motion_of(a, t, g_), t);
  return a;
}

void Engine::count_sliding()
{
  n_sliding_ = n_riding_ = n_tail_ = 0;
  for (const auto &a : p_) n_sliding_ += sliding(a), n_riding_ += riding(a), n_tail_ += in_tail(a);
}

// A tail's hits before t, as the explicit wall events would have applied them (tail.h): state,
// counter, TC clock, collapse detector, ledger (at the hit's own time), collision hook. Ends
// the tail; the caller starts a new one where the chords go on.
void Engine::land_tail(int i, double t)
{
  Particle &a = p_[size_t(i)];
  a.count &= ~kTailBit, --n_tail_;
  for (;;) {
    const double th = bnd_.wall_time(a);
    if (!(th < t)) break;
    bool slide = false;    // (false before the tail's end, its explicit event)
    const double de = bnd_.hit(a, th, g_, rules_.cw, slide_alpha, &slide);
    rules_.note(a, i, th, kWall);
    ++collisions_, ++stats_.tail_hits;
    if (started_ && !ended_ && th >= win_.start) {
      tally_.wall(th, false, de, false, true);
      if (ns_ > 1) tally_.wall_extra(th, 0.0, 0.0, ext_[size_t(i)].species, de);
    }
    if (hooks.on_collision) hooks.on_collision(hooks.on_collision_ctx, kWall, i, -1, th);
  }
  single_[size_t(i)].tw = kNaN;
}

void Engine::land_tails()
{
  for (int i = 0; i < int(p_.size()); ++i)
    if (in_tail(p_[size_t(i)])) {
      land(i, now_);
      start_tail(p_[size_t(i)]);
      predict(i);
    }
}

// The base carries a riding particle: the work of its force m (g + a_b) (m = 1) and its impulse
// since ride_t, booked inside the averaging window (Base::ride_work)
void Engine::book_ride(Particle &a, double t)
{
  if (in_window() && t > a.ride_t) {
    double work, impulse;
    base_.ride_work(a.vz, a.ride_t, t, g_, &work, &impulse);
    tally_.ride(t, work, impulse, ext_[size_t(&a - p_.data())].species);
  }
  a.ride_t = t;
}

Energies Engine::energies_at(double t) const
{
  KSum kp, kq, ph, kr;
  for (int i = 0; i < int(p_.size()); ++i) {
    const Particle a = state_at(i, t);
    if (poly_ || rough_) {
      const Extra &x = ext_[size_t(i)];
      const Kind &k = kinds_[size_t(x.species)];
      kp.add(0.5 * k.m * a.vz * a.vz);
      kq.add(0.5 * k.m * (a.vx * a.vx + a.vy * a.vy));
      ph.add(k.m * (g_ * a.z));
      kr.add(0.5 * k.I * (x.wx * x.wx + x.wy * x.wy + x.wz * x.wz));
      continue;
    }
    kp.add(0.5 * a.vz * a.vz);
    kq.add(0.5 * (a.vx * a.vx + a.vy * a.vy));
    ph.add(g_ * a.z);
  }
  return {kp.value(), kq.value(), ph.value(), kr.value()};
}

double Engine::total_energy_at(double t) const
{
  const Energies e = energies_at(t);
  return e.K_par + e.K_perp + e.Phi + e.K_rot;
}

// ------------------------------------------------------------------------------------------
// predictions
// ------------------------------------------------------------------------------------------
// The particle's next event from its memo (entries valid) and its wall, base and cell events.
// Returns false, leaving the particle's event unchanged, when that event would be later than
// the memo's horizon (an unstored pair could come first): the caller scans the 27 cells.
// The wall/base cache is (re)computed here if invalid: after a checkpoint load it is, and a
// stale event reaches this without a scan.
bool Engine::finish_memo(int i, const PairMemo &m)
{
  singles(i);
  Event best;
  if (m.k1 >= 0) {
    best.t = m.t1;
    best.type = kPair;
    best.partner = m.k1;
    best.pcount = m.c1;
  }
  SingleCache &sc = single_[size_t(i)];
  if (sc.tw < best.t) {
    best.t = sc.tw;
    best.type = kWall;
  }
  int face = -1;
  const Particle &a = p_[size_t(i)];
  const double tcl = special(a) ? predict_cell_special(i, &face)    // one test (slide.h)
                                : predict_cell_t<false>(a, now_, grid_, g_, &face);
  // the exact base contact only when its lower bound ts does not exceed the other candidates
  // (ts > them means tb > them: the base event could not be chosen; <= keeps the tie order)
  if (sc.tb == kInf && sc.ts <= std::min(best.t, tcl)) sc.tb = predict_base(i, &sc.vb);
  if (sc.tb < best.t) {
    best.t = sc.tb;
    best.type = kBase;
  }
  if (tcl < best.t) {
    best.t = tcl;
    best.type = kCell;
    best.partner = face;
  }
  if (best.t > m.h) return false;
  sched_[size_t(i)].memo = m;
  if (best.t < now_) best.t = now_;
  best.cell = p_[size_t(i)].cell;
  sched_[size_t(i)].ev = best;
  queue(i);
  return true;
}

__attribute__((noinline)) void Engine::fill_singles_poly(int i)
{
  SingleCache &sc = single_[size_t(i)];
  fill_singles(sc, base_view(i), wall_reach(i), base_, g_);
}

__attribute__((noinline)) void Engine::fill_singles_special(int i)
{
  SingleCache &sc = single_[size_t(i)];
  const Particle &a = p_[size_t(i)];
  if (!in_tail(a)) {
    fill_singles_curved(sc, a, bnd_.rw, base_, g_);
    return;
  }
  sc.tw = tails_.end(i, a);
  sc.ts = tails_.base_bound(a, base_, g_);
  sc.tb = kInf;
}

__attribute__((noinline)) double Engine::predict_cell_special(int i, int *face) const
{
  const Particle &a = p_[size_t(i)];
  return in_tail(a) ? tails_.cell(i, a, now_, grid_, g_, face)
                    : predict_cell_curved(a, now_, grid_, g_, face);
}

// full 27-cell scan (after a collision, or when the memo cannot decide)
void Engine::predict(int i)
{
  const SingleCache &sc = singles(i);
  // pair events later than the wall/base event need not be known: that event stays valid
  // until the particle's next collision, which triggers a full rescan
  ++stats_.full_scans;
  PairMemo m = kNoMemo;
  m.h = kInf;
  const double bound = std::min(sc.tw, sc.tb);
  if (grid_.periodic && grid_.at_side(p_[size_t(i)])) {
    const Particle &a = p_[size_t(i)];
    scan_images(i, bound, &m, [&](auto f) { grid_.each_image_neighbour(a.ix, a.iy, a.iz, f); });
  } else {
    int n = 0;
    int32_t *idx = scan_.idx();
    const Particle *pp = p_.data();
    grid_.tiles.each_neighbour(p_[size_t(i)].cell, [&](int k) { n = grid_.gather(pp, k, idx, n); });
    scan(i, n, bound, &m);
  }
  // the chosen event is <= t1 <= h, or (no entry) <= tw = h: accepted, unless a curved pair's
  // search stopped short of the bound (its step cap, near a grazing contact), which lowers h:
  // then the particle re-predicts at h (a kNone event: its state advanced to h, so that the
  // search goes on from there)
  if (!finish_memo(i, m)) {
    ++stats_.search_stops;
    Sched &r = sched_[size_t(i)];
    r.memo = kNoMemo;
    r.ev = Event{};
    r.ev.t = m.h > now_ ? m.h : now_;
    r.ev.cell = p_[size_t(i)].cell;
    queue(i);
  }
}

// a popped pair event whose partner collided since: the next stored pair, if any, or the
// particle's own events when they come before the horizon; else a full scan
void Engine::predict_stale(int i)
{
  PairMemo m = sched_[size_t(i)].memo;
  memo_drop_stale(m, p_.data());
  if (finish_memo(i, m)) {
    ++stats_.stale_memo;
  } else {
    ++stats_.stale_rescan;
    predict(i);
  }
}

// after a cell crossing: the memo stays exact (the particle's own trajectory is unchanged); the
// 9 cells that became adjacent are scanned and merged into it (screened against the second
// entry, or the horizon)
void Engine::predict_after_cross(int i, int face)
{
  PairMemo m = sched_[size_t(i)].memo;
  memo_drop_stale(m, p_.data());
  const double bound = m.k2 >= 0 ? m.t2 : m.h;
  // the plane of 9 cells beyond the crossed face (padding cells are empty), in scan order
  if (grid_.periodic && grid_.at_side(p_[size_t(i)])) {
    const Particle &a = p_[size_t(i)];
    scan_images(i, bound, &m,
                [&](auto f) { grid_.each_image_in_plane(a.ix, a.iy, a.iz, face, f); });
  } else {
    int n = 0;
    int32_t *idx = scan_.idx();
    const Particle *pp = p_.data();
    grid_.tiles.each_in_plane(p_[size_t(i)].cell, face,
                              [&](int k) { n = grid_.gather(pp, k, idx, n); });
    scan(i, n, bound, &m);
  }
  if (finish_memo(i, m)) {
    ++stats_.cross_memo;
  } else {
    ++stats_.cross_rescan;
    predict(i);
  }
}

// ------------------------------------------------------------------------------------------
// collisions
// ------------------------------------------------------------------------------------------
inline void Engine::note_collision(int i, double t, EventType kind)
{
  rules_.note(p_[size_t(i)], i, t, kind);
  single_[size_t(i)].tw = kNaN;    // invalid
}

// a pair collision ends sliding and riding: the particle is free at the contact on the wall or
// the base (a velocity into it hits it at once, one away from it flies off)
inline void Engine::end_contact_states(Particle &a, Particle &b)
{
  for (Particle *q : {&a, &b}) {
    if (sliding(*q)) q->count &= ~kSlideBit, --n_sliding_, ++stats_.slide_ends;
    if (riding(*q)) q->count &= ~kRideBit, --n_riding_, ++stats_.ride_ends;
  }
}

void Engine::apply_pair(int i, int j, double t)
{
  if (special_pairs_) return apply_pair_special(i, j, t);
  Particle &a = p_[size_t(i)], &b = p_[size_t(j)];
  land(i, t);
  land(j, t);
  const double c = rules_.restitution(a, &b, rules_.c, t, kPair);
  EnergySplit de;
  for (Particle *q : {&a, &b})    // a rider's base work up to the collision, at its velocity then
    if (riding(*q)) book_ride(*q, t);
  const bool ok = pair_collision(a, b, t, g_, bnd_.rw, c, &de, bnd_.lx, bnd_.ly);
  end_contact_states(a, b);
  note_collision(i, t, kPair);
  note_collision(j, t, kPair);
  if (in_window()) {
    if (bnd_.periodic()) {    // b's image next to a, for the contact point's bin
      Particle bi = b;
      double dx = b.x - a.x, dy = b.y - a.y;
      bnd_.nearest(&dx, &dy);
      bi.x = a.x + dx, bi.y = a.y + dy;
      tally_.pair(t, a, bi, ok, c != rules_.c, de);
    } else {
      tally_.pair(t, a, b, ok, c != rules_.c, de);
    }
  }
  if (hooks.on_collision) hooks.on_collision(hooks.on_collision_ctx, kPair, i, j, t);
}

// (rough, polydisperse or several species: rough.h)
__attribute__((noinline)) void Engine::apply_pair_special(int i, int j, double t)
{
  Particle &a = p_[size_t(i)], &b = p_[size_t(j)];
  land(i, t);
  land(j, t);
  const double c0 = pair_law(ext_[size_t(i)].species, ext_[size_t(j)].species).c;
  const double c = rules_.restitution(a, &b, c0, t, kPair);
  EnergySplit de;
  RoughChange rc;
  for (Particle *q : {&a, &b})    // a rider's base work up to the collision, at its velocity then
    if (riding(*q)) book_ride(*q, t);
  const bool ok = rough_pair(i, j, t, c, &de, &rc);
  end_contact_states(a, b);
  note_collision(i, t, kPair);
  note_collision(j, t, kPair);
  if (in_window()) {
    Particle bi = b;    // b's image next to a (periodic box), for the contact point's bin
    double dx = b.x - a.x, dy = b.y - a.y;
    bnd_.nearest(&dx, &dy);
    bi.x = a.x + dx, bi.y = a.y + dy;
    if (poly_ && !contact_at_centres_) {
      // the contact point r_a from a's centre (the midpoint of spheres of one size): both
      // bookings' points there
      const double ra = ext_[size_t(i)].r, rb = ext_[size_t(j)].r, w = ra / (ra + rb);
      Particle cp = a;
      cp.x = a.x + w * (bi.x - a.x), cp.y = a.y + w * (bi.y - a.y), cp.z = a.z + w * (b.z - a.z);
      tally_.pair(t, cp, cp, ok, c != c0, de);
    } else {
      tally_.pair(t, a, bi, ok, c != c0, de);
    }
    if (ok)
      tally_.pair_extra(t, rc.rot, ext_[size_t(i)].species, rc.de_i, ext_[size_t(j)].species,
                        rc.de_j);
  }
  if (hooks.on_collision) hooks.on_collision(hooks.on_collision_ctx, kPair, i, j, t);
}


void Engine::apply_wall(int i, double t)
{
  Particle &a = p_[size_t(i)];
  land(i, t);    // (the tail's end: its hits before this one)
  const double cr = rules_.restitution(a, nullptr, rules_.cw, t, kWall);
  bool slide = false;
  RoughChange rc;
  const bool special_wall = poly_ || rough_wall_;    // Walton's rule, the species' masses
  double vz0 = 0.0;    // (at the contact: a rough wall's vertical impulse)
  if (special_wall) advance_any(a, t, g_, bnd_.rw), vz0 = a.vz;
  const double de = special_wall ? rough_wall(i, t, cr, &rc)
                                 : bnd_.hit(a, t, g_, cr, slide_alpha, &slide);
  note_collision(i, t, kWall);
  if (slide) a.count |= kSlideBit, ++n_sliding_;
  else if (tails_allowed() && grazing(a, tuning.tail_alpha)) start_tail(a);
  // pushed into the wall by a pair collision at this instant (t_last: the pair clock, unless
  // the TC model's clocks are shared)
  const bool pushed = !rules_.tc_shared && a.t_last == t;
  if (in_window()) {
    tally_.wall(t, cr != rules_.cw, de, slide, false, pushed);
    if (special_wall || ns_ > 1)
      tally_.wall_extra(t, rc.par, rc.rot, ext_[size_t(i)].species, special_wall ? rc.de_i : de,
                        special_wall ? mass(i) * (a.vz - vz0) : 0.0);
  }
  if (hooks.on_collision) hooks.on_collision(hooks.on_collision_ctx, kWall, i, -1, t);
}


void Engine::apply_base(int i, double t, double vb)
{
  Particle &a = p_[size_t(i)];
  const bool tail = in_tail(a);    // its chords go on after a base event (v_z only changes)
  land(i, t);
  if (riding(a)) {    // the end of its ride
    book_ride(a, t);
    advance_any(a, t, g_, bnd_.rw);
    a.count &= ~kRideBit, --n_riding_, ++stats_.ride_ends;
    // the top of a stroke, or a sine base's acceleration below -g: the base drops away, the
    // particle flies on at the base's speed
    if (base_.flies_off(vb)) {
      bump(a);
      if (tail) start_tail(a);
      single_[size_t(i)].tw = kNaN;
      return;
    }
    // the bottom of a stroke: the base turns upwards and hits the particle (at relative speed
    // 2 v_b)
  }
  const double cr = rules_.restitution(a, nullptr, rules_.cb, t, kBase);
  double impulse;
  RoughChange rc;
  const bool special_base = poly_ || rough_base_;    // Walton's rule, the species' masses
  double de = special_base ? rough_base(i, t, cr, vb, &impulse, &rc)
                           : base_collision(a, t, g_, bnd_.rw, cr, vb, &impulse);
  const double vz0 = a.vz - impulse;    // at the contact
  const bool ride = starts_riding(a, t, vb, cr, ride_u, base_, g_);    // (slide.h)
  if (ride) {
    a.vz = vb;
    a.z = base_.z(t) + 0.5;
    de = 0.5 * (vb * vb - vz0 * vz0);
    impulse = vb - vz0;
  }
  note_collision(i, t, kBase);
  if (tail) start_tail(a);
  if (ride) a.count |= kRideBit, ++n_riding_, a.ride_t = t;
  if (in_window()) {
    tally_.base(t, cr != rules_.cb, de, impulse, ride);
    if (special_base || ns_ > 1)
      tally_.base_extra(t, rc.perp, rc.rot, ext_[size_t(i)].species, special_base ? rc.de_i : de);
  }
  if (hooks.on_collision) hooks.on_collision(hooks.on_collision_ctx, kBase, i, -1, t);
}

// Rough or polydisperse collisions (rough.h): Walton's rule with the species' masses, radii and
// moments of inertia. A collision the TC model makes elastic has c = 1 and keeps its
// tangential rule: the TC model's frequent hits of a sphere on a rough wall then tend to rolling
// (the contact's slip g_t -> 0) as tc -> 0, where smooth ones would let it slide without
// friction (doc/edmd.md, "Rough spheres and species"). Returns as pair_collision, wall_collision and
// base_collision do: *de (pair) the translational change by channel, the wall's total change,
// the base's total change and its impulse on v_z; *rc every channel and each body's share.
bool Engine::rough_pair(int i, int j, double t, double c, EnergySplit *de, RoughChange *rc)
{
  Particle &a = p_[size_t(i)], &b = p_[size_t(j)];
  advance_any(a, t, g_, bnd_.rw);
  advance_any(b, t, g_, bnd_.rw);
  double n[3] = {b.x - a.x, b.y - a.y, b.z - a.z};
  if (bnd_.periodic()) bnd_.nearest(&n[0], &n[1]);
  const double inv = 1.0 / std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  n[0] *= inv, n[1] *= inv, n[2] *= inv;
  Extra &xa = ext_[size_t(i)], &xb = ext_[size_t(j)];
  const Kind &ka = kinds_[size_t(xa.species)], &kb = kinds_[size_t(xb.species)];
  ContactLaw law = pair_law(xa.species, xb.species);
  law.c = c;    // (1 where the TC model made it elastic: the tangential rule stays)
  double va[3] = {a.vx, a.vy, a.vz}, vb[3] = {b.vx, b.vy, b.vz};
  double wa[3] = {xa.wx, xa.wy, xa.wz}, wb[3] = {xb.wx, xb.wy, xb.wz};
  if (!walton(law, n, Body{va, wa, 1.0 / ka.m, ka.r, 1.0 / ka.I}, ka.m,
              Body{vb, wb, 1.0 / kb.m, kb.r, 1.0 / kb.I}, kb.m, rc))
    return false;
  a.vx = va[0], a.vy = va[1], a.vz = va[2];
  b.vx = vb[0], b.vy = vb[1], b.vz = vb[2];
  xa.wx = wa[0], xa.wy = wa[1], xa.wz = wa[2];
  xb.wx = wb[0], xb.wy = wb[1], xb.wz = wb[2];
  de->par = rc->par;
  de->perp = rc->perp;
  return true;
}

double Engine::rough_wall(int i, double t, double c, RoughChange *rc)
{
  Particle &a = p_[size_t(i)];
  advance_any(a, t, g_, bnd_.rw);
  const double r = std::sqrt(a.x * a.x + a.y * a.y);
  const double n[3] = {a.x / r, a.y / r, 0.0};    // outward: from the centre to the wall
  Extra &x = ext_[size_t(i)];
  const Kind &k = kinds_[size_t(x.species)];
  ContactLaw law = wall_law_;
  law.c = c;
  double v[3] = {a.vx, a.vy, a.vz}, w[3] = {x.wx, x.wy, x.wz};
  double v0[3] = {0.0, 0.0, 0.0}, w0[3] = {0.0, 0.0, 0.0};
  *rc = RoughChange{};
  if (walton(law, n, Body{v, w, 1.0 / k.m, k.r, 1.0 / k.I}, k.m, Body{v0, w0, 0.0, 0.0, 0.0},
             0.0, rc)) {
    // the round-off guard of wall_collision: a normal rebound of at least kMinRebound
    const double vn = v[0] * n[0] + v[1] * n[1], vmin = kMinRebound * g_.vscale;
    if (vn > -vmin) {
      const double e0 = 0.5 * k.m * (v[0] * v[0] + v[1] * v[1]);
      v[0] -= (vn + vmin) * n[0];
      v[1] -= (vn + vmin) * n[1];
      rc->perp += 0.5 * k.m * (v[0] * v[0] + v[1] * v[1]) - e0;
    }
  }
  a.vx = v[0], a.vy = v[1], a.vz = v[2];
  x.wx = w[0], x.wy = w[1], x.wz = w[2];
  rc->de_i = rc->par + rc->perp + rc->rot;
  return rc->de_i;
}

double Engine::rough_base(int i, double t, double c, double vb, double *impulse, RoughChange *rc)
{
  Particle &a = p_[size_t(i)];
  advance_any(a, t, g_, bnd_.rw);
  const double n[3] = {0.0, 0.0, -1.0};    // from the centre down to the base
  Extra &x = ext_[size_t(i)];
  const Kind &k = kinds_[size_t(x.species)];
  ContactLaw law = base_law_;
  law.c = c;
  double v[3] = {a.vx, a.vy, a.vz}, w[3] = {x.wx, x.wy, x.wz};
  double v0[3] = {0.0, 0.0, vb}, w0[3] = {0.0, 0.0, 0.0};
  const double vz0 = a.vz;
  *rc = RoughChange{};
  walton(law, n, Body{v, w, 1.0 / k.m, k.r, 1.0 / k.I}, k.m, Body{v0, w0, 0.0, 0.0, 0.0}, 0.0,
         rc);
  const double vmin = kMinRebound * g_.vscale;    // the round-off guard of base_collision
  if (v[2] - vb < vmin) {
    rc->par += 0.5 * k.m * ((vb + vmin) * (vb + vmin) - v[2] * v[2]);
    v[2] = vb + vmin;
  }
  a.vx = v[0], a.vy = v[1], a.vz = v[2];
  x.wx = w[0], x.wy = w[1], x.wz = w[2];
  *impulse = k.m * (a.vz - vz0);
  rc->de_i = rc->par + rc->perp + rc->rot;
  return rc->de_i;
}

void Engine::apply_cell(int i, int face)
{
  Particle &a = p_[size_t(i)];
  // face 0..5 = -x, +x, -y, +y, -z, +z (a table, not a switch: an indirect jump mispredicts)
  static constexpr int8_t kStep[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0},
                                         {0, 1, 0},  {0, 0, -1}, {0, 0, 1}};
  if (face >= 0 && face < 6) {
    a.ix += kStep[face][0];
    a.iy += kStep[face][1];
    a.iz += kStep[face][2];
  }
  if (grid_.periodic) {    // out of the box: in at the opposite side (its stored state moved)
    if (a.ix < 0) a.ix += grid_.nx, a.x += grid_.lx;
    else if (a.ix >= grid_.nx) a.ix -= grid_.nx, a.x -= grid_.lx;
    if (a.iy < 0) a.iy += grid_.ny, a.y += grid_.ly;
    else if (a.iy >= grid_.ny) a.iy -= grid_.ny, a.y -= grid_.ly;
  }
  grid_.remove(p_.data(), i);
  if (a.iz + 1 >= grid_.nz) grow_z(a.iz + 1);    // the layer above must exist (scans)
  grid_.insert(p_.data(), i, grid_.cell_of(a.ix, a.iy, a.iz));
  if (in_window()) ++tally_.led.n_cell;
  predict_after_cross(i, face);
}

// ------------------------------------------------------------------------------------------
// main loop
// ------------------------------------------------------------------------------------------
double Engine::next_global() const
{
  if (ended_) return kInf;
  const double tw = !started_ ? win_.start : next_sample_ < t_end() ? next_sample_ : t_end();
  return scene_.snapshot_interval > 0 ? std::min(tw, snapshot_time(next_snap_)) : tw;
}

void Engine::handle_global(double t)
{
  if (scene_.snapshot_interval > 0 && t == snapshot_time(next_snap_)) {    // (before the rest)
    if (hooks.on_snapshot) hooks.on_snapshot(hooks.on_snapshot_ctx, next_snap_, t);
    ++next_snap_;
    return;
  }
  if (!started_) {
    started_ = true;
    tally_.e_start = energies_at(t);
    next_sample_ = t;
    if (n_riding_ > 0)    // riders' base work counts from the window's start
      for (auto &a : p_)
        if (riding(a)) a.ride_t = t;
    return;
  }
  if (next_sample_ < t_end()) {
    if (tally_.extra())
      tally_.sample_extra(p_.data(), ext_.data(), kinds_.data(), int(p_.size()), t, g_,
                          curved_now(), &tails_);
    else
      tally_.sample(p_.data(), int(p_.size()), t, g_, curved_now(), &tails_);
    next_sample_ = win_.start + double(tally_.samples()) * scene_.sample_interval;
    return;
  }
  if (n_riding_ > 0)    // and up to its end
    for (auto &a : p_)
      if (riding(a)) book_ride(a, t);
  // the tails' hits inside the window booked, up to its end t (every event before t is done, and
  // e_end holds the states at t: a hit between the last event and t is the window's too)
  now_ = t;
  if (n_tail_ > 0) land_tails();
  tally_.e_end = energies_at(t);
  ended_ = true;
}

int Engine::step(double t_stop)
{
  if (ended_) return 0;
  const int i = cal_.top([this] {
    if (tuning.prefetch_depth >= 2) edmd::prefetch_ahead(event_data());
  });
  const double te = i >= 0 ? sched_[size_t(i)].ev.t : kInf;
  const double tg = next_global();
  if (tg <= te) {
    if (tg >= t_stop) return 0;
    handle_global(tg);
    return 1;
  }
  if (te >= t_stop) return 0;
  if (tuning.prefetch_depth == 1) edmd::prefetch_next(event_data());    // (2: prefetch_ahead)
  const Event e = sched_[size_t(i)].ev;
  if (e.t > now_) now_ = e.t;
  ++events_;
  switch (e.type) {
  case kPair: {
    const int j = e.partner;
    if (p_[size_t(j)].count != e.pcount) {
      if (in_window()) ++tally_.led.n_stale;
      predict_stale(i);
      break;
    }
    ++collisions_;
    apply_pair(i, j, now_);
    predict(i);
    predict(j);
    break;
  }
  case kWall:
    ++collisions_;
    apply_wall(i, now_);
    predict(i);
    break;
  case kBase:
    ++collisions_;
    apply_base(i, now_, single_[size_t(i)].vb);
    predict(i);
    break;
  case kCell: apply_cell(i, e.partner); break;
  default: {    // re-prediction after a search stop (predict)
    const bool tail = in_tail(p_[size_t(i)]);
    land(i, now_);
    advance_any(p_[size_t(i)], now_, g_, bnd_.rw);
    if (tail) start_tail(p_[size_t(i)]);
    predict(i);
    break;
  }
  }
  if (tuning.reorder_every && events_ % tuning.reorder_every == 0) reorder();
  if ((events_ & 0xFFFFF) == 0) {
    if (stuck_t_ >= 0.0 && now_ - stuck_t_ <= 1e-12 * std::max(1.0, now_))
      throw CollapseError(
          "inelastic collapse: simulated time stopped advancing at t = " + std::to_string(now_) +
          (rules_.tc > 0.0 ? " despite the TC model ([hard] tc = " + std::to_string(rules_.tc) +
                                 "); remedy: use restitution coefficients > 0 or a larger [hard] tc"
                           : "; remedy: set [hard] tc = 1e-4 (e.g. --set hard.tc=1e-4)"));
    stuck_t_ = now_;
  }
  return 2;
}

namespace {
struct BinFlush {    // flushes the bins on every way out of run_until / run_events
  Tally &t;
  ~BinFlush() { t.flush_bins(); }
};
}    // namespace

bool Engine::run_until(double t_stop)
{
  tails_.set_slide_alpha(slide_alpha);
  const BinFlush guard{tally_};    // also when step throws (collapse)
  uint64_t since_poll = 0;
  for (;;) {
    const int r = step(t_stop);
    if (r == 0) return ended_;
    if (hooks.poll && ++since_poll >= 4096) {
      since_poll = 0;
      tally_.flush_bins();    // poll may save a checkpoint
      if (hooks.poll(hooks.poll_ctx)) return ended_;
    }
  }
}

void Engine::run_events(uint64_t n)
{
  tails_.set_slide_alpha(slide_alpha);
  const BinFlush guard{tally_};
  const uint64_t target = events_ + n;
  while (events_ < target && step(kInf) != 0) {
  }
}

// ------------------------------------------------------------------------------------------
// results
// ------------------------------------------------------------------------------------------
Results Engine::results() const
{
  const double T = ended_ ? win_.end - win_.start : std::max(0.0, now_ - win_.start);
  const Energies e1 = ended_ ? tally_.e_end : energies_at(now_);
  double mass = double(p_.size());
  if (poly_) {
    mass = 0.0;
    for (const Extra &x : ext_) mass += kinds_[size_t(x.species)].m;
  }
  return tally_.results(T, started_, e1, p_.size(), scene_.gravity, mass);
}

Engine::SchedStats Engine::sched_stats() const
{
  SchedStats s = stats_;
  const Calendar::Stats &c = cal_.stats();
  s.slot_grows = c.slot_grows;
  s.spills = c.spills;
  s.coarse_spills = c.coarse_spills;
  s.dead_entries = c.dead_entries;
  return s;
}

std::string Engine::summary_json(double wall_seconds, uint64_t events, uint64_t collisions) const
{
  return edmd::summary_json(*this, wall_seconds, events, collisions);
}
std::string Engine::profiles_map_csv() const { return edmd::profiles_map_csv(*this); }
std::string Engine::profiles_z_csv() const { return edmd::profiles_z_csv(*this); }

}    // namespace granvib::edmd
