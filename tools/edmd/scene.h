// GRANVIB EDMD: scene description (TOML), defaults, validation.
#ifndef GRANVIB_EDMD_SCENE_H
#define GRANVIB_EDMD_SCENE_H

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "scene_schema.h"

namespace granvib::edmd {

// Error in a scene file or a --set override: the message names file, key and value.
struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The averaging window, in whole base periods: the energy flows are locked to the base phase, so
// a window or block that ends mid-period biases beta and aliases the block errors. `blocks`
// blocks of round(average nu / blocks) periods (at least one; fewer blocks when average nu <
// blocks), starting at the first block boundary (a multiple of the block length from t = 0) not
// before equilibrate. The soft engine's window is this one (python/granvib/scene.py:
// averaging_window() asks granvib-scene).
struct Window {
  double start = 0.0, end = 0.0, block = 0.0;
  long long blocks = 1, periods_per_block = 1, start_blocks = 0;
};

// The scene: every key of the hard engine's sections is a member of SceneKeys, generated at
// build time (tools/gen_scene_schema.py) from the scene schema python/granvib/scene_schema.toml,
// which gives each key's section, name, type, default, unit, bounds and help (doc/edmd.md lists
// them). Members: particles, radius, gravity ([system]); waveform, amplitude, frequency,
// base_restitution ([base]); restitution ([particle]); wall_restitution ([wall]); seed,
// temperature, equilibrate, average, sample_interval, blocks, checkpoint_interval, init_height
// ([run]); dr, dz, zmax, attribution ([bins]); tc, tc_clocks ([hard]).
struct Scene : SceneKeys {
  // [[species]] (empty: one kind of sphere, d = m = 1) and [[species_pair]] (the contact
  // parameters of particular pairs); validate() fills in the defaults (mass = diameter^3, a
  // pair's missing values from [particle])
  std::vector<SpeciesKeys> species;
  std::vector<SpeciesPairKeys> species_pairs;
  int n_species() const { return species.empty() ? 1 : int(species.size()); }
  double diameter_of(int k) const { return species.empty() ? 1.0 : species[size_t(k)].diameter; }
  double mass_of(int k) const { return species.empty() ? 1.0 : species[size_t(k)].mass; }
  double max_diameter() const;
  // spheres of more than one size or mass
  bool polydisperse() const;
  // the contact parameters of a pair of species a, b (a [[species_pair]] or [particle])
  struct Contact {
    double restitution, friction, tangential_restitution;
    bool rough() const { return friction > 0.0 && tangential_restitution > -1.0; }
  };
  Contact pair_contact(int a, int b) const;
  Contact wall_contact() const { return {wall_restitution, wall_friction, wall_tangential_restitution}; }
  Contact base_contact() const { return {base_restitution, base_friction, base_tangential_restitution}; }
  // any rough contact (pairs, wall or base): the particles carry spin
  bool rough() const;

  // [soft] (not used by the hard engine; kept verbatim for the dump), key -> TOML literal
  std::map<std::string, std::string> soft;

  std::string source = "<defaults>";    // file name, for messages

  Window window() const;

  // [system] geometry: a box periodic in x and y (no wall) instead of the cylinder
  bool periodic() const { return geometry == "periodic"; }
  // the extent the lateral profile bins cover: the radius, or the box along x
  double lateral() const { return periodic() ? box_x : radius; }

  // serialised resolved scene (TOML), read back by parse_scene
  std::string to_toml() const;
  // JSON object of the resolved scene
  std::string to_json() const;
};

// Parse a scene file (throws SceneError).
Scene load_scene(const std::string &path);
// Parse a scene from TOML text (name used in messages).
Scene parse_scene(const std::string &text, const std::string &name);
// Apply one override "section.key=value" (throws SceneError): the key against its schema
// bounds; the checks across keys in validate(), once all overrides are applied (so that their
// order does not matter).
void apply_override(Scene &s, const std::string &assignment);
// Check all values (throws SceneError naming the key and value): each key against its schema
// bounds, then the checks across keys (both engines: granvib-scene runs them for the soft one).
void validate(const Scene &s);
// What the hard engine can follow (throws SceneError with the numbers): the base speed within
// 1e4 sqrt(g d), flights that return within 100 runs, the base phase nu t within 1e11 periods,
// the cell grid over the flights' height within 2.5e8 cells (granvib-edmd, after validate).
void validate_run(const Scene &s);
// The schema as the parser compiled it, as JSON: {"keys": [{"section", "name", "type", "default",
// "unit", "help", "min", "min_open", "max", "max_open", "max_key", "choices", "field"}, ...]};
// defaults are read from a default-constructed Scene (granvib-scene --schema prints this).
std::string schema_json();
// The peak base speed: 4 A nu (sawtooth) or 2 pi A nu (sine).
double base_speed(const Scene &s);

}    // namespace granvib::edmd

#endif
