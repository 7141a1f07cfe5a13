// GRANVIB EDMD: sliding on the wall and riding on the base.
//
// Sliding. A smooth sphere that grazes the inelastic, curved wall makes
// a geometric sequence of ever shorter chords (the normal speed shrinks by c_w at each hit, the
// tangential one is kept): an inelastic collapse at the wall, in finite time. Its limit is known
// exactly: normal speed 0, tangential speed conserved, horizontal motion on the circle r = R - 1/2
// at constant angular speed, free fall in z (the centripetal contact force does no work). The
// engine enters it at the wall hit after which the rest of the sequence stays within round-off of
// the circle (its chords' sagitta R alpha^2 / 2 below the double precision of the position: the
// angle alpha between the velocity and the wall below kSlideAlpha), booking the normal kinetic
// energy the rest of the sequence dissipates in that hit. A sliding particle leaves the circle
// only through a pair collision; it keeps sliding through base collisions (they change v_z only).
//
// A sliding particle's stored state is its position on the circle and its (tangential) velocity
// at time t; its flag is the top bit of its collision counter (kSlideBit, records.h:
// kStateFlags), which changes only at a collision, when the counter does anyway.
//
// Riding. Bounces on the base converge the same way: on either stroke of the sawtooth the base
// frame is inertial (the relative speed shrinks by c_b at each bounce, the bounces' total
// duration is finite); on a sine base the effective gravity of the base frame, g + a_b(t), is
// positive wherever the base's acceleration a_b is above -g, and the bounces, short against the
// period, converge the same way. A base hit whose relative rebound speed u leaves bounces below
// round-off (u^2 / 2 g_e below the round-off of z, g_e = g + a_b: u below kRideU sqrt(g_e); on a
// sine base, below what its search resolves: sine_height_resolution), and
// whose remaining bounces end before the ride can (2 u / (g_e (1 - c_b))), starts riding: the
// particle moves with the base, z = z_b + 1/2, v_z = the base's velocity, until a pair
// collision or the ride's end, an event. Sawtooth: the stroke's end (at the top the particle
// flies off at the base's speed, at the bottom the base hits it at relative speed 2 v_b). Sine:
// where the base's acceleration falls below -g (z_b - z0 = g / omega^2 rising), the particle
// flies off with the base's velocity (never, when A omega^2 <= g). The base carries the
// particle: a force m (g + a_b), whose work (m g dz_b + m d(v_b^2)/2; sawtooth m g v_b dt,
// negative on a down-stroke) and impulse are booked in P_b and in the base's mean force.
// Riding keeps the horizontal motion (free or sliding). Flag: kRideBit.
#ifndef GRANVIB_EDMD_SLIDE_H
#define GRANVIB_EDMD_SLIDE_H

#include "base.h"
#include "cell_grid.h"
#include "granvib_physics.h"
#include "records.h"

#include <cmath>

namespace granvib::edmd {

constexpr uint32_t kSlideBit = 0x80000000u, kRideBit = 0x40000000u;
inline bool sliding(const Particle &a) { return (a.count & kSlideBit) != 0; }
inline bool riding(const Particle &a) { return (a.count & kRideBit) != 0; }
inline bool curved(const Particle &a) { return (a.count & (kSlideBit | kRideBit)) != 0; }
// sliding, riding or in a tail (tail.h: kTailBit): not on the free particles' path
constexpr uint32_t kSpecialBits = kSlideBit | kRideBit | 0x20000000u;
static_assert((kSpecialBits & kCountMask) == 0, "records.h: the flags lie above the counter");
inline bool special(const Particle &a) { return (a.count & kSpecialBits) != 0; }

// sqrt(2 eps): bounces of a relative speed below kRideU sqrt(g) rise less than the round-off of
// z (at |z| ~ 1)
constexpr double kRideU = 2.1e-8;

// sqrt(2 eps): a chord whose angle to the wall is below this deviates from the circle by less
// than the round-off of the position (1 - cos alpha < eps)
constexpr double kSlideAlpha = 2.1e-8;

// Whether a base hit at t starts the particle riding: a's state just after the hit (rebound
// v_z), the base's velocity vb, the hit's restitution cr, the threshold ride_u (Engine::ride_u;
// 0: never). It rides when the rest of its bounces is within round-off of the base (relative
// rebound speed u below ride_u sqrt(g_e), g_e = g + a_b the base frame's gravity, or below what
// the base's search resolves: Base::unresolved) and ends before the ride would (an elastic hit
// of the TC model, or the round-off guard's rebound, bounces below round-off for the rest of the
// ride: riding too).
bool starts_riding(const Particle &a, double t, double vb, double cr, double ride_u,
                   const Base &base, double g);

// signed angular speed of a sliding particle
inline double slide_omega(const Particle &q)
{
  return (q.x * q.vy - q.y * q.vx) / (q.x * q.x + q.y * q.y);
}

// What vertical motion depends on: gravity g, and the base that riders move with (base.h: a
// sawtooth rider's v_z is its stroke's constant velocity; a sine rider's z is z_b(t) + 1/2).
// Converts to g where only free flight enters; built from g only explicitly (Fall(g): riders
// move linearly), so that no curved prediction loses the base on the way.
struct Fall {
  double g = 1.0;
  double vscale = 1.0;    // sqrt(g): the scene's speed unit sqrt(g d) (the rebound guards')
  bool follow = false;    // riders move with `base` (Base::follow); else linearly (strokes)
  Base base;
  explicit Fall(double g_) : g(g_), vscale(std::sqrt(g_)) {}
  Fall(double g_, const Base &b) : g(g_), vscale(std::sqrt(g_)), follow(b.follow()), base(b) {}
  operator double() const { return g; }
  // a following rider's vertical acceleration against another particle's (free: -g; another
  // rider: the same z) is at most this
  double rider_accel_bound() const { return g + base.accel_bound(); }
};

// the vertical acceleration's size: g in flight, 0 riding (a sawtooth stroke)
inline double fall_g(const Particle &q, double g) { return riding(q) ? 0.0 : g; }
// a rider that follows the base (its z, v_z are the base's: ride_z)
inline bool follow_rider(const Particle &q, const Fall &f) { return f.follow && riding(q); }
inline void ride_z(const BaseMotion &b, double t, double *z, double *vz)
{
  *z = b.z(t) + 0.5;
  *vz = b.v(t);
}

// a sliding particle's state at time t (a rotation of the stored one; z falls, or rides)
inline Motion slide_motion_at(const Particle &q, double t, const Fall &f)
{
  const double d = t - q.t, gz = fall_g(q, f.g);
  const double th = slide_omega(q) * d, c = std::cos(th), s = std::sin(th);
  Motion m{q.x * c - q.y * s,   q.x * s + q.y * c,   q.z + (q.vz * d - 0.5 * gz * d * d),
           q.vx * c - q.vy * s, q.vx * s + q.vy * c, q.vz - gz * d};
  if (follow_rider(q, f)) ride_z(f.base, t, &m.z, &m.vz);
  return m;
}

// every kind of motion
inline Motion motion_of(const Particle &q, double t, const Fall &f)
{
  if (sliding(q)) return slide_motion_at(q, t, f);
  Motion m = motion_at(q, t, fall_g(q, f.g));
  if (follow_rider(q, f)) ride_z(f.base, t, &m.z, &m.vz);
  return m;
}

// advance the stored state to t; a sliding particle is put back on the circle of radius rw
// (the rotation keeps its radius only to round-off); curved: out of line (one test on the free
// particles' path)
void advance_curved(Particle &a, double t, const Fall &f, double rw);
inline void advance_any(Particle &a, double t, const Fall &f, double rw)
{
  if (!curved(a)) {
    advance(a, t, f.g);
    return;
  }
  advance_curved(a, t, f, rw);
}

// Earliest collision time of a pair of which at least one slides or rides (a helix against a
// parabola or another helix, a line against a parabola...: transcendental), after max(t_a, t_b);
// kInf if none before t_max. The search steps to the first root of a lower bound of
// f = |r_b - r_a|^2 - 1, f + f' s - F s^2 / 2, where F bounds -f'' = -2 (|dv|^2 + dr . da) from
// above by 2 |dr| |da| (the horizontal accelerations are the centripetal ones, constant in size;
// gravity cancels unless one of the two rides: Fall::rider_accel_bound on a sine base), over a step whose length the relative speed
// bounds: it never steps past the first root,
// and converges to it like Newton's method from the left, through grazes too. The steps depend
// only on the stored states, not on t_max, so any caller gets the same bits. *reached (may be
// null): where the search stopped without a root (t_max, or the iteration cap), so that a caller
// keeping a horizon knows how far the answer holds.
double predict_pair_slide(const Particle &a, const Particle &b, const Fall &f, double t_max,
                          double *reached);

// The next crossing of an x or y face of its cell by a sliding particle after now (face 0..3 =
// -x, +x, -y, +y; kInf and -1 if none): the circle against the cell's planes, in closed form.
double slide_cell_crossing(const Particle &q, double now, const CellGrid &grid, int *face);

// The next crossing of a z face of its cell by a rider that follows the base after now (face
// 4 = -z, 5 = +z; kInf and -1 if none): the base's level crossings (Base::level_time).
double ride_cell_crossing(const Particle &q, double now, const CellGrid &grid, const Fall &f,
                          int *face);

}    // namespace granvib::edmd

#endif
