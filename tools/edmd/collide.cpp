// GRANVIB EDMD: collision rules (collide.h).
#include "collide.h"

#include <cstdio>

namespace granvib::edmd {

void CollisionRules::setup(const Scene &s)
{
  c = s.restitution;
  cw = s.wall_restitution;
  cb = s.base_restitution;
  tc = s.tc;
  tc_shared = s.tc_clocks == "shared";
  tc_pairs = s.tc_clocks == "pairs";
}

void CollisionRules::collapse(const Particle &a, int i, double t) const
{
  char msg[640];
  if (tc == 0.0)
    std::snprintf(msg, sizeof msg,
                  "inelastic collapse at t = %.9g: particle %d had %u collisions within %.1e "
                  "time units (z = %.4g, r = %.4g); remedy: enable the TC model, set [hard] "
                  "tc = 1e-4 (e.g. --set hard.tc=1e-4)",
                  t, i, a.burst_n, kBurstWindow, a.z, std::hypot(a.x, a.y));
  else
    std::snprintf(msg, sizeof msg,
                  "inelastic collapse at t = %.9g despite the TC model ([hard] tc = %g): "
                  "particle %d had %u collisions within %.1e time units (z = %.4g, r = %.4g); "
                  "remedy: use restitution coefficients > 0 or set a larger [hard] tc",
                  t, tc, i, a.burst_n, kBurstWindow, a.z, std::hypot(a.x, a.y));
  throw CollapseError(msg);
}

}    // namespace granvib::edmd
