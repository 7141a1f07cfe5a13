#ifndef GRANVIB_EDMD_TEST_UTIL_H
#define GRANVIB_EDMD_TEST_UTIL_H
#include "engine.h"

#include <utility>
#include <vector>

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

// A collision log (Engine::on_collision with a std::vector<CollisionRec> as its context); a pair
// is logged as (min, max), so that logs of different schedulers compare directly.
struct CollisionRec {
  int type, i, j;
  double t;
};
inline void log_collision(void *ctx, int type, int i, int j, double t)
{
  if (j >= 0 && j < i) std::swap(i, j);
  static_cast<std::vector<CollisionRec> *>(ctx)->push_back({type, i, j, t});
}
// the number of leading records two logs share bit for bit
inline size_t same_prefix(const std::vector<CollisionRec> &a, const std::vector<CollisionRec> &b)
{
  size_t k = 0;
  while (k < a.size() && k < b.size() && a[k].type == b[k].type && a[k].i == b[k].i &&
         a[k].j == b[k].j && a[k].t == b[k].t)
    ++k;
  return k;
}

}    // namespace granvib::edmd::test
#endif
