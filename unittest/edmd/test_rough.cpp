// Rough and polydisperse spheres (rough.h, the engine's species): Walton's rule against an
// independent matrix form of the same model, its conservation laws and its tangential
// restitution; an elastic, perfectly rough gas conserves energy; the fast scheduler against the
// brute-force reference with rough and polydisperse particles; resume bit for bit; the ledger's
// three channels close to round-off; the initial placement and the data file of species.
#include "test_util.h"

#include "initial.h"
#include "rough.h"
#include "snapshot.h"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <gtest/gtest.h>
#include <random>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace granvib::edmd;
using namespace granvib::edmd::test;

namespace {
using V3 = Eigen::Vector3d;

// The same model written as a constrained impulse problem, independently of rough.h: the
// generalised velocity u = (v_i, w_i, v_j, w_j), the contact Jacobian J with g = J u, the
// inverse mass matrix M^-1 and the contact's Delassus matrix W = J M^-1 J^T. The impulse
// lambda (on j, in the lab frame) is the one that takes g to g' = -c g_n n - beta_0 g_t
// (sticking); if its tangential part exceeds mu lambda_n, the sliding impulse with
// lambda_t = mu lambda_n along the sticking impulse's tangential direction.
struct Ref {
  V3 vi, wi, vj, wj;
};
Ref reference(const ContactLaw &law, const V3 &n, double mi, double ri, double Ii, V3 vi, V3 wi,
              double mj, double rj, double Ij, V3 vj, V3 wj)
{
  // g = vi - vj + (ri wi + rj wj) x n = vi - vj - ri [n]x wi - rj [n]x wj
  Eigen::Matrix3d nx;
  nx << 0, -n.z(), n.y(), n.z(), 0, -n.x(), -n.y(), n.x(), 0;
  Eigen::Matrix<double, 3, 12> J;
  J << Eigen::Matrix3d::Identity(), -ri * nx, -Eigen::Matrix3d::Identity(), -rj * nx;
  Eigen::Matrix<double, 12, 12> Minv = Eigen::Matrix<double, 12, 12>::Zero();
  const bool wall = !(mj > 0.0);
  Minv.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() / mi;
  Minv.block<3, 3>(3, 3) = Eigen::Matrix3d::Identity() / Ii;
  if (!wall) {
    Minv.block<3, 3>(6, 6) = Eigen::Matrix3d::Identity() / mj;
    Minv.block<3, 3>(9, 9) = Eigen::Matrix3d::Identity() / Ij;
  }
  Eigen::Matrix<double, 12, 1> u;
  u << vi, wi, vj, wj;
  const V3 g = J * u;
  const double gn = g.dot(n);
  const V3 gt = g - gn * n;
  const bool rough = law.mu > 0.0 && law.beta0 > -1.0;
  const V3 target = -law.c * gn * n - (rough ? law.beta0 : 1.0) * gt;
  const Eigen::Matrix3d W = J * Minv * J.transpose();
  // impulse p on body i's contact point (i gets +p, j gets -p): dg = W p
  V3 p = W.ldlt().solve(target - g);
  const double pn = p.dot(n);
  V3 pt = p - pn * n;
  if (rough && pt.norm() > law.mu * std::fabs(pn)) {
    // sliding: the normal impulse of a smooth contact, the tangential one capped, along -g_t
    const V3 pn_smooth = W.ldlt().solve(-(1.0 + law.c) * gn * n);
    const double jn = std::fabs(pn_smooth.dot(n)) / (n.dot(W.ldlt().solve(n))) *
                      (n.dot(W.ldlt().solve(n)));
    (void) jn;
    // with W = a I + b n n^T off the normal coupling (spheres: W is isotropic in the tangent
    // plane), the normal impulse is that of a smooth contact: (1 + c) g_n / (n^T W n)
    const double Jn = (1.0 + law.c) * gn / n.dot(W * n);
    p = -Jn * n - law.mu * Jn * gt.normalized();
  }
  const Eigen::Matrix<double, 12, 1> du = Minv * J.transpose() * p;
  Ref r{vi + du.segment<3>(0), wi + du.segment<3>(3), vj + du.segment<3>(6), wj + du.segment<3>(9)};
  return r;
}

V3 rnd3(std::mt19937_64 &rng, double s)
{
  std::normal_distribution<double> G(0.0, s);
  return V3(G(rng), G(rng), G(rng));
}

Scene rough_scene()
{
  Scene s;
  s.particles = 60;
  s.radius = 3.0;
  s.friction = 0.3;
  s.tangential_restitution = 0.4;
  s.wall_friction = 0.3;
  s.wall_tangential_restitution = 0.4;
  s.base_friction = 0.3;
  s.base_tangential_restitution = 0.4;
  s.frequency = 5.65;
  s.seed = 7;
  s.tc = 1e-3;
  s.equilibrate = 1e9;
  s.average = 1.0;
  s.zmax = 5;
  return s;
}

Scene species_scene()
{
  Scene s = rough_scene();
  SpeciesKeys a, b;
  a.name = "small", a.count = 45, a.diameter = 1.0, a.mass = 1.0;
  b.name = "large", b.count = 15, b.diameter = 1.5, b.mass = 3.375;
  s.species = {a, b};
  SpeciesPairKeys ab;
  ab.a = "small", ab.b = "large", ab.restitution = 0.8;
  s.species_pairs = {ab};
  validate(s);
  return s;
}
}    // namespace

TEST(Rough, WaltonMatchesTheMatrixFormOnRandomCollisions)
{
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int stuck = 0, slid = 0;
  for (int k = 0; k < 20000; ++k) {
    const int kind = k % 3;    // pair, wall, base
    ContactLaw law{U(rng), 2.0 * U(rng) * U(rng), -1.0 + 2.0 * U(rng)};
    const double mi = 0.2 + 3.0 * U(rng), ri = 0.3 + U(rng), Ii = (0.1 + 0.6 * U(rng)) * mi * ri * ri;
    double mj = 0.2 + 3.0 * U(rng), rj = 0.3 + U(rng), Ij = (0.1 + 0.6 * U(rng)) * mj * rj * rj;
    V3 n = rnd3(rng, 1.0).normalized();
    V3 vi = rnd3(rng, 1.0), wi = rnd3(rng, 2.0), vj = rnd3(rng, 1.0), wj = rnd3(rng, 2.0);
    if (kind == 1) n = V3(n.x(), n.y(), 0.0).normalized();
    if (kind == 2) n = V3(0, 0, -1);
    if (kind > 0) {    // the wall, the base (moving along z): infinite mass, no spin
      mj = 0.0, rj = 0.0, Ij = 0.0, wj = V3::Zero();
      vj = kind == 2 ? V3(0, 0, vj.z()) : V3::Zero();
    }
    if ((vi - vj).dot(n) <= 0.0) vi -= 2.0 * (vi - vj).dot(n) * n;    // approaching
    double a[3] = {vi.x(), vi.y(), vi.z()}, b[3] = {vj.x(), vj.y(), vj.z()};
    double wa[3] = {wi.x(), wi.y(), wi.z()}, wb[3] = {wj.x(), wj.y(), wj.z()};
    const double nn[3] = {n.x(), n.y(), n.z()};
    RoughChange rc;
    const Body bj = mj > 0 ? Body{b, wb, 1.0 / mj, rj, 1.0 / Ij} : Body{b, wb, 0.0, 0.0, 0.0};
    ASSERT_TRUE(walton(law, nn, Body{a, wa, 1.0 / mi, ri, 1.0 / Ii}, mi, bj, mj, &rc)) << k;
    (rc.stuck ? stuck : slid)++;
    const Ref r = reference(law, n, mi, ri, Ii, vi, wi, mj > 0 ? mj : 0.0, rj, Ij > 0 ? Ij : 1.0,
                            vj, wj);
    const double tol = 1e-10 * (1.0 + vi.norm() + wi.norm() + vj.norm() + wj.norm());
    for (int c = 0; c < 3; ++c) {
      ASSERT_NEAR(a[c], r.vi[c], tol) << "case " << k << " kind " << kind;
      ASSERT_NEAR(wa[c], r.wi[c], tol) << "case " << k << " kind " << kind;
      if (mj > 0) {
        ASSERT_NEAR(b[c], r.vj[c], tol) << "case " << k;
        ASSERT_NEAR(wb[c], r.wj[c], tol) << "case " << k;
      }
    }
  }
  EXPECT_GT(stuck, 2000);
  EXPECT_GT(slid, 2000);
}

// A pair's collision does not depend on which of the two is "i" (the schedulers apply it in
// either order), to the bit
TEST(Rough, PairRuleIsSymmetricToTheBit)
{
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    const ContactLaw law{U(rng), U(rng), -1.0 + 2.0 * U(rng)};
    const double mi = 0.5 + U(rng), ri = 0.3 + U(rng), Ii = 0.4 * mi * ri * ri;
    const double mj = 0.5 + U(rng), rj = 0.3 + U(rng), Ij = 0.4 * mj * rj * rj;
    const V3 n = rnd3(rng, 1.0).normalized();
    V3 vi = rnd3(rng, 1.0), wi = rnd3(rng, 2.0), vj = rnd3(rng, 1.0), wj = rnd3(rng, 2.0);
    if ((vi - vj).dot(n) <= 0.0) vi -= 2.0 * (vi - vj).dot(n) * n;
    double a1[3] = {vi.x(), vi.y(), vi.z()}, b1[3] = {vj.x(), vj.y(), vj.z()};
    double wa1[3] = {wi.x(), wi.y(), wi.z()}, wb1[3] = {wj.x(), wj.y(), wj.z()};
    double a2[3], b2[3], wa2[3], wb2[3];
    std::copy(a1, a1 + 3, a2), std::copy(b1, b1 + 3, b2);
    std::copy(wa1, wa1 + 3, wa2), std::copy(wb1, wb1 + 3, wb2);
    const double n1[3] = {n.x(), n.y(), n.z()}, n2[3] = {-n.x(), -n.y(), -n.z()};
    RoughChange r1, r2;
    ASSERT_TRUE(walton(law, n1, Body{a1, wa1, 1 / mi, ri, 1 / Ii}, mi,
                       Body{b1, wb1, 1 / mj, rj, 1 / Ij}, mj, &r1));
    ASSERT_TRUE(walton(law, n2, Body{b2, wb2, 1 / mj, rj, 1 / Ij}, mj,
                       Body{a2, wa2, 1 / mi, ri, 1 / Ii}, mi, &r2));
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(a1[c], a2[c]) << k;
      ASSERT_EQ(b1[c], b2[c]) << k;
      ASSERT_EQ(wa1[c], wa2[c]) << k;
      ASSERT_EQ(wb1[c], wb2[c]) << k;
    }
  }
}

TEST(Rough, ConservesMomentumAndAngularMomentumAboutTheContact)
{
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    ContactLaw law{U(rng), U(rng), -1.0 + 2.0 * U(rng)};
    const double mi = 0.5 + U(rng), ri = 0.3 + U(rng), Ii = 0.4 * mi * ri * ri;
    const double mj = 0.5 + U(rng), rj = 0.3 + U(rng), Ij = 0.4 * mj * rj * rj;
    const V3 n = rnd3(rng, 1.0).normalized();
    V3 vi = rnd3(rng, 1.0), wi = rnd3(rng, 2.0), vj = rnd3(rng, 1.0), wj = rnd3(rng, 2.0);
    if ((vi - vj).dot(n) <= 0.0) vi -= 2.0 * (vi - vj).dot(n) * n;
    // centres: i at 0, j at (ri + rj) n; contact point ri n
    const V3 xi(0, 0, 0), xj = (ri + rj) * n, xc = ri * n;
    const auto L = [&](const V3 &x, const V3 &v, const V3 &w, double m, double I) {
      return V3(I * w + m * (x - xc).cross(v));
    };
    const V3 P0 = mi * vi + mj * vj;
    const V3 Li0 = L(xi, vi, wi, mi, Ii), Lj0 = L(xj, vj, wj, mj, Ij);
    double a[3] = {vi.x(), vi.y(), vi.z()}, b[3] = {vj.x(), vj.y(), vj.z()};
    double wa[3] = {wi.x(), wi.y(), wi.z()}, wb[3] = {wj.x(), wj.y(), wj.z()};
    const double nn[3] = {n.x(), n.y(), n.z()};
    RoughChange rc;
    ASSERT_TRUE(walton(law, nn, Body{a, wa, 1.0 / mi, ri, 1.0 / Ii}, mi,
                       Body{b, wb, 1.0 / mj, rj, 1.0 / Ij}, mj, &rc));
    const V3 va(a[0], a[1], a[2]), vb(b[0], b[1], b[2]), Wa(wa[0], wa[1], wa[2]),
        Wb(wb[0], wb[1], wb[2]);
    EXPECT_LT((mi * va + mj * vb - P0).norm(), 1e-13 * (1 + P0.norm())) << k;
    // each body's angular momentum about the contact point: the impulse acts there
    EXPECT_LT((L(xi, va, Wa, mi, Ii) - Li0).norm(), 1e-12 * (1 + Li0.norm())) << k;
    EXPECT_LT((L(xj, vb, Wb, mj, Ij) - Lj0).norm(), 1e-12 * (1 + Lj0.norm())) << k;
    // the energy change it reports is the change of the bodies' kinetic energy
    const double K0 = 0.5 * (mi * vi.squaredNorm() + mj * vj.squaredNorm() + Ii * wi.squaredNorm() +
                             Ij * wj.squaredNorm());
    const double K1 = 0.5 * (mi * va.squaredNorm() + mj * vb.squaredNorm() + Ii * Wa.squaredNorm() +
                             Ij * Wb.squaredNorm());
    EXPECT_NEAR(rc.par + rc.perp + rc.rot, K1 - K0, 1e-12 * (1 + K0)) << k;
    EXPECT_NEAR(rc.de_i + rc.de_j, K1 - K0, 1e-12 * (1 + K0)) << k;
    EXPECT_LE(K1, K0 * (1 + 1e-13)) << "a dissipative rule gained energy, case " << k;
  }
}

// Identical spheres: the tangential restitution is Walton's
// beta = min(beta_0, -1 + mu (1 + c) (1 + 1/q) g_n / |g_t|)
TEST(Rough, TangentialRestitutionIsWaltons)
{
  const double c = 0.9, mu = 0.3, b0 = 0.4, q = 0.4, r = 0.5, m = 1.0, I = q * m * r * r;
  const ContactLaw law{c, mu, b0};
  int both[2] = {0, 0};
  for (int k = 1; k < 200; ++k) {
    const double psi = 1.5707 * k / 200.0;    // impact angle from the normal
    const double gn = std::cos(psi), gt = std::sin(psi);
    // i moves towards j along +x (n) with a tangential (y) relative contact velocity
    double a[3] = {0.5 * gn, 0.5 * gt, 0.0}, b[3] = {-0.5 * gn, -0.5 * gt, 0.0};
    double wa[3] = {0, 0, 0}, wb[3] = {0, 0, 0};
    const double n[3] = {1, 0, 0};
    RoughChange rc;
    ASSERT_TRUE(walton(law, n, Body{a, wa, 1 / m, r, 1 / I}, m, Body{b, wb, 1 / m, r, 1 / I}, m, &rc));
    // relative contact velocity after: g = va - vb + r (wa + wb) x n
    const double gty = (a[1] - b[1]) + r * ((wa[2] + wb[2]) * n[0] - (wa[0] + wb[0]) * n[2]);
    const double beta = -gty / gt;
    const double walton_beta = std::min(b0, -1.0 + mu * (1 + c) * (1 + 1 / q) * gn / gt);
    EXPECT_NEAR(beta, walton_beta, 1e-12) << "psi = " << psi;
    both[walton_beta < b0]++;
  }
  EXPECT_GT(both[0], 10);
  EXPECT_GT(both[1], 10);
}

// c = 1, beta_0 = 1 and a friction that never caps: every collision conserves the translational
// and rotational energy together; with an elastic, smooth, resting base and the periodic box
// nothing else exchanges energy
TEST(Rough, ElasticPerfectlyRoughGasConservesEnergy)
{
  Scene s;
  s.geometry = "periodic";
  s.box_x = s.box_y = 6.0;
  s.particles = 80;
  s.restitution = 1.0;
  s.friction = 1e6;
  s.tangential_restitution = 1.0;
  s.base_restitution = 1.0;
  s.amplitude = 0.0;
  s.temperature = 4.0;
  s.seed = 3;
  s.equilibrate = 1e9;
  s.average = 1.0;
  s.zmax = 5;
  Engine e(s);
  ASSERT_TRUE(e.rough());
  const double E0 = e.total_energy_at(0.0);
  e.run_events(50000);
  const Energies en = e.energies_at(e.now());
  EXPECT_GT(en.K_rot, 0.05 * (en.K_par + en.K_perp)) << "the spins never took up energy";
  EXPECT_NEAR(e.total_energy_at(e.now()), E0, 1e-11 * E0);
}

TEST(Rough, FastMatchesBruteForceReferenceWithRoughSpheres)
{
  const Scene s = rough_scene();
  Engine fast(s);
  const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
  const std::vector<Extra> ext(fast.extras().begin(), fast.extras().end());
  const std::vector<CollisionRec> log = expect_matches_reference(fast, s, init, 8000, [] {}, ext);
  int kinds[5] = {0, 0, 0, 0, 0};
  for (const CollisionRec &r : log) kinds[r.type]++;
  EXPECT_GT(kinds[kPair], 300);
  EXPECT_GT(kinds[kWall], 100);
  EXPECT_GT(kinds[kBase], 20);
}

TEST(Rough, FastMatchesBruteForceReferenceWithSpecies)
{
  const Scene s = species_scene();
  Engine fast(s);
  ASSERT_TRUE(fast.polydisperse());
  const std::vector<Particle> init(fast.particles().begin(), fast.particles().end());
  const std::vector<Extra> ext(fast.extras().begin(), fast.extras().end());
  const std::vector<CollisionRec> log = expect_matches_reference(fast, s, init, 8000, [] {}, ext);
  int large_pairs = 0;
  for (const CollisionRec &r : log)
    if (r.type == kPair && (ext[size_t(r.i)].species == 1 || ext[size_t(r.j)].species == 1))
      ++large_pairs;
  EXPECT_GT(large_pairs, 500);
  // and no two spheres overlap at the end (their contact distance r_i + r_j)
  const double t = fast.now();
  for (int i = 0; i < int(init.size()); ++i)
    for (int j = i + 1; j < int(init.size()); ++j) {
      const Particle a = fast.state_at(i, t), b = fast.state_at(j, t);
      const double d = std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                                 (a.z - b.z) * (a.z - b.z));
      EXPECT_GT(d, fast.extras()[size_t(i)].r + fast.extras()[size_t(j)].r - 1e-9) << i << ' ' << j;
    }
}

TEST(Rough, ResumesBitForBit)
{
  for (const Scene &s0 : {rough_scene(), species_scene()}) {
    Scene s = s0;
    s.equilibrate = 2.0;
    s.average = 4.0;
    Engine full(s), part(s);
    part.run_events(20000);
    const std::string path = "edmd_rough_ck_" + std::to_string(::getpid()) + ".bin";
    part.save(path);
    Engine cur = Engine::load(path);
    std::remove(path.c_str());
    ASSERT_TRUE(full.run_until(kInf));
    ASSERT_TRUE(cur.run_until(kInf));
    ASSERT_EQ(full.events(), cur.events());
    for (size_t i = 0; i < full.particles().size(); ++i) {
      EXPECT_EQ(full.particles()[i].x, cur.particles()[i].x) << i;
      EXPECT_EQ(full.extras()[i].wz, cur.extras()[i].wz) << i;
    }
    // the summaries but for the scheduler's own counters (not part of the state)
    const auto physics = [](const std::string &js) { return js.substr(0, js.find("\"performance\"")); };
    EXPECT_EQ(physics(full.summary_json(0, 0, 0)), physics(cur.summary_json(0, 0, 0)));
  }
}

TEST(Rough, LedgerClosesInEveryChannel)
{
  for (const Scene &s0 : {rough_scene(), species_scene()}) {
    Scene s = s0;
    s.particles = s0.species.empty() ? 200 : s0.particles;
    s.radius = 5.0;
    s.equilibrate = 5.0;
    s.average = 20.0;
    Engine e(s);
    ASSERT_TRUE(e.run_until(kInf));
    const Results R = e.results();
    EXPECT_LT(std::fabs(R.par_residual), 1e-12);
    EXPECT_LT(std::fabs(R.perp_residual), 1e-12);
    EXPECT_LT(std::fabs(R.rot_residual), 1e-12);
    // friction at the wall and base moves energy into every channel
    EXPECT_NE(R.D_pw_par, 0.0);
    EXPECT_NE(R.D_pw_rot, 0.0);
    EXPECT_NE(R.P_b_perp, 0.0);
    EXPECT_NE(R.P_b_rot, 0.0);
    EXPECT_NE(R.D_pp_rot, 0.0);
    EXPECT_GT(R.T_rot, 0.0);
    EXPECT_NEAR(R.P_b, R.P_b_par + R.P_b_perp + R.P_b_rot, 1e-9 * std::fabs(R.P_b));
    if (!s.species.empty()) {
      ASSERT_EQ(R.species.size(), 2u);
      double pb = 0, pp = 0, pw = 0;
      for (const auto &q : R.species) pb += q.P_b, pp += q.D_pp, pw += q.D_pw;
      EXPECT_NEAR(pb, R.P_b, 1e-9 * std::fabs(R.P_b));
      EXPECT_NEAR(pp, R.D_pp, 1e-9 * std::fabs(R.D_pp));
      EXPECT_NEAR(pw, R.D_pw, 1e-9 * std::fabs(R.D_pw));
    }
  }
}

TEST(Rough, SpeciesPlacementAndDataFile)
{
  Scene s = species_scene();
  std::vector<Extra> ext;
  const std::vector<Particle> p = initial_state(s, &ext);
  ASSERT_EQ(ext.size(), p.size());
  int count[2] = {0, 0};
  for (const Extra &x : ext) {
    count[x.species]++;
    EXPECT_EQ(x.r, 0.5 * s.diameter_of(x.species));
  }
  EXPECT_EQ(count[0], 45);
  EXPECT_EQ(count[1], 15);
  for (size_t i = 0; i < p.size(); ++i) {
    EXPECT_GE(p[i].z, s.amplitude + ext[i].r);
    EXPECT_LE(std::hypot(p[i].x, p[i].y), s.radius - ext[i].r);
    for (size_t j = i + 1; j < p.size(); ++j) {
      const double d = std::sqrt((p[i].x - p[j].x) * (p[i].x - p[j].x) +
                                 (p[i].y - p[j].y) * (p[i].y - p[j].y) +
                                 (p[i].z - p[j].z) * (p[i].z - p[j].z));
      EXPECT_GE(d, ext[i].r + ext[j].r);
    }
  }
  const std::string data = lammps_data(s, p, 0.0, "test", &ext);
  EXPECT_NE(data.find("2 atom types"), std::string::npos);
  // a large sphere's row: type 2, diameter 1.5, density 3.375 / (pi 1.5^3 / 6) = 6 / pi
  size_t large = 0;
  while (ext[large].species != 1) ++large;
  char head[64];
  std::snprintf(head, sizeof head, "\n%zu 2 1.5 ", large + 1);
  EXPECT_NE(data.find(head), std::string::npos) << data.substr(0, 600);
  // the same scene without species: the same bits as ever (unit spheres, type 1)
  Scene u = rough_scene();
  const std::vector<Particle> pu = initial_state(u);
  std::vector<Extra> xu;
  const std::vector<Particle> pu2 = initial_state(u, &xu);
  ASSERT_EQ(pu.size(), pu2.size());
  for (size_t i = 0; i < pu.size(); ++i) EXPECT_EQ(pu[i].x, pu2[i].x);
}

TEST(Rough, RefusesWhatItCannotFollow)
{
  Scene s = rough_scene();
  s.tc = 0.0;
  EXPECT_THROW(validate_run(s), SceneError);    // a rough wall needs the TC model
  s.wall_friction = 0.0;
  s.base_friction = 0.0;
  EXPECT_NO_THROW(validate_run(s));    // rough pairs alone: the smooth continuations hold
  Scene p = species_scene();
  p.tc = 0.0;
  try {
    validate_run(p);
    ADD_FAILURE() << "a polydisperse bed without the TC model ran";
  } catch (const SceneError &e) {
    EXPECT_NE(std::string(e.what()).find("[hard] tc"), std::string::npos) << e.what();
  }
}

// The vector screen with each pair's contact distance gives the scalar screen's events, bit for
// bit (and both the reference's: FastMatchesBruteForceReferenceWithSpecies)
TEST(Rough, SpeciesScalarAndVectorScreensAgree)
{
  const Scene s = species_scene();
  Engine a(s), b(s);
  a.tuning.simd_scan = false;
  b.tuning.simd_scan = true;
  std::vector<CollisionRec> la, lb;
  a.hooks.on_collision = b.hooks.on_collision = log_collision;
  a.hooks.on_collision_ctx = &la;
  b.hooks.on_collision_ctx = &lb;
  a.run_events(30000);
  b.run_events(30000);
  ASSERT_GT(la.size(), 5000u);
  EXPECT_EQ(same_prefix(la, lb), la.size());
}

// Snapshots and the final data file of a rough bed of two species: the species as the type, each
// particle's radius, and its spin (OVITO and read_dump read them)
TEST(Rough, SnapshotsCarryTypeRadiusAndSpin)
{
  const Scene s = species_scene();
  Engine e(s);
  e.run_events(20000);
  const std::string f = dump_frame(e, 0, e.now());
  EXPECT_NE(f.find("ITEM: ATOMS id type x y z vx vy vz radius omegax omegay omegaz\n"),
            std::string::npos);
  const std::vector<Extra> x = extras_by_id(e);
  size_t large = 0;
  while (x[large].species != 1) ++large;
  std::istringstream is(f.substr(f.find("omegaz\n") + 7));
  std::string line;
  int nonzero_spins = 0;
  for (size_t i = 0; std::getline(is, line); ++i) {
    std::istringstream ls(line);
    double v[12];
    for (double &q : v) ls >> q;
    ASSERT_EQ(v[0], double(i + 1));
    EXPECT_EQ(v[1], double(x[i].species + 1)) << "atom " << i + 1;
    EXPECT_EQ(v[8], x[i].r);
    EXPECT_EQ(v[11], x[i].wz);
    nonzero_spins += v[9] != 0.0;
  }
  EXPECT_GT(nonzero_spins, 30);
  EXPECT_EQ(x[large].r, 0.75);
}

// Two species of one size: the smooth unit spheres' continuations (riding here) stay on, and every
// energy change, the riders' base work too, is a species' own: three spheres dropped on a slow
// base (nu = 0.1, c_b = 0.3) ride it
TEST(Rough, SpeciesOfOneSizeKeepTheContinuationsAndShareEveryChange)
{
  Scene s = quiet_scene(5.0);
  s.equilibrate = 0.0;
  s.average = 40.0;
  s.blocks = 1;
  s.tc = 0.0;
  s.frequency = 0.1;
  s.base_restitution = 0.3;
  s.zmax = 10;
  s.particles = 3;
  SpeciesKeys a, b;
  a.name = "red", a.count = 1, a.diameter = 1.0, a.mass = 1.0;
  b.name = "blue", b.count = 2, b.diameter = 1.0, b.mass = 1.0;
  s.species = {a, b};
  validate(s);
  validate_run(s);    // (no TC model needed: unit spheres)
  std::vector<Particle> init = {make_particle(0.5, -0.3, 2.0, 0.2, 0.1, 0.0),
                                make_particle(-2.0, 1.0, 3.0, -0.1, 0.3, 0.5),
                                make_particle(1.5, 2.0, 1.5, 0.0, -0.2, -1.0)};
  std::vector<Extra> ext(3);
  ext[1].species = ext[2].species = 1;
  Engine e(s, init, ext);
  ASSERT_FALSE(e.polydisperse());
  ASSERT_TRUE(e.run_until(kInf));
  const Results R = e.results();
  EXPECT_GT(R.n_ride, 5u);
  ASSERT_EQ(R.species.size(), 2u);
  double pb = 0, pp = 0, pw = 0;
  for (const auto &q : R.species) pb += q.P_b, pp += q.D_pp, pw += q.D_pw;
  EXPECT_NEAR(pb, R.P_b, 1e-9 * std::fabs(R.P_b));
  EXPECT_NEAR(pp, R.D_pp, 1e-9 * std::fabs(R.D_pp) + 1e-15);
  EXPECT_NEAR(pw, R.D_pw, 1e-9 * std::fabs(R.D_pw) + 1e-15);
  EXPECT_LT(std::fabs(R.par_residual), 1e-12);
  EXPECT_LT(std::fabs(R.perp_residual), 1e-12);
}
