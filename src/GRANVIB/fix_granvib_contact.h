/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: the common part of fix granvib/base and fix granvib/wall
   (not a style of its own). One wall geometry touching the atoms of the
   group with a linear spring-dashpot of exact restitution: the per-contact
   list and forces (post_force -> end_of_step), the work tally with
   full-step velocities (granvib_tally.h), its restart (with the parameters,
   checked against those of the fix restored from it), the global vector
   reduced once per step, and the checks every such wall makes in init()
   and setup().
   With keyword tangential, a linear tangential spring-dashpot with history
   and a Coulomb cap (the rule of LAMMPS' granular tangential linear_history):
   the elastic tangential displacement of each atom in contact is a per-atom
   array that migrates with the atoms and is written to restart files; its
   power is split into the z, x-y and spin channels.
   A geometry supplies contact_forces() and local_power().
------------------------------------------------------------------------- */

#ifndef LMP_FIX_GRANVIB_CONTACT_H
#define LMP_FIX_GRANVIB_CONTACT_H

#include "fix.h"
#include "granvib_tally.h"

#include <string>

namespace LAMMPS_NS {

class FixGranvibContact : public Fix {
 public:
  FixGranvibContact(class LAMMPS *, int, char **);
  ~FixGranvibContact() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void end_of_step() override;
  void post_run() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  double memory_usage() override;

  // the per-atom tangential history (keyword tangential)
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;

  // for fix granvib/ledger: this rank's tallies
  double energy_local() const { return tally.value(); }    // cumulative work on my atoms
  double power_local() const { return power_now; }         // sum f . v at the last step
  double elastic_local() const { return elastic_now; }     // sum kn delta^2 / 2 now
  // the power at the last step by channel: z (par), x-y (perp), spin (tau . omega)
  const double *power_channels() const { return power_dir; }
  // this rank's cumulative work in the two channels other than the geometry's own normal one
  // (base: perp, rot; wall: par, rot); both 0 without keyword tangential
  double channel_energy_local(int k) const { return tally_ch[k].value(); }
  int tangential() const { return tang; }

 protected:
  std::string name;     // "Fix granvib/base", the start of every message
  const char *ename;    // the restitution's name in messages ("c_b")
  double kn, restitution;
  double gamma1;    // damping coefficient of a unit mass (gamma = gamma1 / sqrt(m)), force units
  double ftm2v;     // force->ftm2v: the spring acts as kn ftm2v in every unit style
  int restored;         // the state came from a restart file
  int pair_ld_saved;    // limit_damping of the gran/hooke pair when that file was written
  int ncomp;        // force components stored per contact

  int nmax, ncontact;
  int *clist;         // local indices of atoms in contact (post_force -> end_of_step)
  double **cforce;    // their force (ncomp components)
  double power_now, elastic_now;
  granvib_tally::Trapezoid tally;

  // keyword tangential: F_t = -kt xi - m gamma_t v_tr / ftm2v, |F_t| <= mu |F_n|
  int tang;
  double kt, gammat, mu;
  double **xi;              // per atom: elastic tangential displacement (0 out of contact)
  int native;               // the channel of the normal force: 0 (base, z) or 1 (wall, x-y)
  double power_dir[3];      // power by channel at the last step (z, x-y, spin)
  granvib_tally::Trapezoid tally_ch[2];    // the two other channels, in the order z, x-y, spin

  bigint reduced_step;
  double vector_all[6];

  // after the arguments: restitution e, spring kn (gamma1 from them)
  void set_contact(double e, double kn_);
  // atom_style sphere (radius and rmass), with the style's message
  void check_sphere();
  // keyword tangential kt gamma_t mu at arg[iarg] (returns the next index); its checks
  int parse_tangential(int iarg, int narg, char **arg);
  // after the arguments: the per-atom history and its callbacks (keyword tangential)
  void setup_history();
  // init(): omega and torque, and an integrator that updates the spin
  void check_tangential();
  // the tangential force on atom i in contact: n the unit normal from the surface into the
  // particle, vs the surface's velocity, fn the normal force; updates xi[i] (except at setup)
  // and adds force and torque to the atom; writes F (3) and the torque (3) to out and returns
  // the spring's elastic energy kt |xi|^2 / 2
  double tangential_force(int i, const double *n, const double *vs, double fn, double *out);
  // the power of the contacts' forces and torques (cforce: 6 components) by channel
  void channel_power(double *p) const;
  // power_now and power_dir at full-step velocities
  void measure_power();
  // the k-th channel (0, 1) besides the native one, in the order z, x-y, spin
  int other_channel(int k) const { return k == 1 ? 2 : (native == 0 ? 1 : 0); }
  // clist and cforce for atom->nmax atoms
  void grow_contacts();
  // an out-of-range index of the global vector (extract_fix) is an error
  void check_index(int n) const;
  // the limit_damping flag of a gran/hooke-family pair style, -1 for other pair styles
  int pair_limit_damping() const;
  // the overlap a contact of a particle of mass m can reach at approach speed vmax, plus
  // 2% of its radius r, plus the overlap under the weight of the whole group (resting
  // contacts): larger overlaps at setup are input errors
  double overlap_allowed(double r, double m, double vmax) const;
  double static_overlap;
  void set_static_overlap();
  // init(): every atom of a time integrator's group is in this fix's group
  void check_integrated_in_group();
  // a restored value that differs from the one given now is an error
  void check_restored(const char *what, double now, double saved) const;

  // the geometry
  virtual void contact_forces() = 0;         // adds to f; sets clist, cforce, ncontact, elastic_now
  virtual double local_power() const = 0;    // sum over contacts of cforce . v (no tangential)
  virtual void init_geometry() {}            // init(): checks before the atom radius check
  virtual void init_sizes() {}               // init(): checks before the timestep check
  virtual void check_atoms() {}              // setup(): every atom on the right side
  // the global vector from the sums over ranks of (work, contacts, the two channel works)
  virtual void vector_values(const double *sum, double *out);
  // restart: values stored before the work (returns how many); the parameters too, which
  // unpack checks against the fix's own (check_restored)
  virtual int pack_restart_head(double *) { return 0; }
  virtual int unpack_restart_head(const double *) { return 0; }
};

}    // namespace LAMMPS_NS

#endif
