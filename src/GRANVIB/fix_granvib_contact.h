/* -*- c++ -*- ----------------------------------------------------------
   GRANVIB package: the common part of fix granvib/base and fix granvib/wall
   (not a style of its own). One wall geometry touching the atoms of the
   group with a linear spring-dashpot of exact restitution: the per-contact
   list and forces (post_force -> end_of_step), the work tally with
   full-step velocities (granvib_tally.h), its restart (with the parameters,
   checked against those of the fix restored from it), the global vector
   reduced once per step, and the checks every such wall makes in init()
   and setup().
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

  // for fix granvib/ledger: this rank's tallies
  double energy_local() const { return tally.value(); }    // cumulative work on my atoms
  double power_local() const { return power_now; }         // sum f . v at the last step
  double elastic_local() const { return elastic_now; }     // sum kn delta^2 / 2 now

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

  bigint reduced_step;
  double vector_all[4];

  // after the arguments: restitution e, spring kn (gamma1 from them)
  void set_contact(double e, double kn_);
  // atom_style sphere (radius and rmass), with the style's message
  void check_sphere();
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
  virtual double local_power() const = 0;    // sum over contacts of cforce . v
  virtual void init_geometry() {}            // init(): checks before the atom radius check
  virtual void init_sizes() {}               // init(): checks before the timestep check
  virtual void check_atoms() {}              // setup(): every atom on the right side
  // the global vector from the sums over ranks of (work, contacts)
  virtual void vector_values(const double *sum, double *out);
  // restart: values stored before the work (returns how many); the parameters too, which
  // unpack checks against the fix's own (check_restored)
  virtual int pack_restart_head(double *) { return 0; }
  virtual int unpack_restart_head(const double *) { return 0; }
};

}    // namespace LAMMPS_NS

#endif
