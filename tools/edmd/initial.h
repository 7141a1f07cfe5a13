// GRANVIB EDMD: the initial state of a scene, the one generator both engines start from: the
// particles placed at random without overlap in a column above the base's highest position
// (in the cylinder, or in the periodic box), with Maxwell velocities of the scene's temperature,
// all from the scene's seed; numbered in cell order, as the engine numbers them. The soft engine
// reads the same state from the LAMMPS data file that `granvib-edmd SCENE --initial-data FILE`
// writes (lammps_data).
#ifndef GRANVIB_EDMD_INITIAL_H
#define GRANVIB_EDMD_INITIAL_H

#include "records.h"
#include "scene.h"

#include <string>
#include <vector>

namespace granvib::edmd {

// The column: centres uniform in z from A + 1/2 (+1e-9) to [run] init_height (0: high enough
// for a packing fraction of 0.2 over the cross-section, plus 1), and uniform over the disc
// r <= R - 1/2 (the periodic box: over the box); tried up to 10^6 times each against the
// placed ones (SceneError when a particle does not fit). Then v_a ~ N(0, temperature) per
// particle in placement order; t = 0, counters and flags 0. Returned in the engine's numbering
// (cell order: rows along x, then y, then z).
// With [[species]]: the species are placed in the order of decreasing diameter (the larger
// first: a random sequential placement jams later), each centre at least r_i + r_j from the
// others, r_i from the base's top and R - r_i from the axis; *extra (if given) receives each
// particle's species and radius (spin 0), in the returned order. Without [[species]] the same
// bits as ever.
std::vector<Particle> initial_state(const Scene &s, std::vector<Extra> *extra = nullptr);

// The state as a LAMMPS data file (atom_style sphere), ids 1..N in the order of p: a comment
// line, the counts, the box (x and y: the cylinder's bounding square [-R, R]^2 or the periodic
// box; z: from A + 1 below the mean base height to 1 above the highest centre), `Atoms # sphere`
// rows `id type diameter density x y z` (type: the species' number from 1, its diameter, and
// the density that gives its mass (6/pi for d = m = 1); z from the mean base height) and
// `Velocities` rows `id vx vy vz wx wy wz` (the spins from extra, 0 without); numbers as %.17g,
// so that a
// reader's strtod gives back the same doubles. The comment line names what the state is (what)
// and its time t as `t = %.17g` (the soft engine's --start-from reads it: the base's phase).
std::string lammps_data(const Scene &s, const std::vector<Particle> &p, double t = 0.0,
                        const std::string &what = "initial state (granvib-edmd --initial-data)",
                        const std::vector<Extra> *extra = nullptr);

// The inverse of lammps_data (granvib-edmd SCENE --from-data FILE): the state of a LAMMPS data
// file of atom_style sphere with an `Atoms # sphere` section (`id type diameter density x y z`,
// z from the mean base height) and a `Velocities` section (`id vx vy vz [wx wy wz]`), in id
// order; any other sections are skipped. Atom type k is the scene's k-th [[species]] (without
// [[species]]: type 1, d = m = 1): its diameter and its mass (density pi d^3 / 6) must be the
// species' (relative 1e-9), and the atoms of each type the species' count. Every atom needs a
// velocity row (its spin wx wy wz from the row's last three columns, 0 without) and must lie
// where the scene's engine starts it: inside the wall (r <= R - r_i + 1e-9; the periodic box:
// in it, x and y are wrapped), above the base at t = 0 (z >= z_b(0) + r_i - 1e-9; z_b(0) = 0 at
// [base] phase 0: the base at its mean height moving up) and without overlaps (centre
// distances >= r_i + r_j - 1e-9); the atom count must be the scene's [system] particles. Each
// departure is a SceneError naming the file, the atom id and the numbers (a mismatched type:
// the atom, its type, its value and the species'). *extra (if given) receives each particle's
// species, radius and spin, in id order.
std::vector<Particle> read_lammps_data(const Scene &s, const std::string &path,
                                       std::vector<Extra> *extra = nullptr);

}    // namespace granvib::edmd

#endif
