/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: linear spring-dashpot contact force averaged over the
   kick window of velocity Verlet.

   Switching a spring-dashpot force on at the first step with overlap (and
   off at the last) makes the restitution depend on where in a step the
   contact begins and ends: an O(dt/t_c) error (about 1% at dt = t_c/50 for
   e = 0.68). The fixes granvib/base and granvib/wall instead apply, at t_n,
   the average of kn delta + m gamma u over the window [t_n - dt/2, t_n + dt/2]
   with the overlap extrapolated linearly, delta(s) = delta_n + u s, and only
   the part of the window with delta > 0 counted. Inside a contact this is the
   usual force; at its ends the force ramps with the fraction of the window in
   contact. Measured restitution then stays within 0.35% of e at dt = t_c/100
   (tests in unittest/lammps/test_collisions.py).
------------------------------------------------------------------------- */

#ifndef LMP_GRANVIB_CONTACT_H
#define LMP_GRANVIB_CONTACT_H

#include "error.h"
#include "granvib_physics.h"

namespace LAMMPS_NS {
namespace granvib_contact {

  // delta: overlap at t_n (may be < 0), u: d(delta)/dt (> 0 approaching), dt: timestep,
  // kn: spring, mgam: m * gamma. Returns the repulsive force (> 0 pushes apart); 0 if the
  // window has no overlap. Sets *in_contact.
  inline double window_force(double delta, double u, double dt, double kn, double mgam,
                             bool *in_contact)
  {
    double a = -0.5 * dt, b = 0.5 * dt;
    if (u > 0.0) {
      const double s0 = -delta / u;
      if (s0 > a) a = s0;
    } else if (u < 0.0) {
      const double s0 = -delta / u;
      if (s0 < b) b = s0;
    } else if (delta <= 0.0) {
      *in_contact = false;
      return 0.0;
    }
    if (b <= a) {
      *in_contact = false;
      return 0.0;
    }
    *in_contact = true;
    const double len = b - a;
    const double integral = delta * len + 0.5 * u * (b * b - a * a);
    return (kn * integral + mgam * u * len) / dt;
  }

  // The contact in any LAMMPS unit style: a force F changes the velocity of mass m by
  // ftm2v F dt / m, so the spring acts as kn ftm2v and the damping rate (1/time) of
  // F = m gamma u is ftm2v gamma. The exact restitution e needs the physical rate of
  // SpringDashpot::from_e_kn(e, kn ftm2v, m); the coefficient in force units is that / ftm2v.
  inline granvib::SpringDashpot contact_in_units(double e, double kn, double mass, double ftm2v)
  {
    return granvib::SpringDashpot::from_e_kn(e, kn * ftm2v, mass);
  }

  // The timestep against the contact time that kn, the restitution e and the lightest mass
  // imply: an error above t_c/5, a warning (rank 0) above t_c/20. style: "Fix granvib/base",
  // ename: the restitution's name in the message ("c_b"); ftm2v: force->ftm2v.
  inline void check_timestep(Error *error, int me, const char *style, const char *ename,
                             double e, double kn, double mass, double dt, double ftm2v)
  {
    if (mass <= 0.0) error->all(FLERR, "{}: a particle has mass {} <= 0", style, mass);
    const auto sd = contact_in_units(e, kn, mass, ftm2v);
    if (dt > sd.tc / 5.0)
      error->all(FLERR,
                 "{} timestep {} exceeds t_c/5 = {} (contact time t_c = {} for kn = {}, {} = {}, "
                 "mass {})",
                 style, dt, sd.tc / 5.0, sd.tc, kn, ename, e, mass);
    else if (dt > sd.tc / 20.0 && me == 0)
      error->warning(FLERR,
                     "{} timestep {} exceeds t_c/20 = {} (contact time t_c = {} for kn = {}, "
                     "{} = {}, mass {})",
                     style, dt, sd.tc / 20.0, sd.tc, kn, ename, e, mass);
  }

}    // namespace granvib_contact
}    // namespace LAMMPS_NS

#endif
