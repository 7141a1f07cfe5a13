// GRANVIB EDMD: wall-hit sequences followed inside the predictions (tail.h).
#include "tail.h"

#include "collide.h"
#include "predict.h"

namespace granvib::edmd {

void Tails::setup(size_t n, const Boundary &wall, const Fall &g, double cw, double slide_alpha)
{
  wall_ = wall, g_ = g, cw_ = cw, slide_alpha_ = slide_alpha;
  resize(n);
}

Tails::Seq &Tails::get(int i, const Particle &q) const
{
  Seq &s = seq_[size_t(i)];
  const Key k{q.x, q.y, q.z, q.vx, q.vy, q.vz, q.t};
  if (!(s.key.t == k.t && s.key.x == k.x && s.key.y == k.y && s.key.z == k.z &&
        s.key.vx == k.vx && s.key.vy == k.vy && s.key.vz == k.vz)) {
    s.key = k;
    s.c.clear();
    s.c.push_back({{q.x, q.y, q.z, q.vx, q.vy, q.vz}, q.t});
    s.done = false;
    s.t_end = kInf;
  }
  return s;
}

// the next hit, as Engine::apply_wall would make it from the window's state
void Tails::extend(Seq &s, const Particle &q) const
{
  Particle a = q;
  a.count &= ~kTailBit;
  set_motion(a, s.c.back().m, s.c.back().t);
  const double t = wall_.wall_time(a);
  if (!(t < kInf)) {
    s.done = true;
    s.t_end = kInf;
    return;
  }
  bool slide = false;
  wall_.hit(a, t, g_, cw_, slide_alpha_, &slide);
  if (slide || int(s.c.size()) >= kCap) {
    s.done = true;
    s.t_end = t;
    return;
  }
  s.c.push_back({{a.x, a.y, a.z, a.vx, a.vy, a.vz}, t});
}

double Tails::end(int i, const Particle &q) const
{
  Seq &s = get(i, q);
  while (!s.done) extend(s, q);
  return s.t_end;
}

double Tails::end_of(Seq &s, const Particle &q, size_t k) const
{
  while (k + 1 >= s.c.size() && !s.done) extend(s, q);
  return k + 1 < s.c.size() ? s.c[k + 1].t : kInf;
}

size_t Tails::first(Seq &s, const Particle &q, double t) const
{
  size_t k = 0;
  while (end_of(s, q, k) <= t) ++k;
  return k;
}

void Tails::state_of(const Seq &s, const Particle &q, size_t k, Particle *a)
{
  *a = q;
  a->count &= ~kTailBit;
  set_motion(*a, s.c[k].m, s.c[k].t);
}

Motion Tails::motion(int i, const Particle &q, double t, const Fall &g) const
{
  Seq &s = get(i, q);
  Particle a;
  state_of(s, q, first(s, q, t), &a);
  return motion_of(a, t, g);    // (free or riding)
}

double Tails::pair(int i, const Particle &a, int j, const Particle &b, const Fall &g, double now,
                   double t_max, double *reached) const
{
  // the sequences fetched once (each get() checks the key)
  Seq *sa = in_tail(a) ? &get(i, a) : nullptr, *sb = in_tail(b) ? &get(j, b) : nullptr;
  size_t ka = sa ? first(*sa, a, now) : 0, kb = sb ? first(*sb, b, now) : 0;
  if (reached) *reached = t_max;
  Particle A = a, B = b;
  for (;;) {
    if (sa) state_of(*sa, a, ka, &A);
    if (sb) state_of(*sb, b, kb, &B);
    const double ha = sa ? end_of(*sa, a, ka) : kInf, hb = sb ? end_of(*sb, b, kb) : kInf;
    const double h = ha < hb ? ha : hb;    // the joint window's end (kInf: both in their last)
    const double tw = h < t_max ? h : t_max;
    double r = tw;
    const double t = predict_pair_any(A, B, g, tw, &r);
    if (t < h) return t;    // (the last windows: unrestricted, as the explicit hits' predictions)
    if (r < tw) {           // a curved search stopped short
      if (reached) *reached = r;
      return kInf;
    }
    if (!(h < t_max)) return kInf;
    if (ha == h) ++ka;
    if (hb == h) ++kb;
  }
}

double Tails::base(int i, const Particle &q, const Base &base, double g, double now,
                   double *vb) const
{
  Seq &s = get(i, q);
  Particle a;
  for (size_t k = first(s, q, now);; ++k) {
    state_of(s, q, k, &a);
    const double t = predict_base_any(a, base, g, vb), e = end_of(s, q, k);
    if (e == kInf || t < e) return t;    // (the last window: unrestricted)
  }
}

double Tails::cell(int i, const Particle &q, double now, const CellGrid &grid, const Fall &g,
                   int *face) const
{
  Seq &s = get(i, q);
  Particle a;
  double from = now;
  for (size_t k = first(s, q, now);; ++k) {
    state_of(s, q, k, &a);
    if (from < a.t) from = a.t;
    const double t = predict_cell(a, from, grid, g, face), e = end_of(s, q, k);
    if (e == kInf || t < e) return t;
  }
}

double Tails::base_bound(const Particle &q, const Base &base, double g) const
{
  // the windows' vertical motion is the stored one to within the round-off of their advances
  // (< 1e-12 in z): the first descent to 1e-9 above the base's highest reach bounds them all
  constexpr double kMargin = 1e-9;
  if (riding(q)) {
    double vb;
    return base.ride_end(q, g, &vb) - kMargin * (1.0 + std::fabs(q.t));
  }
  const double h0 = q.z - 0.5 - base.amplitude - kMargin;
  return h0 > 0.0 ? q.t + first_descent(h0, q.vz, g) : q.t;
}

}    // namespace granvib::edmd
