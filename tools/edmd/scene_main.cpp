// granvib-scene: the scene schema and what the engines derive from a scene, as JSON, from the
// hard engine's own parser (the granvib command asks it for the averaging window).
//
//   granvib-scene --schema
//       every scene key as the parser compiled it (section, name, type, default, unit, bounds,
//       help), from python/granvib/scene_schema.toml
//   granvib-scene SCENE.toml|- [--set section.key=value ...]
//       {"scene": the resolved scene, "window": the averaging window (Scene::window),
//        "base_speed": peak |v_b|, "soft_contact": the linear spring-dashpot of each contact kind
//        at the contact time [soft] tc (granvib::SpringDashpot::from_e_tc, and the damping and
//        contact time from_e_kn gives back for that kn)}
// Exit status: 0, or 2 with the message on stderr for a scene or usage error.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "granvib_physics.h"
#include "scene.h"

using namespace granvib::edmd;

namespace {
std::string num(double v)
{
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string contact(double e, double tc, double meff)
{
  if (!(e > 0.0 && e <= 1.0) || !(tc > 0.0) || !std::isfinite(tc)) return "null";
  const auto sd = granvib::SpringDashpot::from_e_tc(e, tc, meff);
  // and back, as the LAMMPS fixes derive their damping from (e, kn, m)
  const auto back = granvib::SpringDashpot::from_e_kn(e, sd.kn, meff);
  return "{\"restitution\": " + num(e) + ", \"meff\": " + num(meff) + ", \"kn\": " + num(sd.kn) +
         ", \"gamma_n\": " + num(sd.gamma_n) + ", \"gamma_n_from_kn\": " + num(back.gamma_n) +
         ", \"tc_from_kn\": " + num(back.tc) + "}";
}

int usage(const char *why)
{
  std::cerr << "granvib-scene: " << why
            << "\nusage: granvib-scene --schema\n"
               "       granvib-scene SCENE.toml|- [--set section.key=value ...]\n";
  return 2;
}
}    // namespace

int main(int argc, char **argv)
{
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 1 && args[0] == "--schema") {
    std::cout << schema_json();
    return 0;
  }
  if (args.empty()) return usage("no scene");
  try {
    Scene s;
    if (args[0] == "-") {
      const std::string text((std::istreambuf_iterator<char>(std::cin)),
                             std::istreambuf_iterator<char>());
      s = parse_scene(text, "<stdin>");
    } else {
      s = load_scene(args[0]);
    }
    for (size_t i = 1; i < args.size(); ++i) {
      if (args[i] != "--set") return usage(("unknown argument " + args[i]).c_str());
      if (++i == args.size()) return usage("--set needs a value");
      apply_override(s, args[i]);
    }
    validate(s);
    const Window w = s.window();
    double tc = 0.01;    // [soft] tc's schema default
    for (const KeyInfo &k : scene_keys())
      if (std::string(k.section) == "soft" && std::string(k.name) == "tc")
        tc = std::strtod(k.default_toml, nullptr);
    if (const auto it = s.soft.find("tc"); it != s.soft.end()) {
      char *end = nullptr;
      const double v = std::strtod(it->second.c_str(), &end);
      tc = (end && *end == '\0') ? v : NAN;
    }
    std::ostringstream o;
    o << "{\"scene\": " << s.to_json() << ",\n \"window\": {\"start\": " << num(w.start)
      << ", \"end\": " << num(w.end) << ", \"block\": " << num(w.block)
      << ", \"blocks\": " << w.blocks << ", \"periods_per_block\": " << w.periods_per_block
      << ", \"start_blocks\": " << w.start_blocks << ", \"period\": " << num(1.0 / s.frequency)
      << "},\n \"base_speed\": " << num(base_speed(s)) << ",\n \"soft_contact\": {\"tc\": "
      << num(tc) << ", \"pair\": " << contact(s.restitution, tc, 0.5)
      << ", \"wall\": " << contact(s.wall_restitution, tc, 1.0)
      << ", \"base\": " << contact(s.base_restitution, tc, 1.0) << "}}\n";
    std::cout << o.str();
  } catch (const SceneError &e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
