// GRANVIB EDMD: sliding on the wall: the pair and cell predictors (slide.h).
#include "slide.h"

#include "collide.h"

#include <algorithm>

namespace granvib::edmd {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr int kMaxSteps = 400;

struct Kin {
  double x, y, z, vx, vy, vz;
};
// the state at t of a particle with angular speed w (0: not sliding) and vertical acceleration
// gz (0: riding a sawtooth stroke); a sine rider's z and v_z are the base's (slide.h: the same
// arithmetic as motion_of)
inline Kin kin_at(const Particle &q, double t, double gz, double w, const Fall &f)
{
  const double d = t - q.t;
  Kin k;
  if (!sliding(q)) {
    k = {q.x + q.vx * d, q.y + q.vy * d, q.z + (q.vz * d - 0.5 * gz * d * d),
         q.vx,           q.vy,           q.vz - gz * d};
  } else {
    const double th = w * d, c = std::cos(th), s = std::sin(th);
    k = {q.x * c - q.y * s,   q.x * s + q.y * c,   q.z + (q.vz * d - 0.5 * gz * d * d),
         q.vx * c - q.vy * s, q.vx * s + q.vy * c, q.vz - gz * d};
  }
  if (follow_rider(q, f)) ride_z(f.base, t, &k.z, &k.vz);
  return k;
}
}    // namespace

double predict_pair_slide(const Particle &a, const Particle &b, const Fall &fall, double t_max,
                          double *reached)
{
  const double g = fall.g;
  const double tr = a.t >= b.t ? a.t : b.t;
  const double wa = sliding(a) ? slide_omega(a) : 0.0, wb = sliding(b) ? slide_omega(b) : 0.0;
  const double ga = fall_g(a, g), gb = fall_g(b, g);
  // bounds: the horizontal speeds are constant, the relative v_z changes at the relative
  // vertical acceleration gr (0 unless one of the two rides; two sine riders share their z); the
  // relative acceleration's size is at most A (centripetal w^2 r, and gr)
  const double ua = std::sqrt(a.vx * a.vx + a.vy * a.vy), ub = std::sqrt(b.vx * b.vx + b.vy * b.vy);
  const bool sa = follow_rider(a, fall), sb = follow_rider(b, fall);
  const double gr = sa != sb ? fall.rider_accel_bound() : sa ? 0.0 : std::fabs(gb - ga);
  const double uab = ua + ub;    // (grouped: symmetric in a, b)
  const double A = std::fabs(wa) * ua + std::fabs(wb) * ub + gr;
  double tau = 0.0;
  const double limit = t_max - tr;
  if (reached) *reached = t_max;
  for (int it = 0; it < kMaxSteps; ++it) {
    const Kin ka = kin_at(a, tr + tau, ga, wa, fall), kb = kin_at(b, tr + tau, gb, wb, fall);
    const double dx = kb.x - ka.x, dy = kb.y - ka.y, dz = kb.z - ka.z;
    const double dvx = kb.vx - ka.vx, dvy = kb.vy - ka.vy, dvz = kb.vz - ka.vz;
    const double D2 = dx * dx + dy * dy + dz * dz, f = D2 - 1.0;
    const double f1 = 2.0 * (dx * dvx + dy * dvy + dz * dvz);
    if (f <= 0.0 && f1 < 0.0) return tr + tau;    // touching (by round-off) and approaching
    const double V = std::fabs(dvz) + uab;          // relative speed now (bound)
    if (V == 0.0 && gr == 0.0) return kInf;         // no relative motion
    const double D = std::sqrt(D2);
    // certainly no contact before the limit: the distance shrinks at most by V s + gr s^2 / 2
    const double rest = limit - tau;
    if (D - 1.0 > (V + 0.5 * gr * rest) * rest) return kInf;
    // the step's cap (the bound below holds over it): the distance changes by about D + 1
    double H = V > 0.0 ? (D + 1.0) / V : std::sqrt(2.0 * (D + 1.0) / gr);
    const double fp = f > 0.0 ? f : 0.0;
    // the first root of the lower bound whose curvature F bounds -f'' over a window h
    const auto root = [&](double h) {
      const double F = 2.0 * (D + (V + gr * h) * h) * A;
      const double disc = std::sqrt(f1 * f1 + 2.0 * F * fp);
      double r;
      if (f1 <= 0.0)
        r = disc - f1 > 0.0 ? 2.0 * fp / (disc - f1) : 0.0;
      else
        r = F > 0.0 ? (f1 + disc) / F : kInf;
      return r <= h ? r : h;
    };
    double s = root(H);
    // A step much shorter than the window needs the bound only over a shorter one, whose
    // curvature is smaller (the distance changes less): retried over 4 s while that lengthens
    // the step. Without it a pair touching within round-off (f <= 0) and receding slowly
    // (f1 ~ 1e-11) crept towards the maximum of f by geometric steps (the large window's
    // curvature 10 - 30 times the true one) and never reached the contact beyond it within the
    // step cap. Only for steps below 1e-3 of the window (ordinary steps do not need it).
    for (int r = 0; r < 4 && s > 0.0 && s < 1e-3 * H; ++r) {
      const double h = 4.0 * s, sh = root(h);
      if (!(sh > s)) break;
      s = sh;
      H = h;
    }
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
  const Motion m = slide_motion_at(q, now, Fall(1.0));    // (x, y only: g does not enter them)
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

void advance_curved(Particle &a, double t, const Fall &f, double rw)
{
  Motion m = motion_of(a, t, f);
  if (sliding(a)) {
    const double k = rw / std::sqrt(m.x * m.x + m.y * m.y);
    m.x *= k;
    m.y *= k;
  }
  set_motion(a, m, t);
}

double ride_cell_crossing(const Particle &q, double now, const CellGrid &grid, const Fall &f,
                          int *face)
{
  const Base &b = f.base;
  double z, vz;
  ride_z(b, now, &z, &vz);
  const double zl = grid.z0 + q.iz * grid.cz, zh = zl + grid.cz;
  double best = kInf;
  *face = -1;
  // (a rider's ride ends below the base's top, an event before any crossing beyond it)
  if (z >= zh && vz > 0.0) {
    best = now, *face = 5;
  } else {
    const double t = b.level_time(now, zh - 0.5, true);
    if (t < best) best = t, *face = 5;
  }
  if (q.iz > 0) {
    if (z <= zl && vz < 0.0) {
      best = now, *face = 4;
    } else {
      const double t = b.level_time(now, zl - 0.5, false);
      if (t < best) best = t, *face = 4;
    }
  }
  return best;
}

bool starts_riding(const Particle &a, double t, double vb, double cr, double ride_u,
                   const Base &base, double g)
{
  const double u = a.vz - vb, ge = base.frame_g(g, t);
  if (!(ride_u > 0.0 && ge > 0.0)) return false;
  double umax = ride_u * std::sqrt(ge);
  const double hu = base.unresolved(t);    // bounces the base's search cannot resolve
  if (hu > 0.0) umax = std::max(umax, std::sqrt(2.0 * ge * hu));
  if (!(u <= umax)) return false;
  double vnext;
  Particle probe = a;
  probe.t = t;
  probe.vz = vb;
  // (kMinRebound in the scene's speed unit sqrt(g d), as in collide.h)
  return cr == 1.0 || u <= kMinRebound * std::sqrt(g) ||
         t + 2.0 * u / (ge * (1.0 - cr)) < base.ride_end(probe, g, &vnext);
}

}    // namespace granvib::edmd
