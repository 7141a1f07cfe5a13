// GRANVIB EDMD: wall-hit sequences followed inside the predictions ("tails").
//
// A smooth sphere that hits the inelastic, curved wall without starting to slide goes on with a
// sequence of chords, each ended by a wall hit that shrinks its normal speed by c_w, until the
// hit after which it slides (slide.h), or until something else happens to it. Each hit is
// cheap, but as an event it costs the particle a full re-prediction: at strong driving (N = 700,
// v_b = 15.7) about 40 hits per sequence, 38 wall events per pair collision.
//
// A tail is that sequence, followed lazily: after a wall hit that does not start sliding, the
// particle's further hits are not events. Its motion is the chord sequence from its stored state,
// computed hit by hit with the engine's own arithmetic (predict_wall, then wall_collision), so
// that window k of the sequence (from hit k to hit k + 1; window 0 from the stored state) holds
// the very state the explicit hit k would have stored. Every prediction involving the particle
// (pairs, base, cell crossings, its position at any time) takes the window that contains the
// time asked for and goes on window by window, with the predictors of free (or riding) motion
// in each: the same calls, on the same states, as the explicit hits would have made. The events
// of the scheduler are the tail's end (the hit that starts sliding, or the kCap-th hit: an
// explicit wall event) and the particle's pair, base and cell events; at each of them the hits
// before it are applied first ("landed": the states, counters and ledger entries of explicit
// hits, booked at their own times). The trajectory is the explicit one bit for bit (tests).
//
// Tails need a wall whose restitution does not depend on the particle's history (no TC model at
// the wall: [hard] tc = 0, or tc_clocks = "pairs").
//
// A window's states are cached per particle, keyed by its stored state (recomputed when that
// changes: any event of the particle), so the cache is never stale and is not checkpointed.
#ifndef GRANVIB_EDMD_TAIL_H
#define GRANVIB_EDMD_TAIL_H

#include "boundary.h"
#include "cell_grid.h"
#include "granvib_physics.h"
#include "records.h"
#include "slide.h"

#include <cmath>
#include <vector>

namespace granvib::edmd {

constexpr uint32_t kTailBit = 0x20000000u;
static_assert((kSpecialBits & kTailBit) != 0, "slide.h: special() covers the tail bit");
inline bool in_tail(const Particle &a) { return (a.count & kTailBit) != 0; }

// the rebound's angle to the wall is below alpha (tan: normal over tangential speed)
inline bool grazing(const Particle &a, double alpha)
{
  const double vr = a.x * a.vx + a.y * a.vy, vt = a.x * a.vy - a.y * a.vx;    // times r
  return -vr < alpha * std::fabs(vt);
}

class Tails {
public:
  // hits followed per tail before one is an event again (bounds the windows a prediction walks)
  static constexpr int kCap = 64;

  void setup(size_t n, const Boundary &wall, const Fall &g, double cw, double slide_alpha);
  void resize(size_t n) { seq_.assign(n, Seq{}); }
  void invalidate() { for (auto &s : seq_) s.key.t = kNaN; }
  // the slide threshold the chords end at (Engine::slide_alpha, which tests change)
  void set_slide_alpha(double a)
  {
    if (a != slide_alpha_) slide_alpha_ = a, invalidate();
  }

  // The tail's end: the time of its explicit hit (kInf if its chords never end)
  double end(int i, const Particle &q) const;

  // the particle's motion at t
  Motion motion(int i, const Particle &q, double t, const Fall &g) const;
  // earliest collision of the pair (either or both in a tail) after now; kInf if none before
  // t_max (*reached: where a curved search stopped short, as predict_pair_slide)
  double pair(int i, const Particle &a, int j, const Particle &b, const Fall &g, double now,
              double t_max, double *reached) const;
  // the base event after now
  double base(int i, const Particle &q, const Base &base, double g, double now,
              double *vb) const;
  // the next cell crossing after now
  double cell(int i, const Particle &q, double now, const CellGrid &grid, const Fall &g,
              int *face) const;
  // a lower bound of the base contact (the cheap test before base())
  double base_bound(const Particle &q, const Base &base, double g) const;

private:
  struct Key {
    double x, y, z, vx, vy, vz, t;
  };
  struct Chord {
    Motion m;
    double t;
  };
  struct Seq {
    Key key{0, 0, 0, 0, 0, 0, kNaN};
    std::vector<Chord> c;    // c[0]: the stored state; c[k]: just after hit k
    bool done = false;
    double t_end = kInf;
  };
  Seq &get(int i, const Particle &q) const;
  void extend(Seq &s, const Particle &q) const;    // one more window (or the end)
  // the end of window k (kInf for the last window, which the tail's explicit hit ends)
  double end_of(Seq &s, const Particle &q, size_t k) const;
  // the window that contains t (>= the stored time; the last one at or beyond the end)
  size_t first(Seq &s, const Particle &q, double t) const;
  // window k's state: a free or riding particle, the tail flag cleared
  static void state_of(const Seq &s, const Particle &q, size_t k, Particle *a);
  Boundary wall_;
  double cw_ = 1.0, slide_alpha_ = 0.0;
  Fall g_{1.0};
  mutable std::vector<Seq> seq_;
};

}    // namespace granvib::edmd

#endif
