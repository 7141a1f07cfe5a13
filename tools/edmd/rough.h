// GRANVIB EDMD: rough collisions, Walton's three-parameter rule (O. R. Walton, in "Particulate
// two-phase flow", 1993; S. F. Foerster et al., Phys. Fluids 6, 1108 (1994)): normal restitution
// c, Coulomb friction mu and the tangential restitution beta_0 of sticking contacts. One rule for
// a pair of spheres of any masses, radii and moments of inertia, and for a sphere on the wall or
// the base (the other body of infinite mass, no spin, moving at its own velocity).
//
// With n the unit vector from body i to body j at contact (i's contact point x_i + r_i n), the
// relative velocity of the contact points is
//     g = v_i - v_j + (r_i w_i + r_j w_j) x n,   g_n = g . n (> 0: approaching),   g_t = g - g_n n.
// The normal impulse on j is J_n = (1 + c) g_n / (1/m_i + 1/m_j); the tangential one, along g_t,
// is the smaller of the sticking impulse, which turns g_t into -beta_0 g_t,
//     J_s = (1 + beta_0) |g_t| / (1/m_i + 1/m_j + r_i^2 / I_i + r_j^2 / I_j),
// and the sliding (Coulomb) one mu J_n. For identical spheres this is Walton's
//     beta = min(beta_0, -1 + mu (1 + c) (1 + 1/q) g_n / |g_t|),   q = I / (m r^2).
// The impulse P = -J_n n - J_t t (t = g_t / |g_t|) acts on i at its contact point, -P on j:
//     dv_i = P / m_i,  dv_j = -P / m_j,  dw_i = r_i (n x P) / I_i,  dw_j = r_j (n x P) / I_j.
// Linear momentum and the angular momentum of each body about the contact point are conserved
// (the tests check both); a contact with mu = 0 or beta_0 = -1 is smooth (J_t = 0).
#ifndef GRANVIB_EDMD_ROUGH_H
#define GRANVIB_EDMD_ROUGH_H

#include <cmath>

namespace granvib::edmd {

// the contact law of one kind of contact (pairs of two species, the wall, the base)
struct ContactLaw {
  double c = 1.0, mu = 0.0, beta0 = -1.0;
  bool rough() const { return mu > 0.0 && beta0 > -1.0; }
};

// One body in a collision: its velocity and spin (changed in place), inverse mass, radius and
// inverse moment of inertia (0 and 0 for the wall and the base: infinite mass, no spin).
struct Body {
  double *v, *w;
  double inv_m, r, inv_I;
};

// What the collision changed: the translational kinetic energy of the z motion (par) and of the
// x, y motion (perp) and the rotational one (rot), summed over the bodies of finite mass; and
// whether the contact stuck (the sticking impulse was the smaller).
struct RoughChange {
  double par = 0.0, perp = 0.0, rot = 0.0;
  double de_i = 0.0, de_j = 0.0;    // each body's own change (translation and spin)
  bool stuck = false;
};

// Walton's rule for bodies i and j along n (unit, from i to j); masses for the energies (0 for
// the wall or base). Returns false, changing nothing, when they are not approaching.
inline bool walton(const ContactLaw &law, const double n[3], Body bi, double mi, Body bj,
                   double mj, RoughChange *out)
{
  const double *vi = bi.v, *wi = bi.w, *vj = bj.v, *wj = bj.w;
  const double s[3] = {bi.r * wi[0] + bj.r * wj[0], bi.r * wi[1] + bj.r * wj[1],
                       bi.r * wi[2] + bj.r * wj[2]};
  const double g[3] = {vi[0] - vj[0] + (s[1] * n[2] - s[2] * n[1]),
                       vi[1] - vj[1] + (s[2] * n[0] - s[0] * n[2]),
                       vi[2] - vj[2] + (s[0] * n[1] - s[1] * n[0])};
  const double gn = g[0] * n[0] + g[1] * n[1] + g[2] * n[2];
  if (!(gn > 0.0)) return false;
  const double gt[3] = {g[0] - gn * n[0], g[1] - gn * n[1], g[2] - gn * n[2]};
  const double gtl = std::sqrt(gt[0] * gt[0] + gt[1] * gt[1] + gt[2] * gt[2]);
  const double inv_mn = bi.inv_m + bj.inv_m;
  const double jn = (1.0 + law.c) * gn / inv_mn;
  double jt = 0.0;
  bool stuck = false;
  if (law.rough() && gtl > 0.0) {
    // (grouped so that swapping i and j gives the same bits: any scheduler's order of a pair)
    const double inv_mt = inv_mn + (bi.r * bi.r * bi.inv_I + bj.r * bj.r * bj.inv_I);
    const double js = (1.0 + law.beta0) * gtl / inv_mt, jc = law.mu * jn;
    stuck = js <= jc;
    jt = (stuck ? js : jc) / gtl;    // per unit of g_t
  }
  // P = -jn n - jt g_t
  const double P[3] = {-jn * n[0] - jt * gt[0], -jn * n[1] - jt * gt[1], -jn * n[2] - jt * gt[2]};
  const double nxP[3] = {n[1] * P[2] - n[2] * P[1], n[2] * P[0] - n[0] * P[2],
                         n[0] * P[1] - n[1] * P[0]};
  RoughChange d;
  auto kin = [](const double *v, double m, double *par, double *perp) {
    *par += 0.5 * m * v[2] * v[2];
    *perp += 0.5 * m * (v[0] * v[0] + v[1] * v[1]);
  };
  auto rot = [](const double *w, double inv_I) {
    return inv_I > 0.0 ? 0.5 * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) / inv_I : 0.0;
  };
  double par0 = 0.0, perp0 = 0.0, par1 = 0.0, perp1 = 0.0;
  double pi0 = 0.0, qi0 = 0.0, pj0 = 0.0, qj0 = 0.0;
  kin(vi, mi, &pi0, &qi0);
  if (mj > 0.0) kin(vj, mj, &pj0, &qj0);
  par0 = pi0 + pj0, perp0 = qi0 + qj0;
  const double ri0 = rot(wi, bi.inv_I), rj0 = rot(wj, bj.inv_I), rot0 = ri0 + rj0;
  for (int a = 0; a < 3; ++a) {
    bi.v[a] += P[a] * bi.inv_m;
    bj.v[a] -= P[a] * bj.inv_m;
    if (jt != 0.0) {
      bi.w[a] += bi.r * bi.inv_I * nxP[a];
      bj.w[a] += bj.r * bj.inv_I * nxP[a];
    }
  }
  double pi1 = 0.0, qi1 = 0.0, pj1 = 0.0, qj1 = 0.0;
  kin(bi.v, mi, &pi1, &qi1);
  if (mj > 0.0) kin(bj.v, mj, &pj1, &qj1);
  par1 = pi1 + pj1, perp1 = qi1 + qj1;
  const double ri1 = rot(bi.w, bi.inv_I), rj1 = rot(bj.w, bj.inv_I);
  d.par = par1 - par0;
  d.perp = perp1 - perp0;
  d.rot = (ri1 + rj1) - rot0;
  d.de_i = (pi1 - pi0) + (qi1 - qi0) + (ri1 - ri0);
  d.de_j = (pj1 - pj0) + (qj1 - qj0) + (rj1 - rj0);
  d.stuck = stuck;
  *out = d;
  return true;
}

}    // namespace granvib::edmd

#endif
