// GRANVIB EDMD: scene description (TOML), defaults, validation.
#ifndef GRANVIB_EDMD_SCENE_H
#define GRANVIB_EDMD_SCENE_H

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace granvib::edmd {

// Error in a scene file or a --set override: the message names file, key and value.
struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The averaging window, in whole base periods: the energy flows are locked to the base phase, so
// a window or block that ends mid-period biases beta and aliases the block errors. `blocks`
// blocks of round(average nu / blocks) periods (at least one; fewer blocks when average nu <
// blocks), starting at the first block boundary (a multiple of the block length from t = 0) not
// before equilibrate. The same rule is python/granvib/scene.py: averaging_window().
struct Window {
  double start = 0.0, end = 0.0, block = 0.0;
  long long blocks = 1, periods_per_block = 1, start_blocks = 0;
};

struct Scene {
  // [system]
  long long particles = 2100;    // N
  double radius = 14.5;          // cylinder radius R (d); centres touch the wall at R - 1/2
  double gravity = 1.0;          // g (in units of g)
  // [base]
  std::string waveform = "sawtooth";    // "sawtooth" | "sine"
  double amplitude = 0.348;             // A (d)
  double frequency = 1.13;              // nu (sqrt(g/d))
  double base_restitution = 0.88;       // c_b
  // [particle]
  double restitution = 0.91;    // c
  // [wall]
  double wall_restitution = 0.68;    // c_w
  // [run]
  long long seed = 1;
  double temperature = 1.0;            // initial Maxwell temperature m<v_a^2> (m g d)
  double equilibrate = 100.0;          // transient (sqrt(d/g))
  double average = 200.0;              // averaging window (sqrt(d/g))
  double sample_interval = 0.1;        // profile sampling period (sqrt(d/g))
  long long blocks = 10;               // blocks for statistical errors
  double checkpoint_interval = 600;    // wall-clock seconds between checkpoints, 0 = off
  double init_height = 0.0;            // top of the initial fill region (d), 0 = automatic
  // [bins]
  double dr = 0.5;      // radial bin width (d)
  double dz = 0.25;     // vertical bin height (d)
  double zmax = 30.0;   // top of the binned region (d), z measured from the mean base height
  std::string attribution = "contact";    // pair energy binned at the contact point, or
                                          // "particles": half at each centre (as LAMMPS)
  // [hard]
  double tc = 0.0;    // TC model time (sqrt(d/g)), 0 = off (collapse stops the run)
  std::string tc_clocks = "per-kind";    // or "shared" (one clock for all collision kinds)
  // [soft] (not used by the hard engine; kept verbatim for the dump), key -> TOML literal
  std::map<std::string, std::string> soft;

  std::string source = "<defaults>";    // file name, for messages

  Window window() const;

  // serialised resolved scene (TOML), read back by from_toml_string
  std::string to_toml() const;
  // JSON object of the resolved scene
  std::string to_json() const;
};

// Parse a scene file (throws SceneError).
Scene load_scene(const std::string &path);
// Parse a scene from TOML text (name used in messages).
Scene parse_scene(const std::string &text, const std::string &name);
// Apply one override "section.key=value" (throws SceneError).
void apply_override(Scene &s, const std::string &assignment);
// Check all values (throws SceneError naming the key and value).
void validate(const Scene &s);

}    // namespace granvib::edmd

#endif
