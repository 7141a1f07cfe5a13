// GRANVIB EDMD engine: prediction, scheduling, collision application, ledger, profiles.
#include "engine.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <random>
#include <sstream>
#include <utility>
#if defined(__linux__)
#include <sys/mman.h>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#endif
namespace granvib::edmd {

namespace {
constexpr double kCellMargin = 1.0 + 1e-9;    // cell edge >= d (1 + margin)
constexpr double kBurstWindow = 1e-5;         // collapse detector window (time)
constexpr uint32_t kBurstMax = 100000;        // collisions of one particle within the window
// Minimum rebound speed after a wall/base collision (round-off guard): a normal speed below
// round-off cannot advance time; the (tiny, exactly booked) energy change is in the ledger.
constexpr double kMinRebound = 1e-11;
// event calendar: mean number of events popped per bucket (callgrind, N = 2100: 1 - 2 best)
constexpr double kQueuePerBucket = 2.0;
// at prefetch depth 2 (N > 50000) wider buckets: each stage of prefetch_ahead covers more events
// (paired, N = 210000: 4 against 2 1.069, 8 against 4 1.022 unresolved; N = 21000 unchanged)
constexpr double kQueuePerBucketDeep = 4.0;
// below depth 2, at most this many calendar slots (512 kB): paired, N = 21000 (32768 slots
// otherwise), 8192 slots of ~8 events 0.999 against the linked-list calendar, 32768 of ~2 0.885
constexpr int kSlotCap = 8192;
// two calendar levels at depth 2 (Engine::calendar_coarse): coarse slots of this many buckets,
// 2x as many fine slots (8 kB), where there are at least kCoarseMin coarse slots (N = 210000,
// time ratios of two swapped pairs each: G = 64 against 256 0.920 / 0.961, 32 against 64
// 1.149 / 1.063, 1024 against 256 1.041 / 1.043)
constexpr int kCoarseBuckets = 64, kCoarseMin = 16;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ballistic free flight of a lazily stored particle to time t (the one form of this arithmetic:
// advance, state_at and sample give the same bits)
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
}    // namespace

// ------------------------------------------------------------------------------------------
// construction
// ------------------------------------------------------------------------------------------
Engine::Engine(const Scene &scene) : scene_(scene)
{
  init_common();
  random_start();
  // number the particles in cell order (memory locality of the neighbour scans)
  {
    const std::vector<int> order = cell_order();
    HugeVec<Particle> q(p_.size());
    for (size_t k = 0; k < order.size(); ++k) q[k] = p_[order[k]];
    p_.swap(q);
    build_cells();
  }
  predict_all();
}

Engine::Engine(const Scene &scene, std::vector<Particle> init) : scene_(scene)
{
  init_common();
  p_.assign(init.begin(), init.end());
  scene_.particles = static_cast<long long>(p_.size());
  build_cells();
  predict_all();
}

void *huge_alloc(size_t bytes)
{
  constexpr size_t kHuge = size_t(2) << 20;
  const size_t align = bytes >= kHuge ? kHuge : 64;
  const size_t size = (std::max<size_t>(bytes, 1) + align - 1) / align * align;
  void *p = std::aligned_alloc(align, size);
  if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (align == kHuge) madvise(p, size, MADV_HUGEPAGE);    // advice only: failure is harmless
#endif
  return p;
}

// no wall/base prediction known yet (singles() computes them)
void Engine::reset_singles() { single_.assign(p_.size(), SingleCache{kNaN, kInf, 0, 0}); }

void Engine::predict_all()
{
  sched_.assign(p_.size(), Sched{Event{}, kNoMemo});
  reset_singles();
  for (int i = 0; i < int(p_.size()); ++i) predict(i);
  tree_build();
}

void Engine::init_common()
{
  const Scene &s = scene_;
  base_.waveform = s.waveform == "sine" ? Waveform::Sine : Waveform::Sawtooth;
  sine_ = base_.waveform == Waveform::Sine;
  base_.amplitude = s.amplitude;
  base_.frequency = s.frequency;
  base_.z0 = 0.0;
  base_.phase = 0.0;
  g_ = s.gravity;
  rw_ = s.radius - 0.5;
  c_ = s.restitution;
  cw_ = s.wall_restitution;
  cb_ = s.base_restitution;
  tc_ = s.tc;
  tc_shared_ = s.tc_clocks == "shared";
  attribute_particles_ = s.attribution == "particles";
  // cells over the square [-R, R]^2 and z from below the lowest base position
  // (at most max(1024, 8 N) columns: a wide dilute cylinder gets wider cells, not a grid that
  // outgrows memory; any cell edge >= d is exact, and the paper's systems are far below the cap)
  nx_ = ny_ = std::max(1, int(std::floor(2.0 * s.radius / kCellMargin)));
  const double max_columns = std::max(1024.0, 8.0 * double(s.particles));
  if (double(nx_) * double(ny_) > max_columns) nx_ = ny_ = int(std::floor(std::sqrt(max_columns)));
  cx_ = cy_ = 2.0 * s.radius / nx_;
  x0_ = y0_ = -s.radius;
  cz_ = kCellMargin;
  z0_ = -s.amplitude - 1.0;
  nz_ = 1;
  tiles_ = CellTiles(nx_, ny_, nz_ + 1);
  // bins
  nr_ = std::max(1, int(std::ceil(s.radius / s.dr - 1e-12)));
  nzb_ = std::max(1, int(std::ceil(s.zmax / s.dz - 1e-12)));
  const size_t nb = size_t(nr_) * nzb_;
  bin_s_.assign(nb, BinSample{0.0, {0.0, 0.0, 0.0}});
  bin_d_.assign(nb, BinPP{0.0, 0.0});
  win_ = s.window();
  blk_par_.assign(size_t(win_.blocks), 0.0);
  blk_perp_.assign(size_t(win_.blocks), 0.0);
  blk_pw_.assign(size_t(win_.blocks), 0.0);
  blk_pb_.assign(size_t(win_.blocks), 0.0);
  next_sample_ = win_.start;
  // renumbering every 16 N events costs more than it gains at N <= 50000 in a fluidised bed
  // (paired timing, doc/edmd.md "Fourth round": without it N = 700 / 2100 / 21000 run 2 / 5 / 6 %
  // faster), but the dilute, tall bed of strong driving needs it (v_b = 15.7: none is 5 % slower
  // than 16 N and 11 % slower than 128 N); 128 N costs the headline 1.4 %
  reorder_every =
      uint64_t(s.particles > 50000 ? 16 : 128) * uint64_t(std::max<long long>(s.particles, 64));
  // the second stage where the data outgrow the caches, none where they fit in L2 (timed,
  // doc/edmd.md "Third round" and "Fourth round": at N = 210000 depth 2 beats 1 and 0; at
  // N = 21000 depth 1 beats 0 by 9 %; at N = 2100 no prefetching is 2.5 % faster than depth 1)
  prefetch_depth = s.particles > 50000 ? 2 : s.particles > 4000 ? 1 : 0;
}

// The particles' indices in cell order (order_key; ties in index order, as a stable sort gives).
// The keys are read in one pass and sorted with their indices: a sort whose comparisons read
// the particles' cold lines missed the cache on most of them at N = 210000 (~3 % of the run).
std::vector<int> Engine::cell_order() const
{
  const size_t n = p_.size();
  std::vector<std::pair<int64_t, int>> kv(n);
  for (size_t k = 0; k < n; ++k) kv[k] = {order_key(p_[k]), int(k)};
  std::sort(kv.begin(), kv.end());
  std::vector<int> order(n);
  for (size_t k = 0; k < n; ++k) order[k] = kv[k].second;
  return order;
}

void Engine::reorder()
{
  const int n = int(p_.size());
  const std::vector<int> order = cell_order();
  std::vector<int> newof(n);
  for (int k = 0; k < n; ++k) newof[order[k]] = k;
  HugeVec<Particle> q(n);
  HugeVec<Sched> e(n);
  HugeVec<SingleCache> sc(n);
  for (int k = 0; k < n; ++k) {
    const int o = order[k];
    q[k] = p_[o];
    e[k] = sched_[o];
    if (e[k].ev.type == kPair) e[k].ev.partner = newof[e[k].ev.partner];
    PairMemo &m = e[k].memo;
    if (m.k1 >= 0) m.k1 = newof[m.k1];
    if (m.k2 >= 0) m.k2 = newof[m.k2];
    sc[k] = single_[o];
  }
  p_.swap(q);
  sched_.swap(e);
  single_.swap(sc);
  std::fill(head_.begin(), head_.end(), -1);
  for (int k = n - 1; k >= 0; --k) cell_insert(k, p_[k].cell);
  tree_build();
}

// Layers are innermost in the cell index (CellTiles): more layers re-lay the heads out and
// renumber the cells that particles, events and heap entries hold (the lists keep their order)
void Engine::grow_z(int iz)
{
  if (iz < nz_) return;
  const int nn = std::max(iz + 1, nz_ + nz_ / 4 + 4);
  const CellTiles old = tiles_;
  tiles_ = CellTiles(nx_, ny_, nn + 1);
  HugeVec<int32_t> h(tiles_.ncells(), -1);
  if (!head_.empty()) {
    const auto renumber = [&](int32_t &c) {
      if (c < 0) return;
      int ix, iy, jz;
      old.coords(c, &ix, &iy, &jz);
      c = tiles_.cell_of(ix, iy, jz);
    };
    for (int jz = -1; jz < nz_; ++jz)
      for (int iy = -1; iy <= ny_; ++iy)
        for (int ix = -1; ix <= nx_; ++ix)
          h[size_t(tiles_.cell_of(ix, iy, jz))] = head_[size_t(old.cell_of(ix, iy, jz))];
    for (auto &a : p_) a.cell = tiles_.cell_of(a.ix, a.iy, a.iz);
    for (auto &r : sched_) renumber(r.ev.cell);
    for (auto &e : heap_) renumber(e.cell);
    ++stats_.grid_grows;
  }
  nz_ = nn;
  head_.swap(h);
}

void Engine::size_scan()
{
  // a scan lists each particle at most once (+ 1: gather_cell writes one entry ahead; + 3: the
  // vector screen pads the list to a multiple of 4)
  const size_t cap = p_.size() + 4;
  scan_idx_.resize(cap);
  scan_sel_.resize(cap);
  for (auto &v : scan_) v.resize(cap);
}

void Engine::cell_insert(int i, int c)
{
  Particle &a = p_[i];
  a.cell = c;
  a.next = head_[c];
  head_[c] = i;
}

// Singly linked cell lists: a removal walks the cell's list from its head (a cell holds ~1
// particle, and at depth 2 its first member's line is prefetched: the crossing's scan
// neighbourhood includes the old cell). Timed against a back-link array: the same speed
// (doc/edmd.md "Sixth round"), one array and two writes per move fewer.
void Engine::cell_remove(int i)
{
  const int nx = p_[i].next;
  int32_t *link = &head_[size_t(p_[i].cell)];
  while (*link != i) link = &p_[size_t(*link)].next;
  *link = nx;
}

void Engine::build_cells()
{
  const int n = int(p_.size());
  size_scan();
  int izmax = 0;
  for (auto &a : p_) {
    a.ix = std::clamp(int(std::floor((a.x - x0_) / cx_)), 0, nx_ - 1);
    a.iy = std::clamp(int(std::floor((a.y - y0_) / cy_)), 0, ny_ - 1);
    a.iz = std::max(0, int(std::floor((a.z - z0_) / cz_)));
    izmax = std::max(izmax, a.iz);
  }
  nz_ = 0;
  head_.clear();
  grow_z(izmax + 2);
  for (int i = 0; i < n; ++i) {
    const Particle &a = p_[i];
    cell_insert(i, cell_of(a.ix, a.iy, a.iz));
  }
}

void Engine::random_start()
{
  const Scene &s = scene_;
  const int n = int(s.particles);
  std::mt19937_64 rng(static_cast<uint64_t>(s.seed));
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> G(0.0, std::sqrt(s.temperature));
  const double zlo = s.amplitude + 0.5 + 1e-9;
  double zhi = s.init_height;
  if (!(zhi > 0)) {
    const double area = kPi * s.radius * s.radius;
    zhi = zlo + n * (kPi / 6.0) / (0.2 * area) + 1.0;
  }
  p_.assign(n, Particle{});
  nz_ = 0;
  head_.clear();
  grow_z(int(std::floor((zhi - z0_) / cz_)) + 2);
  const double rmax = std::max(rw_, 0.0);
  for (int i = 0; i < n; ++i) {
    bool placed = false;
    for (int attempt = 0; attempt < 1000000 && !placed; ++attempt) {
      const double r = rmax * std::sqrt(U(rng)), th = 2.0 * kPi * U(rng);
      const double x = r * std::cos(th), y = r * std::sin(th), z = zlo + (zhi - zlo) * U(rng);
      const int ix = std::clamp(int(std::floor((x - x0_) / cx_)), 0, nx_ - 1);
      const int iy = std::clamp(int(std::floor((y - y0_) / cy_)), 0, ny_ - 1);
      const int iz = std::max(0, int(std::floor((z - z0_) / cz_)));
      bool ok = true;
      for (int dz = -1; dz <= 1 && ok; ++dz)
        for (int dy = -1; dy <= 1 && ok; ++dy)
          for (int dx = -1; dx <= 1 && ok; ++dx) {
            const int jx = ix + dx, jy = iy + dy, jz = iz + dz;
            if (jx < 0 || jy < 0 || jz < 0 || jx >= nx_ || jy >= ny_ || jz >= nz_) continue;
            for (int k = head_[cell_of(jx, jy, jz)]; k >= 0; k = p_[k].next) {
              const double ddx = p_[k].x - x, ddy = p_[k].y - y, ddz = p_[k].z - z;
              if (ddx * ddx + ddy * ddy + ddz * ddz < 1.0 + 1e-9) {
                ok = false;
                break;
              }
            }
          }
      if (!ok) continue;
      Particle &a = p_[i];
      a.x = x;
      a.y = y;
      a.z = z;
      a.ix = ix;
      a.iy = iy;
      a.iz = iz;
      cell_insert(i, cell_of(ix, iy, iz));
      placed = true;
    }
    if (!placed)
      throw SceneError(s.source + ": [system] particles = " + std::to_string(n) +
                       ": cannot place the particles without overlap ([run] init_height)");
  }
  for (auto &a : p_) {
    a.vx = G(rng);
    a.vy = G(rng);
    a.vz = G(rng);
    a.t = 0.0;
    a.t_last = a.t_wall = a.t_base = -kInf;
    a.count = 0;
    a.burst_t = -kInf;
    a.burst_n = 0;
  }
}

// ------------------------------------------------------------------------------------------
// kinematics
// ------------------------------------------------------------------------------------------
Particle Engine::state_at(int i, double t) const
{
  Particle a = p_[i];
  set_motion(a, motion_at(a, t, g_), t);
  return a;
}

Energies Engine::energies_at(double t) const
{
  KSum kp, kq, ph;
  for (int i = 0; i < int(p_.size()); ++i) {
    const Particle a = state_at(i, t);
    kp.add(0.5 * a.vz * a.vz);
    kq.add(0.5 * (a.vx * a.vx + a.vy * a.vy));
    ph.add(g_ * a.z);
  }
  return {kp.value(), kq.value(), ph.value()};
}

double Engine::total_energy_at(double t) const
{
  const Energies e = energies_at(t);
  return e.K_par + e.K_perp + e.Phi;
}

// ------------------------------------------------------------------------------------------
// predictors (canonical reference times)
// ------------------------------------------------------------------------------------------
double Engine::predict_pair(int i, int j) const
{
  const Particle &a = p_[i], &b = p_[j];
  // advance the earlier of the two to the later reference time (the other moves by exactly 0,
  // which leaves its coordinates bit-identical): symmetric in (i, j), independent of "now"
  const double tr = a.t >= b.t ? a.t : b.t;
  const double da = tr - a.t, db = tr - b.t;
  const double hg = 0.5 * g_;
  const double dx = (b.x + b.vx * db) - (a.x + a.vx * da);
  const double dy = (b.y + b.vy * db) - (a.y + a.vy * da);
  const double dz = (b.z + b.vz * db - hg * db * db) - (a.z + a.vz * da - hg * da * da);
  const double dvx = b.vx - a.vx;
  const double dvy = b.vy - a.vy;
  const double dvz = (b.vz - g_ * db) - (a.vz - g_ * da);
  const double bb = dx * dvx + dy * dvy + dz * dvz;
  if (bb >= 0.0) return kInf;
  const double cc = dx * dx + dy * dy + dz * dz - 1.0;
  if (cc <= 0.0) return tr;    // touching/overlapping by round-off and approaching
  const double v2 = dvx * dvx + dvy * dvy + dvz * dvz;
  const double disc = bb * bb - v2 * cc;
  if (disc <= 0.0) return kInf;
  return tr + cc / (-bb + std::sqrt(disc));
}

double Engine::predict_wall(int i) const
{
  const Particle &a = p_[i];
  const double u2 = a.vx * a.vx + a.vy * a.vy;
  if (u2 == 0.0) return kInf;
  const double pu = a.x * a.vx + a.y * a.vy;
  double cc = a.x * a.x + a.y * a.y - rw_ * rw_;
  if (cc >= 0.0 && pu > 0.0) return a.t;
  // on the wall by round-off and moving inward: the chord starts at the current point
  if (cc > 0.0) cc = 0.0;
  const double disc = pu * pu - u2 * cc;
  const double dt = (pu > 0.0) ? -cc / (pu + std::sqrt(disc)) : (-pu + std::sqrt(disc)) / u2;
  return a.t + dt;
}

// first time tau >= 0 at which h(tau) = h0 + u tau - g tau^2/2 reaches 0 while decreasing
static inline double first_descent(double h0, double u, double g)
{
  if (h0 <= 0.0 && u < 0.0) return 0.0;
  const double disc = u * u + 2.0 * g * h0;
  if (h0 < 0.0) return disc < 0.0 ? u / g : (u + std::sqrt(disc)) / g;
  return u < 0.0 ? 2.0 * h0 / (std::sqrt(disc) - u) : (u + std::sqrt(disc)) / g;
}

double Engine::predict_base(int i, double *vb) const
{
  const Particle &a = p_[i];
  const double A = base_.amplitude, nu = base_.frequency, g = g_;
  // skip the flight above the highest base position
  double ts = a.t;
  {
    const double h0 = a.z - 0.5 - A;
    if (h0 > 0.0) ts = a.t + first_descent(h0, a.vz, g);
  }
  if (!sine_) {
    const double speed = 4.0 * A * nu;
    // segment k covers phase [1/4 + k/2, 3/4 + k/2): even k descending from +A
    double k = std::floor(2.0 * (nu * ts + base_.phase) - 0.5);
    double tk = (0.5 * k + 0.25 - base_.phase) / nu;    // segment start
    double tcur = ts;
    if (tcur < tk) tcur = tk;    // guard against round-off in floor
    for (int it = 0; it < 10000000; ++it) {
      const bool desc = (static_cast<long long>(k) & 1LL) == 0;
      const double w = desc ? -speed : speed;
      const double te = (0.5 * (k + 1.0) + 0.25 - base_.phase) / nu;
      const double zb = desc ? A - speed * (tcur - tk) : -A + speed * (tcur - tk);
      const double d = tcur - a.t;
      const double zp = a.z + a.vz * d - 0.5 * g * d * d;
      const double vzp = a.vz - g * d;
      const double tau = first_descent(zp - 0.5 - zb, vzp - w, g);
      if (tcur + tau <= te) {
        *vb = w;
        return tcur + tau;
      }
      k += 1.0;
      tk = te;
      tcur = te;
    }
    throw std::runtime_error("predict_base: no base contact found (sawtooth)");
  }
  // sine: bracket h(t) = z_p - 1/2 - z_b on a fine grid, then bisect
  auto h = [&](double t) {
    const double d = t - a.t;
    return a.z + a.vz * d - 0.5 * g * d * d - 0.5 - base_.z(t);
  };
  auto hd = [&](double t) { return a.vz - g * (t - a.t) - base_.v(t); };
  const double step = 1.0 / (64.0 * nu);
  double ta = ts, ha = h(ta);
  if (ha <= 0.0 && hd(ta) < 0.0) {
    *vb = base_.v(ta);
    return ta;
  }
  for (int it = 0; it < 100000000; ++it) {
    const double tb = ta + step, hb = h(tb);
    double lo = ta, hi = tb;
    bool found = false;
    if (ha > 0.0 && hb <= 0.0) {
      found = true;
    } else if (ha > 0.0 && hb > 0.0 && hd(ta) < 0.0 && hd(tb) > 0.0) {
      // possible graze: locate the minimum of h in [ta, tb]
      double l = ta, r = tb;
      for (int k = 0; k < 200 && r - l > 0; ++k) {
        const double m = 0.5 * (l + r);
        if (m <= l || m >= r) break;
        (hd(m) < 0.0 ? l : r) = m;
      }
      if (h(r) <= 0.0) {
        hi = r;
        found = true;
      }
    }
    if (found) {
      for (int k = 0; k < 200; ++k) {
        const double m = 0.5 * (lo + hi);
        if (m <= lo || m >= hi) break;
        (h(m) > 0.0 ? lo : hi) = m;
      }
      *vb = base_.v(lo);
      return lo;
    }
    ta = tb;
    ha = hb;
  }
  throw std::runtime_error("predict_base: no base contact found (sine)");
}

double Engine::predict_cell(int i, int *face) const
{
  struct {
    double x, y, z, vx, vy, vz;
    int ix, iy, iz;
  } a;
  {
    const Particle &q = p_[i];
    const double d = now_ - q.t;
    a.x = q.x + q.vx * d;
    a.y = q.y + q.vy * d;
    a.z = q.z + q.vz * d - 0.5 * g_ * d * d;
    a.vx = q.vx;
    a.vy = q.vy;
    a.vz = q.vz - g_ * d;
    a.ix = q.ix;
    a.iy = q.iy;
    a.iz = q.iz;
  }
  double best = kInf;
  int f = -1;
  if (a.vx > 0.0 && a.ix < nx_ - 1) {
    const double t = std::max(0.0, (x0_ + (a.ix + 1) * cx_ - a.x) / a.vx);
    if (t < best) best = t, f = 1;
  } else if (a.vx < 0.0 && a.ix > 0) {
    const double t = std::max(0.0, (x0_ + a.ix * cx_ - a.x) / a.vx);
    if (t < best) best = t, f = 0;
  }
  if (a.vy > 0.0 && a.iy < ny_ - 1) {
    const double t = std::max(0.0, (y0_ + (a.iy + 1) * cy_ - a.y) / a.vy);
    if (t < best) best = t, f = 3;
  } else if (a.vy < 0.0 && a.iy > 0) {
    const double t = std::max(0.0, (y0_ + a.iy * cy_ - a.y) / a.vy);
    if (t < best) best = t, f = 2;
  }
  {
    const double zl = z0_ + a.iz * cz_, zh = zl + cz_;
    double t = kInf;
    int fz = -1;
    bool up = false;
    if (a.vz > 0.0) {
      const double dh = zh - a.z;
      if (dh <= 0.0) {
        t = 0.0;
        up = true;
      } else {
        const double disc = a.vz * a.vz - 2.0 * g_ * dh;
        if (disc >= 0.0) {
          t = 2.0 * dh / (a.vz + std::sqrt(disc));
          up = true;
        }
      }
    }
    if (!up && a.iz > 0) {
      const double dl = std::max(0.0, a.z - zl);
      const double s = std::sqrt(a.vz * a.vz + 2.0 * g_ * dl);
      if (a.vz > 0.0)
        t = (a.vz + s) / g_;
      else
        t = (dl == 0.0) ? 0.0 : 2.0 * dl / (s - a.vz);
      fz = 4;
    }
    if (up) fz = 5;
    if (fz >= 0 && t < best) best = t, f = fz;
  }
  *face = f;
  return f < 0 ? kInf : now_ + best;
}

// Neighbour scan: the members of the cells are listed (scan order: z, y, x, then the cell's
// list), then screened without branches (approaching, real root, cheap lower bound
// tau >= (r^2-1)/(-2 b) against the bound); only the survivors get the square root. The result
// is exactly that of evaluating predict_pair for every candidate in scan order and keeping the
// first strict minimum: the pair is advanced to max(t_i, t_j), where one of the two moves by
// exactly 0, which leaves it bit-identical. The particle itself is a candidate too: its relative
// velocity is 0, so b = 0, never approaching (leaving it out in the gather cost more).
inline int Engine::gather_cell(int c, int n)
{
  int32_t *idx = scan_idx_.data();
  const Particle *pp = p_.data();
  // the first member without a branch (most cells hold 0 or 1 particle): written always,
  // counted if present (sign masks, so that the compiler does not turn the selections into
  // branches); the loop runs only for the second and further members
  const int h = head_[c], none = h >> 31;    // -1 for an empty cell, else 0
  idx[n] = h;
  n += 1 + none;
  for (int k = pp[h & ~none].next | none; k >= 0; k = pp[k].next) idx[n++] = k;
  return n;
}

void Engine::scan_pairs(int i, int n, double bound, PairMemo *m)
{
  // right after its collision the particle's state is at now_, the latest reference time of all:
  // tr = t_i for every candidate, and the terms advancing it (by exactly 0) can be left out
  if (p_[i].t == now_)
    scan_pairs_t<true>(i, n, bound, m);
  else
    scan_pairs_t<false>(i, n, bound, m);
}

#if defined(__x86_64__) && !defined(__FMA__)
#define GRANVIB_SIMD_SCAN 1
static bool cpu_has_avx2()
{
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}
// lane permutations that pack the lanes set in a 4-bit mask to the front: for 4 doubles (as
// pairs of 32-bit lanes) and for 4 int32
struct PackTables {
  alignas(32) int32_t d[16][8];
  alignas(32) int32_t i[16][8];
  PackTables()
  {
    for (int m = 0; m < 16; ++m) {
      int n = 0;
      for (int j = 0; j < 4; ++j)
        if (m >> j & 1) {
          d[m][2 * n] = 2 * j, d[m][2 * n + 1] = 2 * j + 1, i[m][n] = j;
          ++n;
        }
      for (; n < 4; ++n) d[m][2 * n] = 0, d[m][2 * n + 1] = 1, i[m][n] = 0;
      for (int j = 4; j < 8; ++j) i[m][j] = 0;
    }
  }
};
static const PackTables kPack;
static const int32_t (&kPackD)[16][8] = kPack.d;
static const int32_t (&kPackI)[16][8] = kPack.i;

// The screen of scan_pairs_t four candidates at a time (AVX2, no FMA: every operation is the
// scalar one, in the same order, so the values and the survivors are bit for bit the same; a
// build with FMA (GRANVIB_NATIVE) contracts the scalar code and keeps it). The candidates' hot
// lines are loaded as two 4-double halves and transposed; the survivors (~1 per scan) are packed
// and stored without a branch (a branch on the mask lost: headline 0.983). The caller pads the
// list to a multiple of 4 with the particle itself (never a survivor). Returns the survivor
// count.
template <bool kFresh>
__attribute__((target("avx2"))) static int
screen_avx2(const Particle *__restrict pp, const Particle &a, const int32_t *__restrict idx, int n,
            double g, double bound, double *__restrict str, double *__restrict sbb,
            double *__restrict scc, double *__restrict sds, int32_t *__restrict sel)
{
  const __m256d ax = _mm256_set1_pd(a.x), ay = _mm256_set1_pd(a.y), az = _mm256_set1_pd(a.z);
  const __m256d avx = _mm256_set1_pd(a.vx), avy = _mm256_set1_pd(a.vy);
  const __m256d avz = _mm256_set1_pd(a.vz), at = _mm256_set1_pd(a.t);
  const __m256d hg = _mm256_set1_pd(0.5 * g), gv = _mm256_set1_pd(g);
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d vbound = _mm256_set1_pd(bound), k2 = _mm256_set1_pd(2.000001);
  const __m256d sign = _mm256_set1_pd(-0.0);
  int ns = 0;
  for (int q = 0; q < n; q += 4) {
    const double *pa = &pp[idx[q]].x, *pb = &pp[idx[q + 1]].x;
    const double *pc = &pp[idx[q + 2]].x, *pd = &pp[idx[q + 3]].x;
    const __m256d la = _mm256_load_pd(pa), lb = _mm256_load_pd(pb);
    const __m256d lc = _mm256_load_pd(pc), ld = _mm256_load_pd(pd);
    const __m256d ha = _mm256_load_pd(pa + 4), hb = _mm256_load_pd(pb + 4);
    const __m256d hc = _mm256_load_pd(pc + 4), hd = _mm256_load_pd(pd + 4);
    // lo: x y z vx, hi: vy vz t (count, next)
    const __m256d l0 = _mm256_unpacklo_pd(la, lb), l1 = _mm256_unpackhi_pd(la, lb);
    const __m256d l2 = _mm256_unpacklo_pd(lc, ld), l3 = _mm256_unpackhi_pd(lc, ld);
    const __m256d h0 = _mm256_unpacklo_pd(ha, hb), h1 = _mm256_unpackhi_pd(ha, hb);
    const __m256d h2 = _mm256_unpacklo_pd(hc, hd), h3 = _mm256_unpackhi_pd(hc, hd);
    const __m256d bx = _mm256_permute2f128_pd(l0, l2, 0x20);
    const __m256d bz = _mm256_permute2f128_pd(l0, l2, 0x31);
    const __m256d by = _mm256_permute2f128_pd(l1, l3, 0x20);
    const __m256d bvx = _mm256_permute2f128_pd(l1, l3, 0x31);
    const __m256d bvy = _mm256_permute2f128_pd(h0, h2, 0x20);
    const __m256d tb = _mm256_permute2f128_pd(h0, h2, 0x31);
    const __m256d bvz = _mm256_permute2f128_pd(h1, h3, 0x20);
    __m256d tr, dx, dy, dz, dvz;
    if constexpr (kFresh) {
      tr = at;
      const __m256d db = _mm256_sub_pd(at, tb);
      dx = _mm256_sub_pd(_mm256_add_pd(bx, _mm256_mul_pd(bvx, db)), ax);
      dy = _mm256_sub_pd(_mm256_add_pd(by, _mm256_mul_pd(bvy, db)), ay);
      dz = _mm256_sub_pd(_mm256_sub_pd(_mm256_add_pd(bz, _mm256_mul_pd(bvz, db)),
                                       _mm256_mul_pd(_mm256_mul_pd(hg, db), db)),
                         az);
      dvz = _mm256_sub_pd(_mm256_sub_pd(bvz, _mm256_mul_pd(gv, db)), avz);
    } else {
      tr = _mm256_blendv_pd(tb, at, _mm256_cmp_pd(at, tb, _CMP_GE_OQ));    // at >= tb ? at : tb
      const __m256d da = _mm256_sub_pd(tr, at), db = _mm256_sub_pd(tr, tb);
      dx = _mm256_sub_pd(_mm256_add_pd(bx, _mm256_mul_pd(bvx, db)),
                         _mm256_add_pd(ax, _mm256_mul_pd(avx, da)));
      dy = _mm256_sub_pd(_mm256_add_pd(by, _mm256_mul_pd(bvy, db)),
                         _mm256_add_pd(ay, _mm256_mul_pd(avy, da)));
      dz = _mm256_sub_pd(_mm256_sub_pd(_mm256_add_pd(bz, _mm256_mul_pd(bvz, db)),
                                       _mm256_mul_pd(_mm256_mul_pd(hg, db), db)),
                         _mm256_sub_pd(_mm256_add_pd(az, _mm256_mul_pd(avz, da)),
                                       _mm256_mul_pd(_mm256_mul_pd(hg, da), da)));
      dvz = _mm256_sub_pd(_mm256_sub_pd(bvz, _mm256_mul_pd(gv, db)),
                          _mm256_sub_pd(avz, _mm256_mul_pd(gv, da)));
    }
    const __m256d dvx = _mm256_sub_pd(bvx, avx), dvy = _mm256_sub_pd(bvy, avy);
    const __m256d bb = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dvx), _mm256_mul_pd(dy, dvy)),
                                     _mm256_mul_pd(dz, dvz));
    const __m256d cc =
        _mm256_sub_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                    _mm256_mul_pd(dz, dz)),
                      one);
    const __m256d v2 = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(dvx, dvx), _mm256_mul_pd(dvy, dvy)), _mm256_mul_pd(dvz, dvz));
    const __m256d disc = _mm256_sub_pd(_mm256_mul_pd(bb, bb), _mm256_mul_pd(v2, cc));
    const __m256d lim =
        _mm256_mul_pd(_mm256_mul_pd(k2, _mm256_sub_pd(vbound, tr)), _mm256_xor_pd(bb, sign));
    const __m256d hit =
        _mm256_and_pd(_mm256_cmp_pd(bb, zero, _CMP_LT_OQ),
                      _mm256_or_pd(_mm256_cmp_pd(cc, zero, _CMP_LE_OQ),
                                   _mm256_and_pd(_mm256_cmp_pd(disc, zero, _CMP_GT_OQ),
                                                 _mm256_cmp_pd(cc, lim, _CMP_LE_OQ))));
    // the survivors packed to the front of each vector and stored at ns (4 lanes always: the
    // arrays have 3 entries of slack), ns advanced by their number: no branch
    const int mask = _mm256_movemask_pd(hit);
    const __m256i perm_d = _mm256_load_si256(reinterpret_cast<const __m256i *>(kPackD[mask]));
    const __m256i perm_i = _mm256_load_si256(reinterpret_cast<const __m256i *>(kPackI[mask]));
    _mm256_storeu_pd(str + ns,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(tr), perm_d)));
    _mm256_storeu_pd(sbb + ns,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(bb), perm_d)));
    _mm256_storeu_pd(scc + ns,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(cc), perm_d)));
    _mm256_storeu_pd(sds + ns,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(disc), perm_d)));
    const __m256i ki =
        _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i *>(idx + q)));
    _mm_storeu_si128(reinterpret_cast<__m128i *>(sel + ns),
                     _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(ki, perm_i)));
    ns += __builtin_popcount(unsigned(mask));
  }
  return ns;
}
#endif

// Screen the n listed candidates against `bound` (a candidate dropped by the screen collides
// after it, so the horizon becomes min(h, bound)), then merge the survivors into the memo: the
// first strict minimum in scan order becomes t1 (exactly predict_pair's value), an entry pushed
// out of the two slots lowers the horizon.
template <bool kFresh> void Engine::scan_pairs_t(int i, int n, double bound, PairMemo *m)
{
  const Particle &a = p_[i];
  const double ax = a.x, ay = a.y, az = a.z, avx = a.vx, avy = a.vy, avz = a.vz, at = a.t;
  const double hg = 0.5 * g_, g = g_;
  double *__restrict str = scan_[0].data(), *__restrict sbb = scan_[1].data();
  double *__restrict scc = scan_[2].data(), *__restrict sds = scan_[3].data();
  int32_t *__restrict sel = scan_sel_.data();
  int32_t *__restrict idx = scan_idx_.data();
  int ns = 0;
#ifdef GRANVIB_SIMD_SCAN
  if (simd_scan && cpu_has_avx2()) {
    for (int q = n; q < ((n + 3) & ~3); ++q) idx[q] = i;    // padding: the particle itself
    ns = screen_avx2<kFresh>(p_.data(), a, idx, n, g_, bound, str, sbb, scc, sds, sel);
    n = 0;    // the scalar screen below has nothing left to do
  }
#endif
  for (int q = 0; q < n; ++q) {
    const int k = idx[q];
    const Particle &b = p_[k];
    const double tb = b.t;
    double tr, dx, dy, dz, dvz;
    if constexpr (kFresh) {    // da = 0: a + v * 0 = a, the same values as below
      tr = at;
      const double db = at - tb;
      dx = (b.x + b.vx * db) - ax;
      dy = (b.y + b.vy * db) - ay;
      dz = (b.z + b.vz * db - hg * db * db) - az;
      dvz = (b.vz - g * db) - avz;
    } else {
      tr = at >= tb ? at : tb;
      const double da = tr - at, db = tr - tb;
      dx = (b.x + b.vx * db) - (ax + avx * da);
      dy = (b.y + b.vy * db) - (ay + avy * da);
      dz = (b.z + b.vz * db - hg * db * db) - (az + avz * da - hg * da * da);
      dvz = (b.vz - g * db) - (avz - g * da);
    }
    const double dvx = b.vx - avx;
    const double dvy = b.vy - avy;
    const double bb = dx * dvx + dy * dvy + dz * dvz;
    const double cc = dx * dx + dy * dy + dz * dz - 1.0;
    const double v2 = dvx * dvx + dvy * dvy + dvz * dvz;
    const double disc = bb * bb - v2 * cc;
    // approaching, and touching by round-off or a real root not certainly beyond the bound
    // (2.000001 (bound - tr)(-b) is inf, never exceeded, for bound = inf); no branches: the
    // values are written, the survivor count advances only for a hit
    const bool hit =
        (bb < 0.0) & ((cc <= 0.0) | ((disc > 0.0) & (cc <= 2.000001 * (bound - tr) * (-bb))));
    str[ns] = tr;
    sbb[ns] = bb;
    scc[ns] = cc;
    sds[ns] = disc;
    sel[ns] = k;
    ns += hit;
  }
  PairMemo r = *m;
  if (bound < r.h) r.h = bound;
  for (int q = 0; q < ns; ++q) {
    const double t = scc[q] <= 0.0 ? str[q] : str[q] + scc[q] / (-sbb[q] + std::sqrt(sds[q]));
    if (!(t < r.h)) continue;
    if (t < r.t2) {
      if (r.k2 >= 0) r.h = r.t2;    // pushed out (t2 < h)
      const int k = sel[q];
      if (t < r.t1) {
        r.t2 = r.t1, r.k2 = r.k1, r.c2 = r.c1;
        r.t1 = t, r.k1 = k, r.c1 = p_[k].count;
      } else {
        r.t2 = t, r.k2 = k, r.c2 = p_[k].count;
      }
    } else {
      r.h = t;    // t2 <= t < h: not stored
    }
  }
  *m = r;
}

// wall and base predictions (cached until the particle's next collision)
inline const Engine::SingleCache &Engine::singles(int i)
{
  SingleCache &sc = single_[i];
  if (std::isnan(sc.tw)) {
    sc.tw = predict_wall(i);
    const Particle &a = p_[i];
    const double h0 = a.z - 0.5 - base_.amplitude;
    sc.ts = h0 > 0.0 ? a.t + first_descent(h0, a.vz, g_) : a.t;
    sc.tb = kInf;    // not known yet (finish_memo)
  }
  return sc;
}

// the entries whose partner has collided since are removed (the partner holds the pair)
inline void Engine::memo_drop_stale(PairMemo &m) const
{
  if (m.k2 >= 0 && p_[m.k2].count != m.c2) m.t2 = kInf, m.k2 = -1;
  if (m.k1 >= 0 && p_[m.k1].count != m.c1) {
    m.t1 = m.t2, m.k1 = m.k2, m.c1 = m.c2;
    m.t2 = kInf, m.k2 = -1;
  }
}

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
  SingleCache &sc = single_[i];
  if (sc.tw < best.t) {
    best.t = sc.tw;
    best.type = kWall;
  }
  int face = -1;
  const double tcl = predict_cell(i, &face);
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
  sched_[i].memo = m;
  if (best.t < now_) best.t = now_;
  best.cell = p_[i].cell;
  sched_[i].ev = best;
  tree_update(i);
  return true;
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
  int n = 0;
  tiles_.each_neighbour(p_[i].cell, [&](int k) { n = gather_cell(k, n); });
  scan_pairs(i, n, bound, &m);
  // the chosen event is <= t1 <= h, or (no entry) <= tw = h: always accepted
  if (!finish_memo(i, m)) throw std::logic_error("edmd: full scan beyond its horizon");
}

// a popped pair event whose partner collided since: the next stored pair, if any, or the
// particle's own events when they come before the horizon; else a full scan
void Engine::predict_stale(int i)
{
  PairMemo m = sched_[i].memo;
  memo_drop_stale(m);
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
  PairMemo m = sched_[i].memo;
  memo_drop_stale(m);
  const double bound = m.k2 >= 0 ? m.t2 : m.h;
  // the plane of 9 cells beyond the crossed face (padding cells are empty), in scan order
  int n = 0;
  tiles_.each_in_plane(p_[i].cell, face, [&](int k) { n = gather_cell(k, n); });
  scan_pairs(i, n, bound, &m);
  if (finish_memo(i, m)) {
    ++stats_.cross_memo;
  } else {
    ++stats_.cross_rescan;
    predict(i);
  }
}

// A prefetch the optimiser keeps: gcc 12 deletes __builtin_prefetch inside loops that have no
// other effect (a loop of prefetches counts as side-effect free and is removed at -O2), so the
// prefetching of the earlier rounds was never compiled in. A volatile asm is always emitted.
// Diagnostics only: built with -DGRANVIB_PREFETCH_AS_LOAD a prefetch is a one-byte load, so that
// a cache simulation (bench/edmd/cache_lines.py, which ignores prefetches) counts the lines the
// prefetches bring in on their own source lines and leaves to the other loads only the misses
// no prefetch covered (doc/edmd.md "Ninth round").
static inline void prefetch(const void *p)
{
#if defined(GRANVIB_PREFETCH_AS_LOAD) && (defined(__x86_64__) || defined(__i386__))
  asm volatile("movb %0, %%al" : : "m"(*static_cast<const char *>(p)) : "al");
#elif defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char *>(p)));
#else
  __builtin_prefetch(p);
#endif
}

// ------------------------------------------------------------------------------------------
// event calendar
// ------------------------------------------------------------------------------------------
static inline bool qless(double ta, int ia, double tb, int ib)
{
  return ta < tb || (ta == tb && ia < ib);
}

inline void Engine::heap_up(int k)
{
  const HeapEntry e = heap_[k];
  while (k > 0) {
    const int p = (k - 1) >> 1;
    if (!qless(e.t, e.i, heap_[p].t, heap_[p].i)) break;
    heap_[k] = heap_[p];
    k = p;
  }
  heap_[k] = e;
}

inline void Engine::heap_down(int k)
{
  const HeapEntry e = heap_[k];
  const int n = int(heap_.size());
  for (;;) {
    int c = 2 * k + 1;
    if (c >= n) break;
    if (c + 1 < n && qless(heap_[c + 1].t, heap_[c + 1].i, heap_[c].t, heap_[c].i)) ++c;
    if (!qless(heap_[c].t, heap_[c].i, e.t, e.i)) break;
    heap_[k] = heap_[c];
    k = c;
  }
  heap_[k] = e;
}

inline void Engine::q_insert(int i)
{
  const double t = sched_[i].ev.t;
  const double x = t * qinv_w_;    // bucket floor(x), monotonic in t
  if (x < double(qcur_ + 1)) {
    qloc_[i] = -2;
    heap_.push_back(HeapEntry{t, i, sched_[i].ev.cell});
    heap_up(int(heap_.size()) - 1);
    return;
  }
  if (qnc_ > 0) {
    q_insert_two(i, x);
    return;
  }
  int s;
  if (x < double(qcur_ + qnb_)) {
    s = int(int64_t(x) & (qnb_ - 1));
    ++qinlists_;
  } else {
    s = qnb_;    // overflow
  }
  q_append(s, i);
  qloc_[i] = s;
}

// q_insert with two levels (out of line: inlined, it made tree_update too large to inline at
// one level, +2 % instructions in the headline window)
__attribute__((noinline)) void Engine::q_insert_two(int i, double x)
{
  int s, code;
  int32_t *n;    // the record's entry count
  if (x < double(qfend_)) {
    s = code = int(int64_t(x) & (qnb_ - 1));    // fine
    n = &qslot_[size_t(s)].n;
    ++qinlists_;
  } else if (x < double(qfend_ + (int64_t(qnc_) << qgbits_))) {
    // coarse: the record's count is in qcn_ (small, in cache), so the append only stores into
    // the record, which is mostly not in cache; only a full record is read (q_grow)
    const int k = int(int64_t(x) & ((int64_t(qnc_) << qgbits_) - 1));
    s = qnb_ + 1 + (k >> qgbits_);
    code = qnb_ + 1 + k;
    n = &qcn_[size_t(k >> qgbits_)];
    ++qinlists_;
  } else {
    s = code = qnb_;    // overflow
    n = &qslot_[size_t(s)].n;
  }
  q_push(s, *n, i);
  qloc_[i] = code;
}

// append i to record s, whose entry count is n (the record's own, or a coarse record's qcn_)
inline void Engine::q_push(int s, int32_t &n, int i)
{
  QSlot &b = qslot_[size_t(s)];
  if (n == kSlotEntries) {
    b.n = n;    // q_grow moves the record's entries
    q_grow(s);
    n = 0;
  }
  b.e[n++] = i;
}

inline void Engine::q_append(int s, int i)
{
  q_push(s, qslot_[size_t(s)].n, i);
}

// a full slot: its entries move into a chunk from the pool (linked from the slot)
__attribute__((noinline)) void Engine::q_grow(int s)
{
  ++stats_.slot_grows;
  int c = qfree_;
  if (c >= 0)
    qfree_ = qpool_[size_t(c)].more;
  else {
    c = int(qpool_.size());
    qpool_.push_back(QSlot{});
  }
  QSlot &b = qslot_[size_t(s)];
  qpool_[size_t(c)] = b;
  b.n = 0;
  b.more = c;
}

template <class F> void Engine::q_each(int s, F f) const
{
  const QSlot *b = &qslot_[size_t(s)];
  for (;;) {
    for (int k = 0; k < b->n; ++k) f(b->e[k]);
    if (b->more < 0) break;
    b = &qpool_[size_t(b->more)];
  }
}

void Engine::q_take(int s)
{
  const bool ring = s < qnb_;
  q_each(s, [&](int k) {
    if (qloc_[size_t(k)] != s) {    // dead, or k's second entry here
      ++stats_.dead_entries;
      return;
    }
    qloc_[size_t(k)] = -2;
    if (ring) --qinlists_;
    heap_.push_back(HeapEntry{sched_[size_t(k)].ev.t, k, sched_[size_t(k)].ev.cell});
    heap_up(int(heap_.size()) - 1);
  });
  q_clear(s);
}

// empty slot s: its chunks back to the pool
void Engine::q_clear(int s)
{
  QSlot &b = qslot_[size_t(s)];
  for (int c = b.more; c >= 0;) {
    const int nx = qpool_[size_t(c)].more;
    qpool_[size_t(c)].more = qfree_;
    qfree_ = c;
    c = nx;
  }
  b.n = 0;
  b.more = -1;
}

inline void Engine::q_remove(int i)
{
  const int s = qloc_[i];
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
  } else if (s >= 0 && s != qnb_) {
    --qinlists_;    // its entry stays, dead (lazy removal)
  }
  qloc_[i] = -1;
}

// move the overflow slot's live events back into the calendar (every nb buckets, or when only
// it is left)
void Engine::q_spill()
{
  ++stats_.spills;
  std::vector<int32_t> l;
  q_each(qnb_, [&](int k) {
    if (qloc_[size_t(k)] != qnb_) {
      ++stats_.dead_entries;
      return;
    }
    qloc_[size_t(k)] = -1;    // a second entry of k is skipped
    l.push_back(k);
  });
  q_clear(qnb_);
  for (int k : l) q_insert(k);
}

// two levels: the coarse slot of buckets qfend_ .. qfend_ + G - 1 into the fine slots. An entry is
// live iff its particle's qloc_ names a bucket of this slot (a dead entry, or a second entry of
// the particle here, is skipped), and that bucket is its fine slot: the events are not read.
void Engine::q_spill_coarse()
{
  ++stats_.coarse_spills;
  const int64_t cb = qfend_ >> qgbits_;
  const int cs = int(cb & (qnc_ - 1)), lo = qnb_ + 1 + (cs << qgbits_), g = 1 << qgbits_;
  const int fine0 = int((cb << qgbits_) & (qnb_ - 1));
  // first the entries (a walk along the chunks) with their qloc_ lines prefetched, then the
  // moves: the qloc_ lines are misses at large N, and they overlap that way
  qspill_.clear();
  qslot_[size_t(qnb_ + 1 + cs)].n = qcn_[size_t(cs)];
  qcn_[size_t(cs)] = 0;
  q_each(qnb_ + 1 + cs, [&](int k) {
    prefetch(&qloc_[size_t(k)]);
    qspill_.push_back(k);
  });
  for (const int k : qspill_) {
    const int code = qloc_[size_t(k)] - lo;
    if (code < 0 || code >= g) {
      ++stats_.dead_entries;
      continue;
    }
    const int s = fine0 + code;
    q_append(s, k);
    qloc_[size_t(k)] = s;
  }
  q_clear(qnb_ + 1 + cs);
  qfend_ += g;
}

// Depth 2: an event for a later bucket is queued into its bucket slot kPend insertions later,
// and its slot record is prefetched now (the record is a miss at large N, and its time is
// known only when the prediction ends). The pending events all lie in buckets after the current
// one, so they cannot be the next event while the heap is not empty; they are queued before the
// calendar moves on.
__attribute__((noinline)) void Engine::q_defer(int i)
{
  if (qnc_ > 0) {    // two levels: an insertion only stores into its record (counts in qcn_);
    // deferring these as well did not pay (0.974 and 1.156, two swapped pairs at N = 210000)
    q_insert(i);
    return;
  }
  // q_insert's bucket classification (kept there as is: a shared helper cost the inlined
  // q_insert 2.4e6 instructions in the N = 2100 callgrind window)
  const double x = sched_[i].ev.t * qinv_w_;
  if (x < double(qcur_ + 1)) {
    q_insert(i);
    return;
  }
  prefetch(&qslot_[x < double(qcur_ + qnb_) ? size_t(int64_t(x) & (qnb_ - 1)) : size_t(qnb_)]);
  if (pend_n_ == kPend) {
    const int o = pend_[pend_head_];
    pend_head_ = (pend_head_ + 1) & (kPend - 1);
    --pend_n_;
    if (o >= 0) q_insert(o);
  }
  pend_[(pend_head_ + pend_n_) & (kPend - 1)] = i;
  ++pend_n_;
  qloc_[i] = -3;
}

void Engine::q_flush()
{
  for (int k = 0; k < pend_n_; ++k) {
    const int o = pend_[(pend_head_ + k) & (kPend - 1)];
    if (o >= 0) q_insert(o);
  }
  pend_n_ = 0;
  pend_head_ = 0;
}

inline int Engine::queue_top()
{
  while (heap_.empty()) {
    if (pend_n_ > 0) q_flush();
    if (qinlists_ == 0) {
      // only the overflow slot (far future) is left: jump to its earliest bucket
      double tmin = kInf;
      bool any = false;
      q_each(qnb_, [&](int k) {
        if (qloc_[size_t(k)] != qnb_) return;
        any = true;
        tmin = std::min(tmin, sched_[size_t(k)].ev.t);
      });
      if (!any) return -1;
      const double x = tmin * qinv_w_;
      if (x < 4e15)
        qcur_ = std::max(qcur_, int64_t(x));
      else    // events at infinity only: take them all into the heap
        qcur_ = int64_t(4e15);
      // (the lists hold no live entry: the fine and coarse ranges restart from the new bucket)
      if (qnc_ > 0) qfend_ = ((qcur_ >> qgbits_) + 2) << qgbits_;
      if (!(x < 4e15)) {
        q_take(qnb_);
        break;
      }
      q_spill();
      continue;
    }
    ++qcur_;
    if ((qcur_ & qspill_mask_) == 0) q_spill();
    if (qnc_ > 0 && qfend_ - qcur_ <= (int64_t(1) << qgbits_)) q_spill_coarse();
    q_take(int(qcur_ & (qnb_ - 1)));
    if (prefetch_depth >= 2) prefetch_ahead();
  }
  return heap_[0].i;
}

// Memory latency (large N). Depth 1 (prefetch_next): while an event is processed, the data of
// the next ones (the other entries of the small heap, else the first entry of the next bucket's
// slot) are prefetched: their particle, event and calendar entries and the tiles of cell heads
// around their cells.
inline void Engine::prefetch_particle(int j) const
{
  prefetch(&p_[size_t(j)]);
  prefetch(reinterpret_cast<const char *>(&p_[size_t(j)]) + 64);
  prefetch(&sched_[size_t(j)]);    // event and memo
  prefetch(&single_[size_t(j)]);
  prefetch(&qloc_[size_t(j)]);
}

// the cell heads around cell c: in each of its 3 layers the 3 x 3 columns lie in 1 - 4 tiles,
// each holding the heads of one corner column
inline void Engine::prefetch_heads(int c) const
{
  const int sz = tiles_.layer, xm = tiles_.xstep(c, -1), xp = tiles_.xstep(c, 1);
  const int ym = tiles_.ystep(c, -1), yp = tiles_.ystep(c, 1);
  for (int dz = -sz; dz <= sz; dz += sz) {
    const int32_t *h = &head_[size_t(c + dz)];
    prefetch(h + ym + xm);
    prefetch(h + ym + xp);
    prefetch(h + yp + xm);
    prefetch(h + yp + xp);
  }
}

// the first member of each of the 27 cells around c (an empty cell prefetches particle 0)
inline void Engine::prefetch_members(int c) const
{
  const int32_t *hd = head_.data();
  tiles_.each_neighbour(c, [&](int k) {
    const int h = hd[k], m = h & ~(h >> 31);
    prefetch(&p_[size_t(m)]);    // its list link is in that line
  });
}

// The cell whose 27-cell neighbourhood an event will scan: a crossing scans the plane beyond the
// face, one layer past its old neighbourhood, so the new cell (kept inside the grid: the top
// layer and the padding have no neighbours beyond them).
inline int Engine::scan_cell(const Event &e) const
{
  if (e.type != kCell) return e.cell;
  // (x and y neighbours of a cell a particle can enter exist: it is never in the padding; above
  // the grid's top layer each stack has a spare empty one)
  return e.cell + face_offset(e.cell, e.partner);
}

// Depth 2: when the calendar enters a new bucket, the events of the next five buckets (about
// 4 - 20 events ahead at kQueuePerBucketDeep = 4) are prefetched in stages, one bucket apart, so
// that each stage's loads find the previous stage's lines: bucket cur + 5 its slot record,
// cur + 4 its entries' qloc_ (which tells the live entries from the dead), cur + 3 the live
// ones' events and hot lines, cur + 2 the particles' other entries, their pair partners and the
// cell heads around the cell each will scan (scan_cell), cur + 1 the first members of those 27
// cells and of the partners' 27 cells. Entries in a slot's pool chunks are not prefetched (at
// depth 2 slots of 14 hold a bucket's ~7 entries). (Timed, doc/edmd.md "Fifth round": a fourth
// stage for the cells' second members cost 5 %; dropping the partners' cells 9 %; spreading the
// stages over more buckets, or running them after the bucket's first event, lost. "Sixth
// round": the live/dead stage cur + 4, 1.045.) Events inserted since their bucket's stages are
// not prefetched (few: most events are predicted far ahead); the per-event prefetch
// (prefetch_next, depth 1) is off.
__attribute__((noinline)) void Engine::prefetch_ahead() const
{
  const int64_t mask = qnb_ - 1;
  const int s1 = int((qcur_ + 1) & mask), s2 = int((qcur_ + 2) & mask);
  const int s3 = int((qcur_ + 3) & mask);
  const QSlot &b1 = qslot_[size_t(s1)], &b2 = qslot_[size_t(s2)], &b3 = qslot_[size_t(s3)];
  for (int q = 0; q < b1.n; ++q) {
    const int k = b1.e[q];
    if (qloc_[size_t(k)] != s1) continue;    // dead entry
    const Event &e = sched_[size_t(k)].ev;
    prefetch_members(scan_cell(e));
    if (e.type == kPair) prefetch_members(p_[size_t(e.partner)].cell);
  }
  for (int q = 0; q < b2.n; ++q) {
    const int k = b2.e[q];
    if (qloc_[size_t(k)] != s2) continue;
    prefetch_particle(k);
    const Event &e = sched_[size_t(k)].ev;
    prefetch_heads(scan_cell(e));
    if (e.type == kPair) prefetch_particle(e.partner);
  }
  for (int q = 0; q < b3.n; ++q) {
    const int k = b3.e[q];
    if (qloc_[size_t(k)] != s3) continue;
    prefetch(&sched_[size_t(k)].ev);
    prefetch(&p_[size_t(k)]);
  }
  const QSlot &b4 = qslot_[size_t((qcur_ + 4) & mask)];
  for (int q = 0; q < b4.n; ++q) prefetch(&qloc_[size_t(b4.e[q])]);
  prefetch(&qslot_[size_t((qcur_ + 5) & mask)]);
}

inline void Engine::prefetch_next() const
{
  if (prefetch_depth != 1) return;    // depth 2: prefetch_ahead
  const size_t hs = heap_.size();
  for (size_t k = 1; k < hs && k < 3; ++k) {
    prefetch_particle(heap_[k].i);
    prefetch_heads(heap_[k].cell);
  }
  if (hs < 3) {
    const QSlot &b = qslot_[size_t((qcur_ + 1) & (qnb_ - 1))];
    if (b.n > 0) prefetch_particle(b.e[0]);
  }
}

void Engine::tree_build()
{
  const int n = int(p_.size());
  // bucket width: about kQueuePerBucket (kQueuePerBucketDeep at depth 2) events popped per
  // bucket, from the event rate since the last build (first build: N / mean time to the next
  // event)
  double rate = 0.0;
  if (events_ > q_events0_ && now_ > q_t0_) rate = double(events_ - q_events0_) / (now_ - q_t0_);
  if (!(rate > 0.0)) {
    double sum = 0.0;
    int cnt = 0;
    for (int i = 0; i < n; ++i)
      if (sched_[i].ev.t < kInf) sum += sched_[i].ev.t - now_, ++cnt;
    rate = (cnt > 0 && sum > 0.0) ? double(cnt) * cnt / sum : 1.0;
  }
  q_events0_ = events_;
  q_t0_ = now_;
  // nb >= N slots of about kQueuePerBucket events each; below depth 2, at most kSlotCap slots
  // of up to 4x as many events (the same calendar window N / rate in fewer, fuller slots, so
  // that the slots stay in L2: 64 bytes each)
  int nb = 1;
  while (nb < n) nb *= 2;
  // two levels: the same bucket width and calendar window (nb buckets) in 2 G fine slots and
  // nb / G coarse ones
  int g = calendar_coarse >= 0
              ? calendar_coarse
              : (prefetch_depth >= 2 && nb >= kCoarseMin * kCoarseBuckets ? kCoarseBuckets : 0);
  if (g < 8 || (g & (g - 1)) != 0 || nb < 2 * g) g = 0;
  qnb_ = nb;
  if (g > 0)
    qnb_ = 2 * g;
  else if (prefetch_depth < 2)
    while (qnb_ > kSlotCap && qnb_ * 4 > nb) qnb_ /= 2;
  const double per_bucket = bucket_events > 0.0   ? bucket_events
                            : prefetch_depth >= 2 ? kQueuePerBucketDeep
                                                  : kQueuePerBucket;
  qinv_w_ = rate / (per_bucket * double(g > 0 ? 1 : nb / qnb_));
  qcur_ = int64_t(std::floor(now_ * qinv_w_));
  qnc_ = g > 0 ? nb / g : 0;
  qgbits_ = 0;
  while ((1 << qgbits_) < g) ++qgbits_;
  qfend_ = ((qcur_ >> qgbits_) + 2) << qgbits_;    // (two levels only)
  qspill_mask_ = int64_t(g > 0 ? nb : qnb_) - 1;
  qslot_.assign(size_t(qnb_) + 1 + size_t(qnc_), QSlot{0, -1, {}});
  qcn_.assign(size_t(qnc_), 0);
  qpool_.clear();
  qfree_ = -1;
  qloc_.assign(n, -1);
  heap_.clear();
  qinlists_ = 0;
  pend_n_ = pend_head_ = 0;
  qbuilt_ = true;
  for (int i = 0; i < n; ++i) q_insert(i);
}

void Engine::tree_update(int i)
{
  if (!qbuilt_) return;    // during construction
  q_remove(i);
  if (prefetch_depth >= 2)
    q_defer(i);
  else
    q_insert(i);
}

// ------------------------------------------------------------------------------------------
// collisions
// ------------------------------------------------------------------------------------------
static inline void advance(Particle &a, double t, double g)
{
  set_motion(a, motion_at(a, t, g), t);
}

// TC model (Luding & McNamara 1998): a collision is elastic if a partner collided less than tc
// ago. Per-kind clocks (default): a pair collision looks at the partners' last pair collisions,
// a wall (base) collision at the particle's last wall (base) collision, so that a particle
// sliding along the wall (a wall hit every ~tc) still collides inelastically with others.
// Shared clock ("shared"): any collision of either partner counts, as in the original model;
// it turns the pair collisions of every wall-sliding particle elastic (doc/edmd.md).
double Particle::*Engine::tc_clock(EventType kind) const
{
  if (tc_shared_ || kind == kPair) return &Particle::t_last;
  return kind == kWall ? &Particle::t_wall : &Particle::t_base;
}

double Engine::restitution_tc(int i, int j, double c, double t, EventType kind) const
{
  if (tc_ > 0.0) {
    const auto clk = tc_clock(kind);
    if (t - p_[i].*clk < tc_) return 1.0;
    if (j >= 0 && t - p_[j].*clk < tc_) return 1.0;
  }
  return c;
}

void Engine::note_collision(int i, double t, EventType kind)
{
  Particle &a = p_[i];
  a.*tc_clock(kind) = t;
  ++a.count;
  single_[i].tw = kNaN;    // invalid
  // collapse detector, also with the TC model on (e.g. c_b = 0 leaves a particle bouncing on
  // the base with the round-off rebound speed, which TC cannot lift)
  if (t - a.burst_t > kBurstWindow) {
    a.burst_t = t;
    a.burst_n = 1;
  } else if (++a.burst_n > kBurstMax) {
    char msg[640];
    if (tc_ == 0.0)
      std::snprintf(msg, sizeof msg,
                    "inelastic collapse at t = %.9g: particle %d had %u collisions within %.1e "
                    "time units (z = %.4g, r = %.4g); remedy: enable the TC model, set [hard] "
                    "tc = 1e-4 (e.g. --set hard.tc=1e-4)",
                    t, i, a.burst_n, kBurstWindow, a.z, std::hypot(a.x, a.y));
    else
      std::snprintf(msg, sizeof msg,
                    "inelastic collapse at t = %.9g despite the TC model ([hard] tc = %g): "
                    "particle %d had %u collisions within %.1e time units (z = %.4g, r = %.4g); "
                    "remedy: use restitution coefficients > 0 or set a larger [hard] tc",
                    t, tc_, i, a.burst_n, kBurstWindow, a.z, std::hypot(a.x, a.y));
    throw CollapseError(msg);
  }
}

static inline int block_of(double t, double t0, double len, int nb)
{
  int b = int((t - t0) / len * nb);
  return std::clamp(b, 0, nb - 1);
}

void Engine::bin_pp(double x, double y, double z, const EnergySplit &de)
{
  const int iz = int(std::floor(z / scene_.dz));
  if (iz < 0 || iz >= nzb_) return;
  const int ir = std::min(nr_ - 1, int(std::sqrt(x * x + y * y) / scene_.dr));
  bin_pend_[bin_pend_n_++] = BinUpdate{bin_index(ir, iz), de.par, de.perp};
  if (bin_pend_n_ == kBinPend) flush_bins();
}

void Engine::flush_bins()
{
  for (int k = 0; k < bin_pend_n_; ++k) {
    BinPP &d = bin_d_[bin_pend_[k].b];
    d.par += bin_pend_[k].par;
    d.perp += bin_pend_[k].perp;
  }
  bin_pend_n_ = 0;
}

void Engine::check_bins_flushed() const
{
  if (bin_pend_n_ != 0)
    throw std::logic_error("granvib-edmd: profile bins read with updates pending (a reader called "
                           "inside run_until, not from poll)");
}

void Engine::apply_pair(int i, int j, double t)
{
  Particle &a = p_[i], &b = p_[j];
  advance(a, t, g_);
  advance(b, t, g_);
  double n[3] = {b.x - a.x, b.y - a.y, b.z - a.z};
  const double inv = 1.0 / std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  n[0] *= inv;
  n[1] *= inv;
  n[2] *= inv;
  const double c = restitution_tc(i, j, c_, t, kPair);
  double vi[3] = {a.vx, a.vy, a.vz}, vj[3] = {b.vx, b.vy, b.vz};
  EnergySplit de;
  const bool ok = collide_pp(1.0, c, n, vi, vj, &de);
  if (ok) {
    a.vx = vi[0], a.vy = vi[1], a.vz = vi[2];
    b.vx = vj[0], b.vy = vj[1], b.vz = vj[2];
  }
  note_collision(i, t, kPair);
  note_collision(j, t, kPair);
  if (started_ && !ended_) {
    ++led_.n_pp;
    if (c != c_) ++led_.n_tc_pp;
    if (ok) {
      led_.pp_par.add(de.par);
      led_.pp_perp.add(de.perp);
      const int k = block_of(t, win_.start, win_.end - win_.start, int(blk_par_.size()));
      blk_par_[k] += de.par;
      blk_perp_[k] += de.perp;
      if (attribute_particles_) {    // as LAMMPS' per-atom power: half at each centre
        const EnergySplit half{0.5 * de.par, 0.5 * de.perp};
        bin_pp(a.x, a.y, a.z, half);
        bin_pp(b.x, b.y, b.z, half);
      } else {
        bin_pp(0.5 * (a.x + b.x), 0.5 * (a.y + b.y), 0.5 * (a.z + b.z), de);
      }
    }
  }
  if (on_collision) on_collision(on_collision_ctx, kPair, i, j, t);
}

void Engine::apply_wall(int i, double t)
{
  Particle &a = p_[i];
  advance(a, t, g_);
  const double r = std::sqrt(a.x * a.x + a.y * a.y);
  const double rhat[3] = {a.x / r, a.y / r, 0.0};
  double v[3] = {a.vx, a.vy, a.vz};
  const double cr = restitution_tc(i, -1, cw_, t, kWall);
  double de = collide_wall(1.0, cr, rhat, v);
  const double vn = v[0] * rhat[0] + v[1] * rhat[1];
  if (vn > -kMinRebound) {
    v[0] -= (vn + kMinRebound) * rhat[0];
    v[1] -= (vn + kMinRebound) * rhat[1];
    de = 0.5 * ((v[0] * v[0] + v[1] * v[1]) - (a.vx * a.vx + a.vy * a.vy));
  }
  a.vx = v[0];
  a.vy = v[1];
  note_collision(i, t, kWall);
  if (started_ && !ended_) {
    ++led_.n_wall;
    if (cr != cw_) ++led_.n_tc_wall;
    led_.pw.add(de);
    blk_pw_[block_of(t, win_.start, win_.end - win_.start, int(blk_pw_.size()))] += de;
  }
  if (on_collision) on_collision(on_collision_ctx, kWall, i, -1, t);
}

void Engine::apply_base(int i, double t, double vb)
{
  Particle &a = p_[i];
  advance(a, t, g_);
  double v[3] = {a.vx, a.vy, a.vz};
  const double vz0 = a.vz;
  const double cr = restitution_tc(i, -1, cb_, t, kBase);
  double de = collide_base(1.0, cr, vb, v);
  if (v[2] - vb < kMinRebound) {
    v[2] = vb + kMinRebound;
    de = 0.5 * (v[2] * v[2] - vz0 * vz0);
  }
  a.vz = v[2];
  note_collision(i, t, kBase);
  if (started_ && !ended_) {
    ++led_.n_base;
    if (cr != cb_) ++led_.n_tc_base;
    led_.pb.add(de);
    led_.base_impulse.add(a.vz - vz0);
    blk_pb_[block_of(t, win_.start, win_.end - win_.start, int(blk_pb_.size()))] += de;
  }
  if (on_collision) on_collision(on_collision_ctx, kBase, i, -1, t);
}

void Engine::apply_cell(int i, int face)
{
  Particle &a = p_[i];
  // face 0..5 = -x, +x, -y, +y, -z, +z (a table, not a switch: an indirect jump mispredicts)
  static constexpr int8_t kStep[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0},
                                         {0, 1, 0},  {0, 0, -1}, {0, 0, 1}};
  if (face >= 0 && face < 6) {
    a.ix += kStep[face][0];
    a.iy += kStep[face][1];
    a.iz += kStep[face][2];
  }
  cell_remove(i);
  if (a.iz + 1 >= nz_) grow_z(a.iz + 1);    // the layer above must exist (scans)
  cell_insert(i, cell_of(a.ix, a.iy, a.iz));
  if (started_ && !ended_) ++led_.n_cell;
  predict_after_cross(i, face);
}

// ------------------------------------------------------------------------------------------
// main loop
// ------------------------------------------------------------------------------------------
double Engine::next_global() const
{
  if (!started_) return win_.start;
  if (ended_) return kInf;
  return next_sample_ < t_end() ? next_sample_ : t_end();
}

void Engine::handle_global(double t)
{
  if (!started_) {
    started_ = true;
    e_start_ = energies_at(t);
    next_sample_ = t;
    return;
  }
  if (next_sample_ < t_end()) {
    sample(t);
    next_sample_ = win_.start + double(nsamples_) * scene_.sample_interval;
    return;
  }
  e_end_ = energies_at(t);
  ended_ = true;
}

void Engine::sample(double t)
{
  const int n = int(p_.size());
  constexpr int kAhead = 16;    // records ahead: the sweep streams them from memory at large N
  for (int i = 0; i < n; ++i) {
    if (i + kAhead < n) prefetch(&p_[size_t(i + kAhead)]);
    const Motion a = motion_at(p_[i], t, g_);    // without copying the whole particle
    tsum_[0] += a.vx * a.vx;
    tsum_[1] += a.vy * a.vy;
    tsum_[2] += a.vz * a.vz;
    const int iz = int(std::floor(a.z / scene_.dz));
    if (iz < 0 || iz >= nzb_) continue;
    const int ir = std::min(nr_ - 1, int(std::sqrt(a.x * a.x + a.y * a.y) / scene_.dr));
    const size_t b = bin_index(ir, iz);
    BinSample &s = bin_s_[b];
    s.n += 1.0;
    s.v2[0] += a.vx * a.vx;
    s.v2[1] += a.vy * a.vy;
    s.v2[2] += a.vz * a.vz;
  }
  ++nsamples_;
}

int Engine::step(double t_stop)
{
  if (ended_) return 0;
  const int i = queue_top();
  const double te = i >= 0 ? sched_[i].ev.t : kInf;
  const double tg = next_global();
  if (tg <= te) {
    if (tg >= t_stop) return 0;
    handle_global(tg);
    return 1;
  }
  if (te >= t_stop) return 0;
  prefetch_next();
  const Event e = sched_[i].ev;
  if (e.t > now_) now_ = e.t;
  ++events_;
  switch (e.type) {
  case kPair: {
    const int j = e.partner;
    if (p_[j].count != e.pcount) {
      if (started_ && !ended_) ++led_.n_stale;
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
  default: predict(i); break;
  }
  if (reorder_every && events_ % reorder_every == 0) reorder();
  if ((events_ & 0xFFFFF) == 0) {
    if (stuck_t_ >= 0.0 && now_ - stuck_t_ <= 1e-12 * std::max(1.0, now_))
      throw CollapseError("inelastic collapse: simulated time stopped advancing at t = " +
                          std::to_string(now_) +
                          "; remedy: set [hard] tc = 1e-4 (e.g. --set hard.tc=1e-4)");
    stuck_t_ = now_;
  }
  return 2;
}

bool Engine::run_until(double t_stop)
{
  const BinFlush guard{this};    // also when step throws (collapse)
  uint64_t since_poll = 0;
  for (;;) {
    const int r = step(t_stop);
    if (r == 0) return ended_;
    if (poll && ++since_poll >= 4096) {
      since_poll = 0;
      flush_bins();    // poll may save a checkpoint
      if (poll(poll_ctx)) return ended_;
    }
  }
}

void Engine::run_events(uint64_t n)
{
  const BinFlush guard{this};
  const uint64_t target = events_ + n;
  while (events_ < target && step(kInf) != 0) {
  }
}

// ------------------------------------------------------------------------------------------
// results and output
// ------------------------------------------------------------------------------------------
static void block_ratio(const std::vector<double> &num, const std::vector<double> &den,
                        double *mean, double *err)
{
  const size_t nb = num.size();
  std::vector<double> r;
  for (size_t k = 0; k < nb; ++k)
    if (den[k] != 0.0) r.push_back(-num[k] / den[k]);
  if (r.size() < 2) {
    *mean = r.empty() ? 0.0 : r[0];
    *err = 0.0;
    return;
  }
  double m = 0;
  for (double x : r) m += x;
  m /= double(r.size());
  double v = 0;
  for (double x : r) v += (x - m) * (x - m);
  v /= double(r.size() - 1);
  *mean = m;
  *err = std::sqrt(v / double(r.size()));
}

Results Engine::results() const
{
  Results R;
  const double T = ended_ ? win_.end - win_.start : std::max(0.0, now_ - win_.start);
  R.time = T;
  R.n_pp = led_.n_pp;
  R.n_wall = led_.n_wall;
  R.n_base = led_.n_base;
  R.n_cell = led_.n_cell;
  R.n_stale = led_.n_stale;
  R.n_tc_pp = led_.n_tc_pp;
  R.n_tc_wall = led_.n_tc_wall;
  R.n_tc_base = led_.n_tc_base;
  const double spar = led_.pp_par.value(), sperp = led_.pp_perp.value();
  const double spw = led_.pw.value(), spb = led_.pb.value();
  if (T > 0) {
    R.P_b = spb / T;
    R.D_pp = (spar + sperp) / T;
    R.D_pp_par = spar / T;
    R.D_pp_perp = sperp / T;
    R.D_pw = spw / T;
    R.base_force_mean = led_.base_impulse.value() / T;
  }
  const Energies e1 = ended_ ? e_end_ : energies_at(now_);
  if (started_) {
    R.delta_Phi = e1.Phi - e_start_.Phi;
    R.delta_K_par = e1.K_par - e_start_.K_par;
    R.delta_K_perp = e1.K_perp - e_start_.K_perp;
  }
  R.beta = spar != 0.0 ? -sperp / spar : 0.0;
  R.beta_wall = spb != 0.0 ? -spw / spb : 0.0;
  double m;
  block_ratio(blk_perp_, blk_par_, &m, &R.beta_err);
  block_ratio(blk_pw_, blk_pb_, &m, &R.beta_wall_err);
  // balances: sum of collision energy changes = Delta K + Delta Phi
  R.par_residual_abs = (spar + spb) - (R.delta_K_par + R.delta_Phi);
  R.perp_residual_abs = (sperp + spw) - R.delta_K_perp;
  const double np = std::fabs(spar) + std::fabs(spb) + std::fabs(R.delta_K_par) +
                    std::fabs(R.delta_Phi);
  const double nq = std::fabs(sperp) + std::fabs(spw) + std::fabs(R.delta_K_perp);
  R.par_residual = np > 0 ? R.par_residual_abs / np : 0.0;
  R.perp_residual = nq > 0 ? R.perp_residual_abs / nq : 0.0;
  const double ns = double(nsamples_) * double(p_.size());
  for (int a = 0; a < 3; ++a) R.T[a] = ns > 0 ? tsum_[a] / ns : 0.0;
  R.samples = nsamples_;
  return R;
}

static std::string num(double v)
{
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

static std::string csvnum(double v)
{
  if (!std::isfinite(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string Engine::summary_json(double wall_seconds, uint64_t events, uint64_t collisions) const
{
  const Results R = results();
  const uint64_t coll = R.n_pp + R.n_wall + R.n_base;
  std::ostringstream o;
  o << "{\n  \"engine\": \"hard\",\n  \"version\": 1,\n  \"scene\": " << scene_.to_json()
    << ",\n  \"time\": " << num(R.time) << ",\n  \"t_start\": " << num(win_.start)
    << ",\n  \"t_end\": " << num(t_end()) << ",\n  \"window\": {\"start\": " << num(win_.start) << ", \"end\": " << num(win_.end) << ", \"block\": " << num(win_.block) << ", \"blocks\": " << win_.blocks << ", \"periods_per_block\": " << win_.periods_per_block << ", \"period\": " << num(1.0 / scene_.frequency) << "}" << ",\n  \"finished\": " << (ended_ ? "true" : "false")
    << ",\n  \"counts\": {\"pp\": " << R.n_pp << ", \"wall\": " << R.n_wall
    << ", \"base\": " << R.n_base << ", \"cell\": " << R.n_cell << ", \"stale\": " << R.n_stale
    << ", \"total\": " << (coll + R.n_cell) << ", \"tc_elastic_pp\": " << R.n_tc_pp
    << ", \"tc_elastic_wall\": " << R.n_tc_wall << ", \"tc_elastic_base\": " << R.n_tc_base
    << "},\n  \"P_b\": " << num(R.P_b)
    << ",\n  \"D_pp\": " << num(R.D_pp) << ",\n  \"D_pp_par\": " << num(R.D_pp_par)
    << ",\n  \"D_pp_perp\": " << num(R.D_pp_perp) << ",\n  \"D_pw\": " << num(R.D_pw)
    << ",\n  \"delta_Phi\": " << num(R.delta_Phi) << ",\n  \"delta_K_par\": " << num(R.delta_K_par)
    << ",\n  \"delta_K_perp\": " << num(R.delta_K_perp) << ",\n  \"beta\": " << num(R.beta)
    << ",\n  \"beta_err\": " << num(R.beta_err) << ",\n  \"beta_wall\": " << num(R.beta_wall)
    << ",\n  \"beta_wall_err\": " << num(R.beta_wall_err)
    << ",\n  \"balance\": {\"par_residual\": " << num(R.par_residual)
    << ", \"perp_residual\": " << num(R.perp_residual)
    << ", \"par_residual_abs\": " << num(R.par_residual_abs)
    << ", \"perp_residual_abs\": " << num(R.perp_residual_abs) << "},\n  \"base_force_mean\": "
    << num(R.base_force_mean) << ",\n  \"base_force_expected\": "
    << num(double(p_.size()) * g_) << ",\n  \"T\": {\"x\": " << num(R.T[0])
    << ", \"y\": " << num(R.T[1]) << ", \"z\": " << num(R.T[2])
    << "},\n  \"samples\": " << R.samples << ",\n  \"performance\": {\"wall_seconds\": "
    << num(wall_seconds) << ", \"events\": " << events << ", \"events_per_second\": "
    << num(wall_seconds > 0 ? double(events) / wall_seconds : 0.0)
    << ", \"collisions_per_second\": "
    << num(wall_seconds > 0 ? double(collisions) / wall_seconds : 0.0)
    << ", \"collisions\": " << collisions << ", \"scheduler\": {\"full_scans\": "
    << stats_.full_scans << ", \"stale_memo\": " << stats_.stale_memo
    << ", \"stale_rescan\": " << stats_.stale_rescan << ", \"cross_memo\": " << stats_.cross_memo
    << ", \"cross_rescan\": " << stats_.cross_rescan << "}}\n}\n";
  return o.str();
}

std::string Engine::profiles_rz_csv() const
{
  check_bins_flushed();
  const Results R = results();
  std::ostringstream o;
  o << "r,z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp\n";
  o << "# GRANVIB EDMD profiles on annular (r; z) bins: r and z = bin centres (d); z from the mean "
       "base height\n"
       "# eta = packing fraction <n> pi d^3 / (6 V); T_a = m <v_a^2> (m g d); nan if the bin was "
       "never occupied\n"
       "# D_pp_par and D_pp_perp = sum of pair-collision energy changes binned (attribution = "
    << scene_.attribution
    << ": contact = at the contact point, particles = half at each centre) / (t V)  (m g d / "
       "(d^3 sqrt(d/g)))\n"
       "# t = "
    << num(R.time) << "; samples = " << nsamples_ << "; dr = " << scene_.dr
    << "; dz = " << scene_.dz << "; R = " << scene_.radius << "\n";
  const double R2 = scene_.radius;
  for (int ir = 0; ir < nr_; ++ir) {
    const double r0 = ir * scene_.dr, r1 = std::min(R2, (ir + 1) * scene_.dr);
    const double rc = 0.5 * (r0 + r1);
    for (int iz = 0; iz < nzb_; ++iz) {
      const size_t b = bin_index(ir, iz);
      const double V = kPi * (r1 * r1 - r0 * r0) * scene_.dz;
      const BinSample &s = bin_s_[b];
      const double n = s.n;
      const double eta = nsamples_ ? n / double(nsamples_) * (kPi / 6.0) / V : 0.0;
      const double nan = std::nan("");
      o << csvnum(rc) << ',' << csvnum((iz + 0.5) * scene_.dz) << ',' << csvnum(eta) << ','
        << csvnum(n > 0 ? s.v2[0] / n : nan) << ',' << csvnum(n > 0 ? s.v2[1] / n : nan) << ','
        << csvnum(n > 0 ? s.v2[2] / n : nan) << ','
        << csvnum(R.time > 0 ? bin_d_[b].par / (R.time * V) : 0.0) << ','
        << csvnum(R.time > 0 ? bin_d_[b].perp / (R.time * V) : 0.0) << '\n';
    }
  }
  return o.str();
}

std::string Engine::profiles_z_csv() const
{
  check_bins_flushed();
  const Results R = results();
  std::ostringstream o;
  o << "z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp\n";
  o << "# GRANVIB EDMD profiles on z slices (bin centres in d; z from the mean base height)\n"
       "# eta = <n> pi d^3 / (6 pi R^2 dz); T_a = m <v_a^2> over the slice (m g d)\n"
       "# D_pp_par(z) and D_pp_perp(z) = 2 pi Int D(r,z) r dr = slice sum / (t dz) (m g d / (d "
       "sqrt(d/g))); Sum D(z) dz = D_pp\n"
       "# t = "
    << num(R.time) << "; samples = " << nsamples_ << "; dz = " << scene_.dz << "\n";
  for (int iz = 0; iz < nzb_; ++iz) {
    double n = 0, v2[3] = {0, 0, 0}, dp = 0, dq = 0;
    for (int ir = 0; ir < nr_; ++ir) {
      const size_t b = bin_index(ir, iz);
      n += bin_s_[b].n;
      for (int a = 0; a < 3; ++a) v2[a] += bin_s_[b].v2[a];
      dp += bin_d_[b].par;
      dq += bin_d_[b].perp;
    }
    const double V = kPi * scene_.radius * scene_.radius * scene_.dz;
    const double nan = std::nan("");
    o << csvnum((iz + 0.5) * scene_.dz) << ','
      << csvnum(nsamples_ ? n / double(nsamples_) * (kPi / 6.0) / V : 0.0) << ','
      << csvnum(n > 0 ? v2[0] / n : nan) << ',' << csvnum(n > 0 ? v2[1] / n : nan) << ','
      << csvnum(n > 0 ? v2[2] / n : nan) << ','
      << csvnum(R.time > 0 ? dp / (R.time * scene_.dz) : 0.0) << ','
      << csvnum(R.time > 0 ? dq / (R.time * scene_.dz) : 0.0) << '\n';
  }
  return o.str();
}

// ------------------------------------------------------------------------------------------
// checkpoint (binary, versioned)
// ------------------------------------------------------------------------------------------
namespace {
constexpr char kMagic[8] = {'G', 'V', 'E', 'D', 'M', 'D', 'C', 'K'};
// 5: per-kind TC clocks; 6: PairMemo; 7: cell link in Particle; 8: no back links (singly linked);
// 9: profile bins z-major (Engine::bin_index); 10: cell heads in tiles (CellTiles)
// 11: Sched (event and memo in one record); 12: layers innermost in the cell index (stacks)
// 13: profile bins as records (Engine::BinSample, BinPP)
constexpr uint32_t kVersion = 13;

struct Writer {
  std::ofstream &f;
  template <class T> void pod(const T &v) { f.write(reinterpret_cast<const char *>(&v), sizeof v); }
  template <class T, class A> void vec(const std::vector<T, A> &v)
  {
    const uint64_t n = v.size();
    pod(n);
    if (n) f.write(reinterpret_cast<const char *>(v.data()), std::streamsize(n * sizeof(T)));
  }
  void str(const std::string &s)
  {
    const uint64_t n = s.size();
    pod(n);
    f.write(s.data(), std::streamsize(n));
  }
};
struct Reader {
  std::ifstream &f;
  std::string path;
  void check()
  {
    if (!f) throw std::runtime_error(path + ": truncated or unreadable checkpoint");
  }
  template <class T> void pod(T &v)
  {
    f.read(reinterpret_cast<char *>(&v), sizeof v);
    check();
  }
  template <class T, class A> void vec(std::vector<T, A> &v)
  {
    uint64_t n = 0;
    pod(n);
    if (n > (uint64_t(1) << 34)) throw std::runtime_error(path + ": corrupt checkpoint");
    v.resize(n);
    if (n) f.read(reinterpret_cast<char *>(v.data()), std::streamsize(n * sizeof(T)));
    check();
  }
  void str(std::string &s)
  {
    uint64_t n = 0;
    pod(n);
    if (n > (uint64_t(1) << 30)) throw std::runtime_error(path + ": corrupt checkpoint");
    s.resize(n);
    f.read(s.data(), std::streamsize(n));
    check();
  }
};
}    // namespace

void Engine::save(const std::string &path) const
{
  check_bins_flushed();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write checkpoint " + tmp);
    Writer w{f};
    f.write(kMagic, 8);
    w.pod(kVersion);
    w.str(scene_.to_toml());
    w.pod(now_);
    w.pod(started_);
    w.pod(ended_);
    w.pod(next_sample_);
    w.pod(events_);
    w.pod(collisions_);
    w.pod(e_start_);
    w.pod(e_end_);
    w.pod(led_);
    w.pod(wall_before);
    w.pod(events_before);
    w.pod(nz_);
    w.vec(p_);
    w.vec(sched_);
    w.vec(head_);
    w.vec(blk_par_);
    w.vec(blk_perp_);
    w.vec(blk_pw_);
    w.vec(blk_pb_);
    w.vec(bin_s_);
    w.vec(bin_d_);
    w.pod(tsum_);
    w.pod(nsamples_);
    w.pod(stuck_events_);
    w.pod(stuck_t_);
    f.write(kMagic, 8);
    if (!f) throw std::runtime_error("cannot write checkpoint " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot rename checkpoint to " + path);
}

Engine Engine::load(const std::string &path)
{
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open checkpoint");
  Reader r{f, path};
  char magic[8];
  f.read(magic, 8);
  r.check();
  if (std::memcmp(magic, kMagic, 8) != 0) throw std::runtime_error(path + ": not a checkpoint");
  uint32_t ver = 0;
  r.pod(ver);
  if (ver != kVersion)
    throw std::runtime_error(path + ": checkpoint version " + std::to_string(ver) +
                             " not supported (expected " + std::to_string(kVersion) + ")");
  std::string text;
  r.str(text);
  Engine e;
  e.scene_ = parse_scene(text, path + " (embedded scene)");
  e.init_common();
  r.pod(e.now_);
  r.pod(e.started_);
  r.pod(e.ended_);
  r.pod(e.next_sample_);
  r.pod(e.events_);
  r.pod(e.collisions_);
  r.pod(e.e_start_);
  r.pod(e.e_end_);
  r.pod(e.led_);
  r.pod(e.wall_before);
  r.pod(e.events_before);
  r.pod(e.nz_);
  if (e.nz_ >= 1 && e.nz_ < (1 << 20)) e.tiles_ = CellTiles(e.nx_, e.ny_, e.nz_ + 1);
  r.vec(e.p_);
  r.vec(e.sched_);
  e.reset_singles();
  r.vec(e.head_);
  if (e.nz_ < 1 || e.head_.size() != e.ncells())
    throw std::runtime_error(path + ": inconsistent checkpoint (cells)");
  e.size_scan();
  r.vec(e.blk_par_);
  r.vec(e.blk_perp_);
  r.vec(e.blk_pw_);
  r.vec(e.blk_pb_);
  r.vec(e.bin_s_);
  r.vec(e.bin_d_);
  r.pod(e.tsum_);
  r.pod(e.nsamples_);
  r.pod(e.stuck_events_);
  r.pod(e.stuck_t_);
  f.read(magic, 8);
  r.check();
  if (std::memcmp(magic, kMagic, 8) != 0) throw std::runtime_error(path + ": corrupt checkpoint");
  const size_t nbins = size_t(e.nr_) * size_t(e.nzb_);
  if (e.p_.size() != size_t(e.scene_.particles) || e.sched_.size() != e.p_.size() ||
      e.bin_s_.size() != nbins || e.bin_d_.size() != nbins)
    throw std::runtime_error(path + ": inconsistent checkpoint");
  e.check_loaded(path);
  // a pending base event's base velocity is in the wall/base cache, which is not stored:
  // recomputed from the particle's state (the same bits as when it was predicted)
  for (size_t i = 0; i < e.p_.size(); ++i)
    if (e.sched_[i].ev.type == kBase) {
      SingleCache &sc = e.single_[i];
      e.singles(int(i));
      sc.tb = e.predict_base(int(i), &sc.vb);
    }
  e.tree_build();
  return e;
}

// A loaded state must be one the engine could have made: every index in range, every particle
// exactly once in the list of the cell it names, inside the grid (a walk of a corrupted list
// would loop or leave the arrays). O(N + cells); a file that fails is refused with what failed.
void Engine::check_loaded(const std::string &path) const
{
  const auto bad = [&](const std::string &what) {
    throw std::runtime_error(path + ": inconsistent checkpoint (" + what + ")");
  };
  const int n = int(p_.size());
  // a cell inside the grid, below its (empty) top layer: its 27 neighbours exist
  const auto in_grid = [&](int c) {
    if (c < 0 || size_t(c) >= ncells()) return false;
    int ix, iy, iz;
    tiles_.coords(c, &ix, &iy, &iz);
    return ix >= 0 && ix < nx_ && iy >= 0 && iy < ny_ && iz >= 0 && iz + 1 < nz_;
  };
  for (int i = 0; i < n; ++i) {
    const Particle &a = p_[i];
    if (a.next < -1 || a.next >= n) bad("cell list link of particle " + std::to_string(i));
    if (!in_grid(a.cell) || a.cell != cell_of(a.ix, a.iy, a.iz))
      bad("cell of particle " + std::to_string(i));
    const Event &ev = sched_[i].ev;
    // no event (t = inf), or one whose cell (the prefetch reads around it) is inside the grid
    const bool ok =
        ev.type == kNone
            ? !(ev.t < kInf)
            : in_grid(ev.cell) &&
                  (ev.type == kWall || ev.type == kBase ||
                   (ev.type == kPair && ev.partner >= 0 && ev.partner < n && ev.partner != i) ||
                   (ev.type == kCell && ev.partner >= 0 && ev.partner < 6));
    if (!ok) bad("event of particle " + std::to_string(i));
    const PairMemo &m = sched_[i].memo;
    if (m.k1 < -1 || m.k1 >= n || m.k2 < -1 || m.k2 >= n)
      bad("pair memo of particle " + std::to_string(i));
  }
  std::vector<char> seen(size_t(n), 0);
  size_t listed = 0;
  for (size_t c = 0; c < head_.size(); ++c)
    for (int k = head_[c]; k != -1; k = p_[size_t(k)].next) {
      if (k < 0 || k >= n) bad("cell head " + std::to_string(c));
      if (seen[size_t(k)] || size_t(p_[size_t(k)].cell) != c)
        bad("particle " + std::to_string(k) + " in the list of cell " + std::to_string(c));
      seen[size_t(k)] = 1;
      ++listed;
    }
  if (listed != size_t(n)) bad(std::to_string(n - listed) + " particles in no cell list");
}

}    // namespace granvib::edmd
