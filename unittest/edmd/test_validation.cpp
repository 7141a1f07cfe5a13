// Validation (label "validation"): the paper's headline scene, on its sawtooth base and on a sine
// base of the same amplitude and frequency, with no TC model (grazing particles slide on the
// wall and ride on the base). beta = -D_pp_perp/D_pp_par and beta_wall = -D_pw/P_b agree within
// their statistical errors; steady-state base force = N m g; the ledger closes at round-off.
#include "engine.h"

#include <cmath>
#include <cstdlib>
#include <gtest/gtest.h>

using namespace granvib::edmd;

namespace {
Results run_headline(const char *waveform)
{
  const char *dir = std::getenv("GRANVIB_SCENES");
  const std::string path = std::string(dir ? dir : GRANVIB_SCENES_DIR) + "/headline.toml";
  Scene s = load_scene(path);
  s.waveform = waveform;
  EXPECT_EQ(s.tc, 0.0);
  Engine e(s);
  EXPECT_TRUE(e.run_until(kInf));
  const Results r = e.results();
  std::printf("%s: beta = %.5f +- %.5f, beta_wall = %.5f +- %.5f, F_base/(N g) = %.5f, rides "
              "%llu\n",
              waveform, r.beta, r.beta_err, r.beta_wall, r.beta_wall_err,
              r.base_force_mean / double(s.particles), static_cast<unsigned long long>(r.n_ride));
  EXPECT_GT(r.beta, 0.0);
  EXPECT_LT(r.beta, 1.0);
  EXPECT_NEAR(r.beta, r.beta_wall, 3.0 * std::hypot(r.beta_err, r.beta_wall_err));
  EXPECT_NEAR(r.base_force_mean / double(s.particles), 1.0, 0.01);
  EXPECT_LT(std::fabs(r.par_residual), 1e-12);
  EXPECT_LT(std::fabs(r.perp_residual), 1e-12);
  return r;
}
}    // namespace

TEST(Validation, HeadlineBetaAgreesWithBetaWall) { run_headline("sawtooth"); }

// Without riding, this scene collapses on the sine base at t = 9.6 (tc = 0)
TEST(Validation, HeadlineOnASineBaseRunsWithoutTC)
{
  const Results r = run_headline("sine");
  EXPECT_GT(r.n_ride, 0u);
}
