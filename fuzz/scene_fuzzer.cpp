// libFuzzer target for the hard engine's scene parser (tools/edmd/scene.cpp).
// Build and run: tools/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined, build-fuzz/).
//
// What counts as a failure (besides the sanitizers' crashes, leaks, hangs and OOMs):
//  - any exception other than SceneError escaping parse_scene / apply_override / validate:
//    every bad input must be reported as a SceneError naming the file, key and value;
//  - a SceneError with an empty message;
//  - a scene that parses but whose serialised form (Scene::to_toml, what checkpoints and
//    DIR/scene.toml store) does not parse back to the same scene.
// Input: the bytes are a scene file; when the first line starts with "--set " the rest of that
// line is also applied as an override to the scene of the remaining lines.
#include "scene.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

using granvib::edmd::Scene;
using granvib::edmd::SceneError;

namespace {
[[noreturn]] void fail(const char *what, const std::string &detail)
{
  std::fprintf(stderr, "scene_fuzzer: %s\n%s\n", what, detail.c_str());
  std::abort();
}

void check_roundtrip(const Scene &s)
{
  const std::string t = s.to_toml();
  try {
    const Scene u = granvib::edmd::parse_scene(t, "roundtrip.toml");
    if (u.to_toml() != t) fail("to_toml round trip changes the scene", t + "\n---\n" + u.to_toml());
  } catch (const SceneError &e) {
    fail("to_toml output does not parse back", std::string(e.what()) + "\n---\n" + t);
  }
}
}    // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  if (size > 4096) return -1;    // scenes are small; longer inputs only slow the search
  std::string text(reinterpret_cast<const char *>(data), size);
  std::string override_;
  if (text.rfind("--set ", 0) == 0) {
    const auto nl = text.find('\n');
    override_ = text.substr(6, nl == std::string::npos ? std::string::npos : nl - 6);
    text = nl == std::string::npos ? std::string() : text.substr(nl + 1);
  }
  try {
    Scene s = granvib::edmd::parse_scene(text, "fuzz.toml");
    check_roundtrip(s);
    if (!override_.empty()) {
      granvib::edmd::apply_override(s, override_);
      granvib::edmd::validate(s);    // (the checks across keys, once the overrides are in)
      check_roundtrip(s);
    }
  } catch (const SceneError &e) {
    if (!*e.what()) fail("SceneError with an empty message", text);
  } catch (const std::exception &e) {
    fail("exception other than SceneError escaped the parser", e.what());
  }
  return 0;
}
