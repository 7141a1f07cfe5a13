// Hard-engine extremes, label "validation": in process, so the exact energy and every
// particle's state can be checked. Each test prints what it measured (doc/extremes.md).
//
//  - ElasticStillBaseConservesEnergy1e7: c = c_w = c_b = 1, A = 0: |E(t) - E(0)| / E(0) < 1e-10
//    at every 10^6 events over 10^7 events.
//  - LongDrivenRunKeepsInvariants: driven dissipative bed (TC model), 2e7 events (more with
//    GRANVIB_LONG_EVENTS, e.g. 1e9): no overlap, no
//    particle outside the cylinder or below the base, both ledger residuals at round-off, checked
//    every 10^6 events.
//  - ElasticGasEquipartitionAndBarometricProfile: dilute elastic gas on a still elastic base:
//    T_x = T_y = T_z and eta(z) ~ exp(-m g z / T) within the statistical error.
//  - StrongDrivingNoSlowdown: v_b = 15.7 (A = 0.348, nu = 11.3) against v_b = 1.57: process CPU
//    time per event within 2x (the extra events are allowed, a slower event is not), and the bed
//    thrown high stays inside the cylinder and above the base.
#include "engine.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <gtest/gtest.h>
#include <sstream>
#include <string>
#include <vector>

using namespace granvib::edmd;

namespace {

struct Invariants {
  double max_overlap = 0;       // max (1 - |r_ij|) over pairs, > 0 means overlap
  double max_outside = 0;       // max (r - (R - 1/2))
  double max_below = 0;         // max (z_b + 1/2 - z)
  double max_z = -1e300;
};

Invariants check_state(const Engine &e)
{
  const Scene &s = e.scene();
  granvib::BaseMotion b;
  b.waveform = s.waveform == "sine" ? granvib::Waveform::Sine : granvib::Waveform::Sawtooth;
  b.amplitude = s.amplitude;
  b.frequency = s.frequency;
  const double t = e.now();
  const double zb = b.z(t);
  const int n = int(e.particles().size());
  std::vector<Particle> q(n);
  for (int i = 0; i < n; ++i) q[i] = e.state_at(i, t);
  Invariants inv;
  // sort by z: pairs closer than 1 in z only
  std::vector<int> ord(n);
  for (int i = 0; i < n; ++i) ord[i] = i;
  std::sort(ord.begin(), ord.end(), [&](int a, int c) { return q[a].z < q[c].z; });
  for (int k = 0; k < n; ++k) {
    const Particle &a = q[ord[k]];
    inv.max_outside = std::max(inv.max_outside, std::hypot(a.x, a.y) - (s.radius - 0.5));
    inv.max_below = std::max(inv.max_below, zb + 0.5 - a.z);
    inv.max_z = std::max(inv.max_z, a.z);
    for (int l = k + 1; l < n && q[ord[l]].z - a.z < 1.0; ++l) {
      const Particle &c = q[ord[l]];
      const double d2 = (a.x - c.x) * (a.x - c.x) + (a.y - c.y) * (a.y - c.y) +
                        (a.z - c.z) * (a.z - c.z);
      inv.max_overlap = std::max(inv.max_overlap, 1.0 - std::sqrt(d2));
    }
  }
  return inv;
}

double cpu_seconds() { return double(std::clock()) / CLOCKS_PER_SEC; }

}    // namespace

TEST(ExtremesHard, ElasticStillBaseConservesEnergy1e7)
{
  Scene s;
  s.particles = 400;
  s.radius = 6.0;
  s.amplitude = 0.0;
  s.restitution = s.wall_restitution = s.base_restitution = 1.0;
  s.seed = 11;
  s.temperature = 2.0;
  s.equilibrate = 1e12;    // never starts averaging: pure dynamics
  s.tc = 0.0;
  Engine e(s);
  const double E0 = e.total_energy_at(0.0);
  double worst = 0.0;
  const uint64_t total = 10000000, chunk = 1000000;
  const double c0 = cpu_seconds();
  for (uint64_t done = 0; done < total; done += chunk) {
    e.run_events(chunk);
    const double rel = std::fabs(e.total_energy_at(e.now()) - E0) / E0;
    worst = std::max(worst, rel);
  }
  const double cpu = cpu_seconds() - c0;
  const Invariants inv = check_state(e);
  std::printf("[measured] elastic, A = 0, N = %lld: %llu events (%llu collisions), t = %.6g, max "
              "|dE|/E0 = %.3e, final overlap %.2e, outside %.2e, below %.2e, %.1f s CPU\n",
              s.particles, (unsigned long long)e.events(),
              (unsigned long long)e.collisions(), e.now(), worst, inv.max_overlap,
              inv.max_outside, inv.max_below, cpu);
  EXPECT_EQ(e.events(), total);
  EXPECT_LT(worst, 1e-10);
  EXPECT_LT(inv.max_overlap, 1e-9);
  EXPECT_LT(inv.max_outside, 1e-9);
  EXPECT_LT(inv.max_below, 1e-9);
}

TEST(ExtremesHard, LongDrivenRunKeepsInvariants)
{
  Scene s;    // the paper's driving and restitutions, a smaller bed
  s.particles = 700;
  s.radius = 8.5;
  s.seed = 3;
  s.equilibrate = 0.0;
  s.average = 1e9;
  s.sample_interval = 1.0;
  s.blocks = 10;
  s.zmax = 40;
  s.tc = 1e-4;
  Engine e(s);
  // GRANVIB_LONG_EVENTS raises the count (e.g. 1e9 for a long run by hand: about 15 min of
  // CPU at ~1.5e6 events/s); the validation tier runs 2e7
  const char *env = std::getenv("GRANVIB_LONG_EVENTS");
  const uint64_t total = env ? uint64_t(std::atof(env)) : 20000000ull, chunk = 1000000;
  Invariants worst;
  double worst_par = 0, worst_perp = 0;
  const double c0 = cpu_seconds();
  for (uint64_t done = 0; done < total; done += chunk) {
    e.run_events(chunk);
    const Invariants inv = check_state(e);
    worst.max_overlap = std::max(worst.max_overlap, inv.max_overlap);
    worst.max_outside = std::max(worst.max_outside, inv.max_outside);
    worst.max_below = std::max(worst.max_below, inv.max_below);
    worst.max_z = std::max(worst.max_z, inv.max_z);
    const Results r = e.results();
    worst_par = std::max(worst_par, std::fabs(r.par_residual));
    worst_perp = std::max(worst_perp, std::fabs(r.perp_residual));
  }
  const double cpu = cpu_seconds() - c0;
  const Results r = e.results();
  std::printf("[measured] driven N = %lld, tc = 1e-4: %llu events (%llu pair, %llu wall, %llu "
              "base), t = %.6g, max overlap %.2e, outside %.2e, below base %.2e, highest z "
              "%.3g, max |residual| par %.2e perp %.2e, beta = %.4f, %.1f s CPU\n",
              s.particles, (unsigned long long)e.events(), (unsigned long long)r.n_pp,
              (unsigned long long)r.n_wall, (unsigned long long)r.n_base, e.now(),
              worst.max_overlap, worst.max_outside, worst.max_below, worst.max_z, worst_par,
              worst_perp, r.beta, cpu);
  EXPECT_GE(e.events(), total);
  EXPECT_LT(worst.max_overlap, 1e-9);
  EXPECT_LT(worst.max_outside, 1e-9);
  EXPECT_LT(worst.max_below, 1e-9);
  EXPECT_LT(worst_par, 1e-12);
  EXPECT_LT(worst_perp, 1e-12);
}

TEST(ExtremesHard, ElasticGasEquipartitionAndBarometricProfile)
{
  Scene s;
  // N = 200: the energy is conserved exactly, so the ensemble is microcanonical and the
  // one-particle height distribution is exp(-z/T) only up to O(1/N) (with N = 30 the apparent
  // barometric T came out 3-4 % high); R = 40: packing ~ 0.007 at the base, and the first-order
  // excluded-volume correction (fit ln eta + 8 eta, not ln eta) removes the rest
  s.particles = 200;
  s.radius = 40.0;
  s.amplitude = 0.0;
  s.restitution = s.wall_restitution = s.base_restitution = 1.0;
  s.temperature = 4.0;
  s.seed = 21;
  s.equilibrate = 300;
  s.average = 16000;
  s.sample_interval = 0.2;
  s.blocks = 10;
  s.dr = 40.0;
  s.dz = 0.5;
  s.zmax = 30;
  s.tc = 0.0;
  Engine e(s);
  ASSERT_TRUE(e.run_until(kInf));
  const Results r = e.results();
  const double T = (r.T[0] + r.T[1] + r.T[2]) / 3.0;
  // barometric: least-squares slope of ln eta(z) + 8 eta over the bins from z = 1 to 0.5 + 3 T,
  // weighted by the counts (Poisson: var(ln n) ~ 1/n)
  std::istringstream is(e.profiles_z_csv());
  std::string line;
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  int used = 0;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'z') continue;
    double z, eta;
    if (std::sscanf(line.c_str(), "%lf,%lf", &z, &eta) != 2) continue;
    if (z < 1.0 || z > 0.5 + 3.0 * T || !(eta > 0)) continue;
    const double w = eta, y = std::log(eta) + 8.0 * eta;
    sw += w, sx += w * z, sy += w * y, sxx += w * z * z, sxy += w * z * y;
    ++used;
  }
  ASSERT_GT(used, 5);
  const double slope = (sw * sxy - sx * sy) / (sw * sxx - sx * sx);
  const double Tbar = -s.gravity / slope;    // m = 1
  std::printf("[measured] elastic gas N = 200, R = 40: T_x = %.4f, T_y = %.4f, T_z = %.4f, "
              "barometric T from the ln eta(z) + 8 eta slope = %.4f (%d bins), %llu pair collisions, "
              "residuals %.1e %.1e\n",
              r.T[0], r.T[1], r.T[2], Tbar, used, (unsigned long long)r.n_pp, r.par_residual,
              r.perp_residual);
  EXPECT_NEAR(r.T[0] / T, 1.0, 0.02);
  EXPECT_NEAR(r.T[1] / T, 1.0, 0.02);
  EXPECT_NEAR(r.T[2] / T, 1.0, 0.02);
  EXPECT_NEAR(Tbar / T, 1.0, 0.02);
  EXPECT_NEAR(r.P_b, 0.0, 1e-12);    // a still elastic base gives no energy
  EXPECT_NEAR(r.D_pp, 0.0, 1e-12);
}

TEST(ExtremesHard, StrongDrivingNoSlowdown)
{
  auto scene = [](double nu) {
    Scene s;
    s.particles = 700;
    s.radius = 8.5;
    s.amplitude = 0.348;
    s.frequency = nu;
    s.seed = 9;
    s.equilibrate = 0.0;
    s.average = 1e9;
    s.sample_interval = 0.5;
    s.zmax = 30;
    s.tc = 1e-4;
    return s;
  };
  double per_event[2] = {0, 0}, rate[2] = {0, 0}, zmax[2] = {0, 0};
  const double nus[2] = {1.13, 11.3};
  for (int k = 0; k < 2; ++k) {
    Engine e(scene(nus[k]));
    e.run_until(30.0);    // transient: the bed expands
    const uint64_t ev0 = e.events();
    const double t0 = e.now(), c0 = cpu_seconds();
    e.run_events(3000000);
    const double cpu = cpu_seconds() - c0;
    per_event[k] = cpu / double(e.events() - ev0);
    rate[k] = double(e.events() - ev0) / (e.now() - t0);
    const Invariants inv = check_state(e);
    zmax[k] = inv.max_z;
    EXPECT_LT(inv.max_overlap, 1e-9);
    EXPECT_LT(inv.max_outside, 1e-9);
    EXPECT_LT(inv.max_below, 1e-9);
  }
  std::printf("[measured] N = 700: v_b = 1.57: %.3g us/event, %.3g events per time unit, top "
              "z %.3g; v_b = 15.7: %.3g us/event, %.3g events per time unit, top z %.3g; CPU "
              "cost per event ratio %.2f\n",
              1e6 * per_event[0], rate[0], zmax[0], 1e6 * per_event[1], rate[1], zmax[1],
              per_event[1] / per_event[0]);
  EXPECT_GT(zmax[1], zmax[0]);                    // thrown higher
  EXPECT_LT(per_event[1], 2.0 * per_event[0]);    // no slower per event
}
