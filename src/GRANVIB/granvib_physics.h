// GRANVIB shared physics: no LAMMPS; used by the LAMMPS styles (src/GRANVIB) and by the
// event-driven engine (tools/edmd). Units: d = m = g = 1 unless the caller says otherwise.
//   BaseMotion      the base of both engines (fix granvib/base; the engine's base predictor and
//                   collisions); peak_speed() bounds a scene's base speed (tools/edmd/scene.cpp)
//   collide_*       the hard engine's collision rules with the paper's directional energy split
//   SpringDashpot   the soft contacts: from_e_kn gives the fixes their damping and contact time;
//                   from_e_tc is the relation python/granvib/physics.py uses for the soft
//                   engine's kn (granvib-scene prints it; unittest/python/test_schema_agreement.py
//                   checks that the two agree)
//
// Reference: P. E. Krouskop and J. Talbot, "Anisotropic energy distribution in three-dimensional
// vibrofluidized granular systems", Eqs. (1)-(6) and (13).
#ifndef GRANVIB_PHYSICS_H
#define GRANVIB_PHYSICS_H

#include <cmath>

namespace granvib {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------
// Base kinematics. Phase s = frac(nu (t - t0) + phase) in [0, 1).
//   sawtooth (symmetric triangle): z = z0 + A tri(s), tri = 4s (s<1/4), 2-4s (1/4<=s<3/4),
//   4s-4 (s>=3/4); speed +-4 A nu; starts at z0 moving up, like the sine.
//   sine: z = z0 + A sin(2 pi s) (as LAMMPS' fix wall/gran wiggle).
// ---------------------------------------------------------------------------------------------
enum class Waveform { Sawtooth, Sine };

struct BaseMotion {
  Waveform waveform = Waveform::Sawtooth;
  double amplitude = 0.0;    // A
  double frequency = 1.0;    // nu
  double z0 = 0.0;           // centre of the oscillation
  double phase = 0.0;        // phase offset in periods, [0, 1)

  double phase_at(double t) const
  {
    const double x = frequency * t + phase;
    return x - std::floor(x);
  }
  double z(double t) const
  {
    const double s = phase_at(t);
    if (waveform == Waveform::Sine) return z0 + amplitude * std::sin(2.0 * kPi * s);
    return z0 + amplitude * tri(s);
  }
  double v(double t) const
  {
    const double s = phase_at(t);
    if (waveform == Waveform::Sine)
      return 2.0 * kPi * frequency * amplitude * std::cos(2.0 * kPi * s);
    return (s < 0.25 || s >= 0.75) ? 4.0 * amplitude * frequency : -4.0 * amplitude * frequency;
  }
  // the peak base speed: 4 A nu (sawtooth, the speed of every segment) or 2 pi A nu (sine)
  double peak_speed() const
  {
    return waveform == Waveform::Sine ? 2.0 * kPi * amplitude * frequency
                                      : 4.0 * amplitude * frequency;
  }
  static double tri(double s)
  {
    if (s < 0.25) return 4.0 * s;
    if (s < 0.75) return 2.0 - 4.0 * s;
    return 4.0 * s - 4.0;
  }
};

// ---------------------------------------------------------------------------------------------
// Directional energy split. "par" is z (direction of driving), "perp" is x and y.
// ---------------------------------------------------------------------------------------------
struct EnergySplit {
  double par = 0.0;
  double perp = 0.0;
  double total() const { return par + perp; }
};

// Particle-particle collision, Eq. (1): n is the unit vector from i to j, c the restitution.
// Applies the impulse to vi, vj (equal masses m) and returns the energy change split as in
// Eq. (6): dE_alpha = m[(1+c)^2/4 (vr.n)^2 n_a^2 - (1+c)/2 (vr.n) n_a vr_a], vr = vi - vj.
// Returns false (and changes nothing) if the pair is not approaching (vr.n <= 0).
inline bool collide_pp(double m, double c, const double n[3], double vi[3], double vj[3],
                       EnergySplit *de)
{
  const double vr[3] = {vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]};
  const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
  if (!(vn > 0.0)) return false;
  const double f = 0.5 * (1.0 + c) * vn;    // |dv_i| along n
  double e[3];
  for (int a = 0; a < 3; ++a) {
    const double dva = f * n[a];
    e[a] = m * (dva * dva - dva * vr[a]);    // = m[(1+c)^2/4 vn^2 n_a^2 - (1+c)/2 vn n_a vr_a]
    vi[a] -= dva;
    vj[a] += dva;
  }
  if (de) {
    de->par = e[2];
    de->perp = e[0] + e[1];
  }
  return true;
}

// Particle-wall collision, Eq. (2): rhat is the horizontal unit vector from the centre to the
// contact point (outward). Returns the (perp) energy change, Eq. (5), or 0 if not approaching.
inline double collide_wall(double m, double cw, const double rhat[3], double v[3])
{
  const double vn = v[0] * rhat[0] + v[1] * rhat[1] + v[2] * rhat[2];
  if (!(vn > 0.0)) return 0.0;
  const double f = (1.0 + cw) * vn;
  for (int a = 0; a < 3; ++a) v[a] -= f * rhat[a];
  return -0.5 * m * (1.0 - cw * cw) * vn * vn;
}

// Particle-base collision, Eq. (3), with the base normal +z and base velocity vb (along z).
// Returns the (par) energy change, Eq. (5'), or 0 if the particle does not approach the base.
inline double collide_base(double m, double cb, double vb, double v[3])
{
  const double u = v[2] - vb;    // (v - v_b) . z, < 0 when approaching
  if (!(u < 0.0)) return 0.0;
  const double vz = v[2];
  v[2] = vz - (1.0 + cb) * u;
  return 0.5 * m * (v[2] * v[2] - vz * vz);
}

// ---------------------------------------------------------------------------------------------
// Linear spring-dashpot contact (soft spheres): F_n = k_n delta - m_eff gamma_n v_n, the form of
// LAMMPS' gran/hooke (gamma_n in 1/time). For restitution e in (0, 1] and contact time t_c:
//   gamma_n = -2 ln(e) / t_c,   k_n = m_eff (pi^2 / t_c^2 + gamma_n^2 / 4).
// Inverse: omega = sqrt(k_n/m_eff - gamma_n^2/4), t_c = pi/omega, e = exp(-gamma_n t_c / 2).
// ---------------------------------------------------------------------------------------------
struct SpringDashpot {
  double kn = 0.0;         // spring constant
  double gamma_n = 0.0;    // damping rate (1/time), damping force = m_eff gamma_n v_n
  double meff = 0.0;       // effective mass used
  double tc = 0.0;         // contact duration
  double e = 1.0;          // restitution

  static SpringDashpot from_e_tc(double e, double tc, double meff)
  {
    SpringDashpot s;
    s.e = e;
    s.tc = tc;
    s.meff = meff;
    s.gamma_n = -2.0 * std::log(e) / tc;
    s.kn = meff * (kPi * kPi / (tc * tc) + 0.25 * s.gamma_n * s.gamma_n);
    return s;
  }
  // damping such that the restitution is exactly e for this kn and effective mass
  static SpringDashpot from_e_kn(double e, double kn, double meff)
  {
    SpringDashpot s;
    s.e = e;
    s.kn = kn;
    s.meff = meff;
    const double le = std::log(e);
    s.gamma_n = -2.0 * le * std::sqrt(kn / meff) / std::sqrt(kPi * kPi + le * le);
    const double omega = std::sqrt(kn / meff - 0.25 * s.gamma_n * s.gamma_n);
    s.tc = kPi / omega;
    return s;
  }
};

}    // namespace granvib

#endif
