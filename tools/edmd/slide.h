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
// at time t; its flag is the top bit of its collision counter (kSlideBit), which changes only at a
// collision, when the counter does anyway.
//
// Riding. Bounces on the base converge the same way (on either stroke of the sawtooth the base
// frame is inertial: the relative speed shrinks by c_b at each bounce, the bounces' total
// duration is finite). A base hit whose relative rebound speed u leaves bounces below round-off
// (u^2 / 2g below the round-off of z: u below kRideU sqrt(g)), and whose remaining bounces end
// before the stroke does (2 u / (g (1 - c_b))), starts riding: the particle moves with the base,
// z = z_b + 1/2, v_z = the base's velocity, until a pair collision or the stroke's end, an event
// (at the top the particle flies off at the base's speed, at the bottom the base hits it at
// relative speed 2 v_b). The base carries its weight: a force m g, whose work m g v_b per unit
// time (negative on a down-stroke) is booked in P_b and in the base's mean force. Riding keeps
// the horizontal motion (free or sliding). Sawtooth base only. Flag: kRideBit.
#ifndef GRANVIB_EDMD_SLIDE_H
#define GRANVIB_EDMD_SLIDE_H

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
inline bool special(const Particle &a) { return (a.count & kSpecialBits) != 0; }

// sqrt(2 eps): bounces of a relative speed below kRideU sqrt(g) rise less than the round-off of
// z (at |z| ~ 1)
constexpr double kRideU = 2.1e-8;

// sqrt(2 eps): a chord whose angle to the wall is below this deviates from the circle by less
// than the round-off of the position (1 - cos alpha < eps)
constexpr double kSlideAlpha = 2.1e-8;

// signed angular speed of a sliding particle
inline double slide_omega(const Particle &q)
{
  return (q.x * q.vy - q.y * q.vx) / (q.x * q.x + q.y * q.y);
}

// the vertical acceleration's size: g in flight, 0 riding
inline double fall_g(const Particle &q, double g) { return riding(q) ? 0.0 : g; }

// a sliding particle's state at time t (a rotation of the stored one; z falls, or rides)
inline Motion slide_motion_at(const Particle &q, double t, double g)
{
  const double d = t - q.t, gz = fall_g(q, g);
  const double th = slide_omega(q) * d, c = std::cos(th), s = std::sin(th);
  return {q.x * c - q.y * s,   q.x * s + q.y * c,   q.z + (q.vz * d - 0.5 * gz * d * d),
          q.vx * c - q.vy * s, q.vx * s + q.vy * c, q.vz - gz * d};
}

// every kind of motion
inline Motion motion_of(const Particle &q, double t, double g)
{
  if (sliding(q)) return slide_motion_at(q, t, g);
  return motion_at(q, t, fall_g(q, g));
}

// advance the stored state to t; a sliding particle is put back on the circle of radius rw
// (the rotation keeps its radius only to round-off)
inline void advance_any(Particle &a, double t, double g, double rw)
{
  if (!sliding(a)) {
    advance(a, t, fall_g(a, g));
    return;
  }
  Motion m = slide_motion_at(a, t, g);
  const double k = rw / std::sqrt(m.x * m.x + m.y * m.y);
  m.x *= k;
  m.y *= k;
  set_motion(a, m, t);
}

// Earliest collision time of a pair of which at least one slides or rides (a helix against a
// parabola or another helix, a line against a parabola...: transcendental), after max(t_a, t_b);
// kInf if none before t_max. The search steps to the first root of a lower bound of
// f = |r_b - r_a|^2 - 1, f + f' s - F s^2 / 2, where F bounds -f'' = -2 (|dv|^2 + dr . da) from
// above by 2 |dr| |da| (the horizontal accelerations are the centripetal ones, constant in size;
// gravity cancels unless one of the two rides), over a step whose length the relative speed
// bounds: it never steps past the first root,
// and converges to it like Newton's method from the left, through grazes too. The steps depend
// only on the stored states, not on t_max, so any caller gets the same bits. *reached (may be
// null): where the search stopped without a root (t_max, or the iteration cap), so that a caller
// keeping a horizon knows how far the answer holds.
double predict_pair_slide(const Particle &a, const Particle &b, double g, double t_max,
                          double *reached);

// The next crossing of an x or y face of its cell by a sliding particle after now (face 0..3 =
// -x, +x, -y, +y; kInf and -1 if none): the circle against the cell's planes, in closed form.
double slide_cell_crossing(const Particle &q, double now, const CellGrid &grid, int *face);

// The end of the sawtooth stroke a riding particle moves with (v_z = the stroke's velocity), and
// *vb the base's velocity after it (at the bottom, > 0: the base hits the particle; at the top,
// < 0: the particle flies off)
inline double ride_end(const Particle &q, const BaseMotion &base, double *vb)
{
  const double nu = base.frequency;
  // segment k covers phase [1/4 + k/2, 3/4 + k/2): even k descending from +A (predict_base)
  double k = std::floor(2.0 * (nu * q.t + base.phase) - 0.5);
  double te = (0.5 * (k + 1.0) + 0.25 - base.phase) / nu;
  if (te <= q.t) k += 1.0, te = (0.5 * (k + 1.0) + 0.25 - base.phase) / nu;    // round-off
  const double speed = 4.0 * base.amplitude * nu;
  *vb = q.vz < 0.0 ? speed : -speed;
  return te;
}

}    // namespace granvib::edmd

#endif
