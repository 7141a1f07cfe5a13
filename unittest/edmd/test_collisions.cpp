// Collision rules (granvib_physics.h as used by the engine): momentum, the paper's Delta E (Eqs
// 4, 5, 5') and its par/perp split (Eq 6).
#include "granvib_physics.h"

#include <cmath>
#include <gtest/gtest.h>
#include <random>

using namespace granvib;

TEST(Collisions, PairConservesMomentumAndGivesPaperEnergy)
{
  std::mt19937_64 rng(11);
  std::normal_distribution<double> G(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int applied = 0;
  for (int k = 0; k < 2000; ++k) {
    double n[3] = {G(rng), G(rng), G(rng)};
    const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double &x : n) x /= nn;
    double vi[3] = {G(rng), G(rng), G(rng)}, vj[3] = {G(rng), G(rng), G(rng)};
    const double c = U(rng);
    const double vi0[3] = {vi[0], vi[1], vi[2]}, vj0[3] = {vj[0], vj[1], vj[2]};
    const double vr[3] = {vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]};
    const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
    EnergySplit de;
    const bool ok = collide_pp(1.0, c, n, vi, vj, &de);
    ASSERT_EQ(ok, vn > 0.0);
    if (!ok) continue;
    ++applied;
    double K0 = 0, K1 = 0, K0z = 0, K1z = 0;
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(vi[a] + vj[a], vi0[a] + vj0[a], 1e-14);
      K0 += 0.5 * (vi0[a] * vi0[a] + vj0[a] * vj0[a]);
      K1 += 0.5 * (vi[a] * vi[a] + vj[a] * vj[a]);
    }
    K0z = 0.5 * (vi0[2] * vi0[2] + vj0[2] * vj0[2]);
    K1z = 0.5 * (vi[2] * vi[2] + vj[2] * vj[2]);
    // Eq (4)
    EXPECT_NEAR(de.total(), -0.25 * (1 - c * c) * vn * vn, 1e-13);
    EXPECT_NEAR(K1 - K0, de.total(), 1e-13);
    // Eq (6), written out independently
    const double par = 0.25 * (1 + c) * (1 + c) * vn * vn * n[2] * n[2] -
                       0.5 * (1 + c) * vn * n[2] * vr[2];
    EXPECT_NEAR(de.par, par, 1e-13);
    EXPECT_NEAR(K1z - K0z, de.par, 1e-13);
    EXPECT_LE(de.total(), 1e-15);
  }
  EXPECT_GT(applied, 500);
}

TEST(Collisions, WallAndBaseEnergies)
{
  std::mt19937_64 rng(5);
  std::normal_distribution<double> G(0.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const double th = 6.283185307179586 * (k + 0.5) / 1000;
    const double rhat[3] = {std::cos(th), std::sin(th), 0.0};
    double v[3] = {G(rng), G(rng), G(rng)};
    const double v0[3] = {v[0], v[1], v[2]};
    const double cw = 0.68;
    const double vn = v[0] * rhat[0] + v[1] * rhat[1];
    const double de = collide_wall(1.0, cw, rhat, v);
    if (vn > 0) {
      EXPECT_NEAR(de, -0.5 * (1 - cw * cw) * vn * vn, 1e-14);    // Eq (5)
      EXPECT_NEAR(v[0] * rhat[0] + v[1] * rhat[1], -cw * vn, 1e-14);
    } else {
      EXPECT_EQ(de, 0.0);
    }
    EXPECT_EQ(v[2], v0[2]);    // wall changes only perp
    // base, Eq (3) and the paper's Delta E^base
    double w[3] = {v0[0], v0[1], v0[2]};
    const double vb = 0.7 * G(rng), cb = 0.88;
    const double u = w[2] - vb;
    const double deb = collide_base(1.0, cb, vb, w);
    if (u < 0) {
      // paper: m/2 (1+cb)^2 u^2 - m (1+cb) v_z u  (r-hat = -z: signs cancel)
      EXPECT_NEAR(deb, 0.5 * (1 + cb) * (1 + cb) * u * u - (1 + cb) * v0[2] * u, 1e-13);
      EXPECT_NEAR(w[2] - vb, -cb * u, 1e-14);
    } else {
      EXPECT_EQ(deb, 0.0);
    }
    EXPECT_EQ(w[0], v0[0]);
    EXPECT_EQ(w[1], v0[1]);
  }
}
