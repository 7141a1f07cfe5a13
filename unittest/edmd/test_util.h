#ifndef GRANVIB_EDMD_TEST_UTIL_H
#define GRANVIB_EDMD_TEST_UTIL_H
#include "engine.h"

namespace granvib::edmd::test {

inline Particle make_particle(double x, double y, double z, double vx, double vy, double vz,
                              double t = 0.0)
{
  Particle p{};
  p.x = x, p.y = y, p.z = z, p.vx = vx, p.vy = vy, p.vz = vz, p.t = t;
  p.t_last = -kInf;
  p.burst_t = -kInf;
  return p;
}

// a scene for hand-built states: nothing is averaged before t = 1e9
inline Scene quiet_scene(double radius = 5.0)
{
  Scene s;
  s.radius = radius;
  s.equilibrate = 1e9;
  s.average = 1.0;
  s.sample_interval = 0.5;
  s.blocks = 2;
  s.zmax = 5;
  return s;
}

}    // namespace granvib::edmd::test
#endif
