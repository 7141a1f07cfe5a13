// The outputs against the output contract (python/granvib/output_contract.toml): the summary's
// keys and their order, the profiles' columns, the contract version, the steadiness thresholds,
// the block-ratio estimator and the per-block sums behind every error.
#include "output.h"
#include "test_util.h"

#include <toml.hpp>

#include <sstream>

using namespace granvib::edmd;

namespace {

Scene contract_scene(int blocks = 6)
{
  Scene s;
  s.particles = 120;
  s.radius = 4.0;
  s.seed = 3;
  s.equilibrate = 5;
  s.average = 12;
  s.sample_interval = 0.1;
  s.blocks = blocks;
  s.zmax = 10;
  s.tc = 1e-4;
  return s;
}

const toml::value &contract()
{
  static const toml::value c = toml::parse(GRANVIB_CONTRACT);
  return c;
}

std::vector<std::string> strings(const toml::value &v, const std::string &table,
                                 const std::string &key)
{
  return toml::get<std::vector<std::string>>(toml::find(v, table, key));
}

// the keys at the starts `lead` marks in text: lead, then "key":
std::vector<std::string> keys_after(const std::string &text, const std::string &lead)
{
  std::vector<std::string> k;
  for (size_t p = text.find(lead); p != std::string::npos; p = text.find(lead, p + 1)) {
    const size_t a = p + lead.size(), e = text.find('"', a);
    if (e != std::string::npos && e + 1 < text.size() && text[e + 1] == ':')
      k.push_back(text.substr(a, e - a));
  }
  return k;
}

// the top-level keys of summary.json, in order (its members sit at two spaces' indentation)
std::vector<std::string> top_keys(const std::string &json) { return keys_after(json, "\n  \""); }

// the member keys of the flat object `name` (strings and arrays inside it hold no '{', '}')
std::vector<std::string> member_keys(const std::string &json, const std::string &name)
{
  const size_t a = json.find("\n  \"" + name + "\": {");
  if (a == std::string::npos) return {};
  const size_t b = json.find('{', a), e = json.find('}', b);
  const std::string body = json.substr(b, e - b);
  std::vector<std::string> k = keys_after(body, "{\"");
  const std::vector<std::string> more = keys_after(body, ", \"");
  k.insert(k.end(), more.begin(), more.end());
  return k;
}

std::string header(const std::string &csv) { return csv.substr(0, csv.find('\n')); }

std::string joined(const std::vector<std::string> &v)
{
  std::string s;
  for (size_t k = 0; k < v.size(); ++k) s += (k ? "," : "") + v[k];
  return s;
}

}    // namespace

// the contract's estimator: the delta-method error of the ratio of sums, not the standard error
// of the blocks' ratios
TEST(Output, BlockRatioIsTheContractsEstimator)
{
  // q = 2; sum (x - q y)^2 = 2; sqrt(2 / (3 2)) / 1
  EXPECT_NEAR(block_ratio({1, 2, 3}, {1, 1, 1}), std::sqrt(1.0 / 3.0), 1e-15);
  // q = 1, residuals +-1: sqrt(2 / 2) / (3 / 2) (the blocks' ratios 2, 0.5 would give 0.75)
  EXPECT_NEAR(block_ratio({2, 1}, {1, 2}), 2.0 / 3.0, 1e-15);
  // a sign does not change the error (beta = -perp / par)
  EXPECT_EQ(block_ratio({-2, -1}, {1, 2}), block_ratio({2, 1}, {1, 2}));
  EXPECT_TRUE(std::isnan(block_ratio({1}, {1})));            // B < 2
  EXPECT_TRUE(std::isnan(block_ratio({1, 2}, {0, 0})));      // Y = 0
  EXPECT_TRUE(std::isnan(block_ratio({0, 2, 0}, {0, 1, 0})));    // one block visited
  EXPECT_EQ(block_ratio({1, 2, 3}, {1, 2, 3}), 0.0);         // exact ratio in every block
  EXPECT_EQ(block_ratio({0, 0, 0}, {1, 0, 2}), 0.0);         // a block with y = 0 is data
  EXPECT_TRUE(std::isnan(block_ratio({0, 3, 0}, {0, 1, 0})));    // y != 0 in one block only
}

TEST(Output, SummaryKeysAndProfileColumnsFollowTheContract)
{
  const toml::value &c = contract();
  EXPECT_EQ(toml::find<int>(c, "contract", "version"), kContractVersion);
  EXPECT_EQ(toml::find<double>(c, "steadiness", "energy_drift_max"),
            Steadiness::kEnergyDriftMax);
  EXPECT_EQ(toml::find<double>(c, "steadiness", "beta_gap_max"), Steadiness::kBetaGapMax);
  EXPECT_EQ(toml::find<double>(c, "steadiness", "force_gap_max"), Steadiness::kForceGapMax);

  Engine e(contract_scene());
  ASSERT_TRUE(e.run_until(kInf));
  const std::string js = e.summary_json(1.0, 1, 1);
  std::vector<std::string> want = strings(c, "summary", "keys");
  const std::vector<std::string> extras =
      toml::get<std::vector<std::string>>(toml::find(c, "summary", "extras", "hard"));
  want.insert(want.end(), extras.begin(), extras.end());
  EXPECT_EQ(top_keys(js), want);
  for (const char *obj : {"window", "balance", "T", "T_err", "steady"})
    EXPECT_EQ(member_keys(js, obj),
              toml::get<std::vector<std::string>>(toml::find(c, "summary", obj)))
        << obj;
  EXPECT_NE(js.find("\"contract\": " + std::to_string(kContractVersion)), std::string::npos);
  EXPECT_EQ(header(e.profiles_map_csv()), joined(toml::get<std::vector<std::string>>(
                                             toml::find(c, "profiles", "rz", "columns"))));
  EXPECT_EQ(header(e.profiles_z_csv()), joined(toml::get<std::vector<std::string>>(
                                            toml::find(c, "profiles", "z", "columns"))));
}

// every window sum the outputs report is the sum of its blocks' sums, and the errors come from
// them: finite with several blocks, nan with one
TEST(Output, BlockSumsMakeTheWindowSumsAndTheErrors)
{
  Engine e(contract_scene());
  ASSERT_TRUE(e.run_until(kInf));
  const Tally &t = e.tally();
  const Results R = e.results();
  double par = 0, perp = 0, pw = 0, pb = 0, imp = 0, samples = 0, binned_par = 0, n = 0;
  for (int k = 0; k < t.blocks(); ++k) {
    const Tally::Block &b = t.block(k);
    par += b.par, perp += b.perp, pw += b.pw, pb += b.pb, imp += b.impulse;
    samples += b.samples;
    EXPECT_GT(b.samples, 0) << "block " << k;
    for (size_t q = 0; q < t.bins(); ++q) {
      binned_par += t.bin_pp_sums(k, q).par;
      n += t.bin_sample(k, q).n;
    }
  }
  const double tol = 1e-9 * std::fabs(R.D_pp_par * R.time);
  EXPECT_NEAR(par, e.ledger().pp_par.value(), tol);
  EXPECT_NEAR(perp, e.ledger().pp_perp.value(), tol);
  EXPECT_NEAR(pw, e.ledger().pw.value(), tol);
  EXPECT_NEAR(pb, e.ledger().pb.value(), tol);
  EXPECT_NEAR(imp, e.ledger().base_impulse.value(), 1e-9 * imp);
  EXPECT_EQ(samples, double(t.samples()));
  EXPECT_NEAR(binned_par, par, 0.05 * std::fabs(par));    // (pairs above zmax are not binned)
  EXPECT_GT(n, 0.9 * double(t.samples()) * 120);
  for (double err : {R.P_b_err, R.D_pp_err, R.D_pp_par_err, R.D_pp_perp_err, R.D_pw_err,
                     R.beta_err, R.beta_wall_err, R.base_force_err, R.T_err[0], R.T_err[2]}) {
    EXPECT_TRUE(std::isfinite(err));
    EXPECT_GT(err, 0.0);
  }
  EXPECT_EQ(R.base_force_expected, 120.0);
  // the z profile's first slice: every error column finite
  std::istringstream z(e.profiles_z_csv());
  std::string line;
  while (std::getline(z, line) && (line[0] == 'z' || line[0] == '#')) {
  }
  EXPECT_EQ(line.find("nan"), std::string::npos) << line;

  Engine one(contract_scene(1));
  ASSERT_TRUE(one.run_until(kInf));
  const Results r1 = one.results();
  EXPECT_TRUE(std::isnan(r1.beta_err));
  EXPECT_TRUE(std::isnan(r1.P_b_err));
  EXPECT_NE(one.summary_json(1.0, 1, 1).find("\"beta_err\": null"), std::string::npos);
}

TEST(Output, SteadinessVerdict)
{
  Results R;
  R.time = 100;
  R.P_b = 10;
  R.delta_Phi = 5;    // 5 / (10 100) = 0.005: within 0.02
  R.beta = 0.15, R.beta_wall = 0.151, R.beta_err = 0.001, R.beta_wall_err = 0.001;
  R.base_force_mean = 100.5, R.base_force_expected = 100;
  Steadiness s = steadiness(R);
  EXPECT_TRUE(s.steady);
  EXPECT_NEAR(s.energy_drift, 0.005, 1e-15);
  EXPECT_NEAR(s.beta_gap, -0.001 / std::max(std::sqrt(2e-6), 0.0015), 1e-12);
  EXPECT_NEAR(s.force_gap, 0.005, 1e-12);
  R.delta_K_par = 30;    // 0.035
  R.beta_wall = 0.16;    // -0.01 / 0.0015 = -6.7 sigma
  R.base_force_mean = 97;
  s = steadiness(R);
  EXPECT_FALSE(s.steady);
  ASSERT_EQ(s.reasons.size(), 3u);
  EXPECT_NE(s.reasons[0].find("energy_drift"), std::string::npos);
  EXPECT_NE(s.reasons[1].find("beta_gap"), std::string::npos);
  EXPECT_NE(s.reasons[2].find("force_gap"), std::string::npos);
  R.beta_err = R.beta_wall_err = kNaN;    // errors missing (one block): the floor 0.01 beta
  s = steadiness(R);
  EXPECT_NEAR(s.beta_gap, -0.01 / 0.0015, 1e-12);
  R.wall = false;    // no wall: no beta_gap
  s = steadiness(R);
  EXPECT_TRUE(std::isnan(s.beta_gap));
  EXPECT_EQ(s.reasons.size(), 2u);
}

// mid-window: the blocks the window has reached hold the bins' sums (their differences of the
// copies taken at the blocks' starts add up to the running sums), the later ones nothing
TEST(Output, BinBlocksMidWindow)
{
  Scene s = contract_scene();
  s.zmax = 80;    // every pair and every sample binned
  Engine e(s);
  const double mid = 0.5 * (e.t_start() + e.t_end());
  ASSERT_FALSE(e.run_until(mid));
  const Tally &t = e.tally();
  const Results R = e.results();
  const int B = t.blocks_covered(R.time);
  ASSERT_GT(B, 1);
  ASSERT_LT(B, t.blocks());
  double tot_n = 0, blk_n = 0, later = 0;
  std::vector<double> par(size_t(t.blocks()), 0.0), n(size_t(t.blocks()), 0.0);
  for (size_t b = 0; b < t.bins(); ++b) {
    tot_n += t.bin_sample(b).n;
    for (int k = 0; k < t.blocks(); ++k) {
      (k < B ? blk_n : later) += t.bin_sample(k, b).n;
      if (k >= B) later += std::fabs(t.bin_pp_sums(k, b).par);
      par[size_t(k)] += t.bin_pp_sums(k, b).par;
      n[size_t(k)] += t.bin_sample(k, b).n;
    }
  }
  EXPECT_EQ(blk_n, tot_n);    // integers
  EXPECT_EQ(later, 0.0);
  // each block's bins hold that block's bookings
  for (int k = 0; k < B; ++k) {
    EXPECT_NEAR(par[size_t(k)], t.block(k).par, 1e-9 * std::fabs(t.block(k).par)) << k;
    EXPECT_EQ(n[size_t(k)], t.block(k).samples * 120.0) << k;
  }
  EXPECT_TRUE(std::isfinite(R.beta_err));
  EXPECT_EQ(t.block_lengths(R.time).size(), size_t(B));
}
