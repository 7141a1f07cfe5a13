// GRANVIB EDMD: predictors. Every prediction is a function of stored states only, from canonical
// reference times (a pair from max(t_i, t_j), a single particle from t_i), never from "now", so
// any correct scheduler produces bit-identical event times (the reference scheduler in the tests
// relies on it). Cell crossings are bookkeeping, not physics: they are predicted from now.
#ifndef GRANVIB_EDMD_PREDICT_H
#define GRANVIB_EDMD_PREDICT_H

#include "base.h"
#include "base_flight.h"
#include "cell_grid.h"
#include "granvib_physics.h"
#include "records.h"
#include "slide.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace granvib::edmd {

class Tails;

// earliest collision time of the pair (kInf if none); sigma2: the square of the contact
// distance (r_a + r_b)^2, 1 for unit spheres
inline double predict_pair(const Particle &a, const Particle &b, double g, double sigma2 = 1.0)
{
  // advance the earlier of the two to the later reference time (the other moves by exactly 0,
  // which leaves its coordinates bit-identical): symmetric in (a, b), independent of "now"
  const double tr = a.t >= b.t ? a.t : b.t;
  const double da = tr - a.t, db = tr - b.t;
  const double hg = 0.5 * g;
  const double dx = (b.x + b.vx * db) - (a.x + a.vx * da);
  const double dy = (b.y + b.vy * db) - (a.y + a.vy * da);
  const double dz = (b.z + b.vz * db - hg * db * db) - (a.z + a.vz * da - hg * da * da);
  const double dvx = b.vx - a.vx;
  const double dvy = b.vy - a.vy;
  const double dvz = (b.vz - g * db) - (a.vz - g * da);
  const double bb = dx * dvx + dy * dvy + dz * dvz;
  if (bb >= 0.0) return kInf;
  const double cc = dx * dx + dy * dy + dz * dz - sigma2;
  if (cc <= 0.0) return tr;    // touching/overlapping by round-off and approaching
  const double v2 = dvx * dvx + dvy * dvy + dvz * dvz;
  const double disc = bb * bb - v2 * cc;
  if (disc <= 0.0) return kInf;
  return tr + cc / (-bb + std::sqrt(disc));
}

// earliest wall contact (centre at r = rw; kInf if none), from t_a
inline double predict_wall(const Particle &a, double rw)
{
  const double u2 = a.vx * a.vx + a.vy * a.vy;
  if (u2 == 0.0) return kInf;
  const double pu = a.x * a.vx + a.y * a.vy;
  double cc = a.x * a.x + a.y * a.y - rw * rw;
  if (cc >= 0.0 && pu > 0.0) return a.t;
  // on the wall by round-off and moving inward: the chord starts at the current point
  if (cc > 0.0) cc = 0.0;
  const double disc = pu * pu - u2 * cc;
  const double dt = (pu > 0.0) ? -cc / (pu + std::sqrt(disc)) : (-pu + std::sqrt(disc)) / u2;
  return a.t + dt;
}

// the base event of any particle: its base contact, or a riding particle's stroke end
inline double predict_base_any(const Particle &a, const Base &base, double g, double *vb)
{
  return riding(a) ? base.ride_end(a, g, vb) : base.contact(a, g, vb);
}

// the wall prediction and the base's lower bound ts of an invalid cache entry (tb unknown; a
// riding particle's ts is its stroke's end)
void fill_singles_curved(SingleCache &sc, const Particle &a, double rw, const Base &base,
                         double g);
inline void fill_singles(SingleCache &sc, const Particle &a, double rw, const Base &base,
                         double g)
{
  if (curved(a)) {    // one test on the free particles' path (slide.h)
    fill_singles_curved(sc, a, rw, base, g);
    return;
  }
  sc.tw = predict_wall(a, rw);
  const double h0 = a.z - 0.5 - base.amplitude;
  sc.ts = h0 > 0.0 ? a.t + first_descent(h0, a.vz, g) : a.t;
  sc.tb = kInf;    // not known yet (Engine::finish_memo)
}

// the next crossing of a face of the particle's cell after `now` (face 0..5 = -x, +x, -y, +y,
// -z, +z; kInf and -1 if none: the outer columns and rows are not left (unless the grid is
// periodic), the bottom layer not downwards); a sliding particle's x and y faces:
// slide_cell_crossing; kZ = false: the x and y faces only (a sine rider's z faces:
// ride_cell_crossing)
template <bool kCurved, bool kZ = true>
inline double predict_cell_t(const Particle &q, double now, const CellGrid &grid, double g,
                             int *face)
{
  struct {
    double x, y, z, vx, vy, vz;
    int ix, iy, iz;
  } a;
  if (kCurved && riding(q)) g = 0.0;    // z moves with the base (slide.h)
  {
    const double d = now - q.t;
    a.x = q.x + q.vx * d;
    a.y = q.y + q.vy * d;
    a.z = q.z + q.vz * d - 0.5 * g * d * d;
    a.vx = q.vx;
    a.vy = q.vy;
    a.vz = q.vz - g * d;
    a.ix = q.ix;
    a.iy = q.iy;
    a.iz = q.iz;
  }
  double best = kInf;
  int f = -1;
  if (kCurved && sliding(q)) {
    best = slide_cell_crossing(q, now, grid, &f) - now;
  } else if (a.vx > 0.0 && (a.ix < grid.nx - 1 || grid.periodic)) {
    const double t = std::max(0.0, (grid.x0 + (a.ix + 1) * grid.cx - a.x) / a.vx);
    if (t < best) best = t, f = 1;
  } else if (a.vx < 0.0 && (a.ix > 0 || grid.periodic)) {
    const double t = std::max(0.0, (grid.x0 + a.ix * grid.cx - a.x) / a.vx);
    if (t < best) best = t, f = 0;
  }
  if (kCurved && sliding(q)) {
    // (x and y faces above)
  } else if (a.vy > 0.0 && (a.iy < grid.ny - 1 || grid.periodic)) {
    const double t = std::max(0.0, (grid.y0 + (a.iy + 1) * grid.cy - a.y) / a.vy);
    if (t < best) best = t, f = 3;
  } else if (a.vy < 0.0 && (a.iy > 0 || grid.periodic)) {
    const double t = std::max(0.0, (grid.y0 + a.iy * grid.cy - a.y) / a.vy);
    if (t < best) best = t, f = 2;
  }
  if (kZ) {
    const double zl = grid.z0 + a.iz * grid.cz, zh = zl + grid.cz;
    double t = kInf;
    int fz = -1;
    bool up = false;
    if (a.vz > 0.0) {
      const double dh = zh - a.z;
      if (dh <= 0.0) {
        t = 0.0;
        up = true;
      } else {
        const double disc = a.vz * a.vz - 2.0 * g * dh;
        if (disc >= 0.0) {
          t = 2.0 * dh / (a.vz + std::sqrt(disc));
          up = true;
        }
      }
    }
    if (!up && a.iz > 0) {
      const double dl = std::max(0.0, a.z - zl);
      const double s = std::sqrt(a.vz * a.vz + 2.0 * g * dl);
      if (a.vz > 0.0)
        t = (a.vz + s) / g;
      else
        t = (dl == 0.0) ? 0.0 : 2.0 * dl / (s - a.vz);
      fz = 4;
    }
    if (up) fz = 5;
    if (fz >= 0 && t < best) best = t, f = fz;
  }
  *face = f;
  return f < 0 ? kInf : now + best;
}

double predict_cell_curved(const Particle &q, double now, const CellGrid &grid, const Fall &f,
                           int *face);
inline double predict_cell(const Particle &q, double now, const CellGrid &grid, const Fall &g,
                           int *face)
{
  if (curved(q)) return predict_cell_curved(q, now, grid, g, face);    // one test (slide.h)
  return predict_cell_t<false>(q, now, grid, g, face);
}

// earliest collision of a pair of any kinds of motion (kInf if none before t_max)
inline double predict_pair_any(const Particle &a, const Particle &b, const Fall &g,
                               double t_max = kInf, double *reached = nullptr)
{
  if (!curved(a) && !curved(b)) return predict_pair(a, b, g);
  return predict_pair_slide(a, b, g, t_max, reached);
}

// the entries whose partner has collided since are removed (the partner holds the pair)
inline void memo_drop_stale(PairMemo &m, const Particle *p)
{
  if (m.k2 >= 0 && p[m.k2].count != m.c2) m.t2 = kInf, m.k2 = -1;
  if (m.k1 >= 0 && p[m.k1].count != m.c1) {
    m.t1 = m.t2, m.k1 = m.k2, m.c1 = m.c2;
    m.t2 = kInf, m.k2 = -1;
  }
}

// Neighbour scan: the members of the cells are listed (CellGrid::gather into idx(); scan order:
// z, y, x, then the cell's list), then screened without branches (approaching, real root, cheap
// lower bound tau >= (r^2-1)/(-2 b) against the bound); only the survivors get the square root.
// The result is exactly that of evaluating predict_pair for every candidate in scan order and
// keeping the first strict minimum: the pair is advanced to max(t_i, t_j), where one of the two
// moves by exactly 0, which leaves it bit-identical. The particle itself is a candidate too: its
// relative velocity is 0, so b = 0, never approaching (leaving it out in the gather cost more).
class PairScan {
public:
  // room for a scan of up to n candidates (each particle listed at most once)
  void resize(size_t n);
  int32_t *idx() { return idx_.data(); }
  // Screen the n listed candidates of particle i against `bound` (a candidate dropped by the
  // screen collides after it, so the horizon becomes min(h, bound)), then merge the survivors
  // into the memo: the first strict minimum in scan order becomes t1 (exactly predict_pair's
  // value), an entry pushed out of the two slots lowers the horizon. simd: screen four at a time
  // (AVX2, where the CPU has it and the build has no FMA contraction; the same values bit for
  // bit).
  // slides: some particle is sliding (its pairs take predict_pair_slide, and the screen is
  // skipped: its ballistic bound does not hold for them)
  // tails: the tails' windows (tail.h; pairs with a particle in a tail take Tails::pair)
  void scan(const Particle *p, int i, int n, double bound, double now, const Fall &g, bool simd,
            bool slides, const Tails *tails, PairMemo *m);
  // images (Engine::scan_images sets it for one scan): p holds copies of the particles moved to
  // their periodic images next to particle i (the copy p[i] is i itself), each copy's `next` the
  // particle's index, which the memo gets
  bool images = false;
  // a polydisperse bed: the particles' radii (Extra::r, in the particles' numbering; with
  // images, a copy's index is its `next`), the contact distance of each pair r_i + r_j; null:
  // unit spheres
  const Extra *radii = nullptr;

private:

  void scan_slides(const Particle *p, int i, int n, double bound, double now, const Fall &g,
                   const Tails *tails, PairMemo *m);
  template <bool kFresh, bool kPoly = false>
  void scan_t(const Particle *p, int i, int n, double bound, double g, bool simd, PairMemo *m);
  std::vector<int32_t> idx_, sel_;    // candidates, survivors
  std::vector<double> s_[4];          // survivors: t_ref, b, r^2 - 1, discriminant
};

}    // namespace granvib::edmd

#endif
