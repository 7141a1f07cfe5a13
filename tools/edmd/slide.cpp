// GRANVIB EDMD: sliding on the wall: the pair and cell predictors (slide.h).
#include "slide.h"

#include <algorithm>

namespace granvib::edmd {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr int kMaxSteps = 400;

struct Kin {
  double x, y, z, vx, vy, vz;
};
inline Kin kin_at(const Particle &q, double t, double g, double w)
{
  const double d = t - q.t;
  if (w == 0.0 && !sliding(q))
    return {q.x + q.vx * d, q.y + q.vy * d, q.z + (q.vz * d - 0.5 * g * d * d),
            q.vx,           q.vy,           q.vz - g * d};
  const double th = w * d, c = std::cos(th), s = std::sin(th);
  return {q.x * c - q.y * s,   q.x * s + q.y * c,   q.z + (q.vz * d - 0.5 * g * d * d),
          q.vx * c - q.vy * s, q.vx * s + q.vy * c, q.vz - g * d};
}
}    // namespace

double predict_pair_slide(const Particle &a, const Particle &b, double g, double t_max,
                          double *reached)
{
  const double tr = a.t >= b.t ? a.t : b.t;
  const double wa = sliding(a) ? slide_omega(a) : 0.0, wb = sliding(b) ? slide_omega(b) : 0.0;
  // bounds: relative speed V (the horizontal speeds and the relative v_z are constant) and the
  // relative horizontal acceleration A (centripetal, w^2 r)
  const double ua = std::sqrt(a.vx * a.vx + a.vy * a.vy), ub = std::sqrt(b.vx * b.vx + b.vy * b.vy);
  const Kin ka0 = kin_at(a, tr, g, wa), kb0 = kin_at(b, tr, g, wb);
  const double V = std::fabs(kb0.vz - ka0.vz) + (ua + ub);    // (grouped: symmetric in a, b)
  const double A = std::fabs(wa) * ua + std::fabs(wb) * ub;
  double tau = 0.0;
  const double limit = t_max - tr;
  if (reached) *reached = t_max;
  for (int it = 0; it < kMaxSteps; ++it) {
    const Kin ka = it == 0 ? ka0 : kin_at(a, tr + tau, g, wa);
    const Kin kb = it == 0 ? kb0 : kin_at(b, tr + tau, g, wb);
    const double dx = kb.x - ka.x, dy = kb.y - ka.y, dz = kb.z - ka.z;
    const double dvx = kb.vx - ka.vx, dvy = kb.vy - ka.vy, dvz = kb.vz - ka.vz;
    const double D2 = dx * dx + dy * dy + dz * dz, f = D2 - 1.0;
    const double f1 = 2.0 * (dx * dvx + dy * dvy + dz * dvz);
    if (f <= 0.0 && f1 < 0.0) return tr + tau;    // touching (by round-off) and approaching
    if (V == 0.0) return kInf;                    // no relative motion
    const double D = std::sqrt(D2);
    // certainly no contact before the limit: the distance shrinks at most at speed V
    if (D - 1.0 > V * (limit - tau)) return kInf;
    const double H = (D + 1.0) / V;    // the step's cap (the bound below holds over it)
    const double F = 2.0 * (D + V * H) * A;
    const double fp = f > 0.0 ? f : 0.0;
    const double disc = std::sqrt(f1 * f1 + 2.0 * F * fp);
    double s;
    if (f1 <= 0.0)
      s = disc - f1 > 0.0 ? 2.0 * fp / (disc - f1) : 0.0;
    else
      s = F > 0.0 ? (f1 + disc) / F : kInf;
    if (!(s <= H)) s = H;
    const double next = tau + s;
    if (f1 < 0.0 && !(tr + next > tr + tau)) return tr + tau;    // converged to the root
    if (!(s > 0.0)) s = 1e-15 * (1.0 + std::fabs(tr + tau));    // a tangency: step over it
    tau += s;
    if (tau > limit) return kInf;
  }
  if (reached) *reached = tr + tau;
  return kInf;
}

double slide_cell_crossing(const Particle &q, double now, const CellGrid &grid, int *face)
{
  const Motion m = slide_motion_at(q, now, 1.0);    // (x, y only: g does not enter them)
  const double w = slide_omega(q), aw = std::fabs(w);
  *face = -1;
  if (w == 0.0) return kInf;
  const double r = std::sqrt(m.x * m.x + m.y * m.y), phi0 = std::atan2(m.y, m.x);
  const double sg = w > 0.0 ? 1.0 : -1.0;
  double best = kInf;
  // the angle from phi0 to phi in the direction of motion, in [0, 2 pi) (within 1e-12 of a full
  // turn: the particle is at that point already, by round-off)
  const auto ahead = [&](double phi) {
    double d = std::fmod((phi - phi0) * sg, kTwoPi);
    if (d < 0.0) d += kTwoPi;
    if (d > kTwoPi - 1e-12) d = 0.0;
    return d;
  };
  const auto consider = [&](double d, int f) {
    const double t = d / aw;
    if (t < best) best = t, *face = f;
  };
  const double xlo = grid.x0 + q.ix * grid.cx, xhi = xlo + grid.cx;
  const double ylo = grid.y0 + q.iy * grid.cy, yhi = ylo + grid.cy;
  // +x face (leaving with v_x > 0): cos(phi) = xhi / r where sin(phi) has the sign of -w
  if (q.ix < grid.nx - 1) {
    if (m.x >= xhi && m.vx > 0.0) consider(0.0, 1);
    else if (std::fabs(xhi) <= r) consider(ahead(-sg * std::acos(xhi / r)), 1);
  }
  if (q.ix > 0) {    // -x face (v_x < 0): sin(phi) has the sign of w
    if (m.x <= xlo && m.vx < 0.0) consider(0.0, 0);
    else if (std::fabs(xlo) <= r) consider(ahead(sg * std::acos(xlo / r)), 0);
  }
  if (q.iy < grid.ny - 1) {    // +y face (v_y > 0): cos(phi) has the sign of w
    if (m.y >= yhi && m.vy > 0.0) consider(0.0, 3);
    else if (std::fabs(yhi) <= r) {
      const double s = std::asin(yhi / r);
      consider(ahead(w > 0.0 ? s : kTwoPi / 2 - s), 3);
    }
  }
  if (q.iy > 0) {    // -y face (v_y < 0): cos(phi) has the sign of -w
    if (m.y <= ylo && m.vy < 0.0) consider(0.0, 2);
    else if (std::fabs(ylo) <= r) {
      const double s = std::asin(ylo / r);
      consider(ahead(w > 0.0 ? kTwoPi / 2 - s : s), 2);
    }
  }
  return *face < 0 ? kInf : now + best;
}

}    // namespace granvib::edmd
