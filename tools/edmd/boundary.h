// GRANVIB EDMD: the lateral boundary ([system] geometry): the cylinder wall (an inelastic wall at
// r = R, touched by a centre at r = R - 1/2) or a box periodic in x and y (no wall). What the
// engine does differently by geometry is here, in one part: the wall's contact prediction and its
// hit (the one form of a hit: the wall event, the tail walk and the landing of a tail's hits call
// it), the nearest image of a pair, where the initial column is placed, and the lateral
// coordinate, extent and cross-section of the profile bins. The cell grid wraps for the periodic
// box (cell_grid.h: each_image_neighbour), and the scans see the partners' images (PairScan::
// images). Sliding on the wall and the chord sequences (slide.h, tail.h) are the cylinder's.
//
// A new boundary: its kind and members here (its prediction, hit and bins), its keys in the scene
// schema, and its branch in setup (the registration point).
#ifndef GRANVIB_EDMD_BOUNDARY_H
#define GRANVIB_EDMD_BOUNDARY_H

#include "collide.h"
#include "granvib_physics.h"
#include "predict.h"
#include "records.h"
#include "scene.h"

#include <cmath>

namespace granvib::edmd {

struct Boundary {
  enum Kind { kCylinder, kPeriodic };
  Kind kind = kCylinder;
  double R = 0.0, rw = 0.0;                   // cylinder: radius, a centre's contact radius
  double lx = 0.0, ly = 0.0, x0 = 0.0, y0 = 0.0;    // periodic: box lengths, its low corner

  void setup(const Scene &s)
  {
    R = s.radius;
    rw = s.radius - 0.5;
    if (s.periodic()) {
      kind = kPeriodic;
      lx = s.box_x, ly = s.box_y;
      x0 = -0.5 * lx, y0 = -0.5 * ly;
    } else {
      kind = kCylinder;
    }
  }
  bool periodic() const { return kind == kPeriodic; }
  bool has_wall() const { return kind == kCylinder; }

  // the wall contact of a free particle from its stored state (kInf: none)
  double wall_time(const Particle &a) const { return has_wall() ? predict_wall(a, rw) : kInf; }
  // the wall hit at t with restitution c (wall_collision: *slide, the hit after which the
  // particle slides); returns the kinetic energy change (x, y)
  double hit(Particle &a, double t, const Fall &g, double c, double slide_alpha, bool *slide) const
  {
    return wall_collision(a, t, g, rw, c, slide_alpha, slide);
  }

  // the nearest image of a displacement (periodic box; the cylinder leaves it)
  void nearest(double *dx, double *dy) const
  {
    if (!periodic()) return;
    *dx -= lx * std::nearbyint(*dx / lx);
    *dy -= ly * std::nearbyint(*dy / ly);
  }

  // profile bins: the lateral coordinate of a point (the distance from the axis, or x from the
  // box's low edge, wrapped into the box), the extent the bins cover, and the cross-section of
  // the lateral bin [l0, l1)
  double lateral(double x, double y) const
  {
    if (!periodic()) return std::sqrt(x * x + y * y);
    const double u = x - x0;
    return u - lx * std::floor(u / lx);
  }
  double extent() const { return periodic() ? lx : R; }
  double bin_area(double l0, double l1) const
  {
    return periodic() ? (l1 - l0) * ly : kPi * (l1 * l1 - l0 * l0);
  }
  double area() const { return periodic() ? lx * ly : kPi * R * R; }
  const char *lateral_name() const { return periodic() ? "x" : "r"; }
  const char *map_file() const { return periodic() ? "profiles_xz.csv" : "profiles_rz.csv"; }

  // a uniformly random point of the cross-section the initial column fills (u(): uniform in
  // [0, 1)); the cylinder's disk of radius rw in polar form, the box's rectangle
  template <class U> void place(U &&u, double *x, double *y) const
  {
    if (periodic()) {
      *x = x0 + lx * u();
      *y = y0 + ly * u();
      return;
    }
    const double rmax = rw > 0.0 ? rw : 0.0;
    const double r = rmax * std::sqrt(u()), th = 2.0 * kPi * u();
    *x = r * std::cos(th), *y = r * std::sin(th);
  }
};

}    // namespace granvib::edmd

#endif
