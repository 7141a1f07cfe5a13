// Validation (label "validation"): the paper's headline scene. beta = -D_pp_perp/D_pp_par and
// beta_wall = -D_pw/P_b agree within their statistical errors; steady-state base force = N m g.
#include "engine.h"

#include <cmath>
#include <cstdlib>
#include <gtest/gtest.h>

using namespace granvib::edmd;

TEST(Validation, HeadlineBetaAgreesWithBetaWall)
{
  const char *dir = std::getenv("GRANVIB_SCENES");
  const std::string path = std::string(dir ? dir : GRANVIB_SCENES_DIR) + "/headline.toml";
  Scene s = load_scene(path);
  Engine e(s);
  ASSERT_TRUE(e.run_until(kInf));
  const Results r = e.results();
  std::printf("beta = %.5f +- %.5f, beta_wall = %.5f +- %.5f, F_base/(N g) = %.5f\n", r.beta,
              r.beta_err, r.beta_wall, r.beta_wall_err, r.base_force_mean / double(s.particles));
  EXPECT_GT(r.beta, 0.0);
  EXPECT_LT(r.beta, 1.0);
  EXPECT_NEAR(r.beta, r.beta_wall, 3.0 * std::hypot(r.beta_err, r.beta_wall_err));
  EXPECT_NEAR(r.base_force_mean / double(s.particles), 1.0, 0.01);
  EXPECT_LT(std::fabs(r.par_residual), 1e-12);
  EXPECT_LT(std::fabs(r.perp_residual), 1e-12);
}
