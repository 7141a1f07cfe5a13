// GRANVIB EDMD: collisions: the restitution rules with the TC model, the collapse detector, and
// the collisions themselves (the particles advanced to the contact, their velocities changed,
// the kinetic energy change returned for the ledger).
#ifndef GRANVIB_EDMD_COLLIDE_H
#define GRANVIB_EDMD_COLLIDE_H

#include "granvib_physics.h"
#include "records.h"
#include "scene.h"
#include "slide.h"

#include <cmath>

namespace granvib::edmd {

// Minimum rebound speed after a wall/base collision (round-off guard), in the scene's speed unit
// sqrt(g d) (Fall::vscale): a normal speed below round-off cannot advance time; the (tiny,
// exactly booked) energy change is in the ledger.
constexpr double kMinRebound = 1e-11;

class CollisionRules {
public:
  double c = 1.0, cw = 1.0, cb = 1.0;    // restitution: pairs, wall, base
  double tc = 0.0;                       // TC model time (0 = off)
  bool tc_shared = false;                // [hard] tc_clocks = "shared"
  bool tc_pairs = true;    // [hard] tc_clocks = "pairs": pairs and the base, never the wall

  void setup(const Scene &s);

  // TC model (Luding & McNamara 1998): a collision is elastic if a partner collided less than
  // tc ago. Per-kind clocks (default): a pair collision looks at the partners' last pair
  // collisions, a wall (base) collision at the particle's last wall (base) collision, so that a
  // particle sliding along the wall (a wall hit every ~tc) still collides inelastically with
  // others. Shared clock ("shared"): any collision of either partner counts, as in the original
  // model; it turns the pair collisions of every wall-sliding particle elastic. "pairs" (the
  // default): per-kind clocks for pairs and the base, none for the wall, where a grazing particle
  // slides exactly (slide.h). The base keeps its clock: a sphere pressed into the base by others
  // (a stack) collapses between them, which riding does not resolve; with tc = 0 a lone sphere's
  // bounces end in riding.
  double Particle::*clock(EventType kind) const
  {
    if (tc_shared || kind == kPair) return &Particle::t_last;
    return kind == kWall ? &Particle::t_wall : &Particle::t_base;
  }
  // the restitution coefficient `cr` of a collision of a (and b, if not null) of this kind at t
  double restitution(const Particle &a, const Particle *b, double cr, double t,
                     EventType kind) const
  {
    if (tc > 0.0 && (kind != kWall || !tc_pairs)) {
      const auto clk = clock(kind);
      if (t - a.*clk < tc) return 1.0;
      if (b && t - b->*clk < tc) return 1.0;
    }
    return cr;
  }
  // after a collision of particle a (index i) at t: its TC clock and counter; the collapse
  // detector (also with the TC model on: e.g. c_b = 0 leaves a particle bouncing on the base
  // with the round-off rebound speed, which TC cannot lift) throws CollapseError when a particle
  // has more than kBurstMax collisions within kBurstWindow
  void note(Particle &a, int i, double t, EventType kind) const
  {
    a.*clock(kind) = t;
    bump(a);
    if (t - a.burst_t > kBurstWindow) {
      a.burst_t = t;
      a.burst_n = 1;
    } else if (++a.burst_n > kBurstMax) {
      collapse(a, i, t);
    }
  }
  static constexpr double kBurstWindow = 1e-5;
  static constexpr uint32_t kBurstMax = 100000;

private:
  [[noreturn]] void collapse(const Particle &a, int i, double t) const;
};

// A pair collision at t with restitution c: both advanced to t (either may be sliding; the
// caller ends their sliding); returns false (velocities unchanged) when the pair is not
// approaching. lx, ly > 0: a box periodic in x and y, the contact is b's nearest image (at
// contact the centres are d apart, less than half a box length).
inline bool pair_collision(Particle &a, Particle &b, double t, const Fall &g, double rw, double c,
                           EnergySplit *de, double lx = 0.0, double ly = 0.0)
{
  advance_any(a, t, g, rw);
  advance_any(b, t, g, rw);
  double n[3] = {b.x - a.x, b.y - a.y, b.z - a.z};
  if (lx > 0.0) {
    n[0] -= lx * std::nearbyint(n[0] / lx);
    n[1] -= ly * std::nearbyint(n[1] / ly);
  }
  const double inv = 1.0 / std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  n[0] *= inv;
  n[1] *= inv;
  n[2] *= inv;
  double vi[3] = {a.vx, a.vy, a.vz}, vj[3] = {b.vx, b.vy, b.vz};
  const bool ok = collide_pp(1.0, c, n, vi, vj, de);
  if (ok) {
    a.vx = vi[0], a.vy = vi[1], a.vz = vi[2];
    b.vx = vj[0], b.vy = vj[1], b.vz = vj[2];
  }
  return ok;
}

// A wall collision of a free particle at t with restitution c; returns the kinetic energy change
// (x, y). *slide: the hit after which the particle slides (the rest of the chord sequence within
// round-off of the circle: the rebound's angle to the wall below kSlideAlpha); it is then put on
// the circle of radius rw with its tangential velocity, and the returned energy change includes
// the normal kinetic energy the rest of the sequence dissipates. slide_alpha = 0: never.
inline double wall_collision(Particle &a, double t, const Fall &g, double rw, double c,
                             double slide_alpha, bool *slide)
{
  advance_any(a, t, g, rw);    // (not sliding; it may be riding)
  const double r = std::sqrt(a.x * a.x + a.y * a.y);
  const double rhat[3] = {a.x / r, a.y / r, 0.0};
  double v[3] = {a.vx, a.vy, a.vz};
  double de = collide_wall(1.0, c, rhat, v);
  const double vn = v[0] * rhat[0] + v[1] * rhat[1];
  const double tx = v[0] - vn * rhat[0], ty = v[1] - vn * rhat[1];
  *slide = slide_alpha > 0.0 && -vn <= slide_alpha * std::sqrt(tx * tx + ty * ty) && (tx != 0.0 || ty != 0.0);
  if (*slide) {
    v[0] = tx;
    v[1] = ty;
    a.x = rw * rhat[0];
    a.y = rw * rhat[1];
    de = 0.5 * ((v[0] * v[0] + v[1] * v[1]) - (a.vx * a.vx + a.vy * a.vy));
  } else if (const double vmin = kMinRebound * g.vscale; vn > -vmin) {
    v[0] -= (vn + vmin) * rhat[0];
    v[1] -= (vn + vmin) * rhat[1];
    de = 0.5 * ((v[0] * v[0] + v[1] * v[1]) - (a.vx * a.vx + a.vy * a.vy));
  }
  a.vx = v[0];
  a.vy = v[1];
  return de;
}

// A base collision at t with restitution c against the base moving at vb; returns the kinetic
// energy change (z), *impulse the change of v_z at the contact (a sliding particle keeps
// sliding)
inline double base_collision(Particle &a, double t, const Fall &g, double rw, double c, double vb,
                             double *impulse)
{
  advance_any(a, t, g, rw);
  double v[3] = {a.vx, a.vy, a.vz};
  const double vz0 = a.vz;
  double de = collide_base(1.0, c, vb, v);
  const double vmin = kMinRebound * g.vscale;
  if (v[2] - vb < vmin) {
    v[2] = vb + vmin;
    de = 0.5 * (v[2] * v[2] - vz0 * vz0);
  }
  a.vz = v[2];
  *impulse = a.vz - vz0;
  return de;
}

}    // namespace granvib::edmd

#endif
