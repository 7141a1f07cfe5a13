// Scene parser: defaults, overrides, and errors that name the file, key and value.
#include "scene.h"

#include <fstream>
#include <sstream>
#include <unistd.h>
#include <gtest/gtest.h>

using namespace granvib::edmd;

namespace {
std::string error_of(const std::string &text, const std::string &name = "bad.toml")
{
  try {
    parse_scene(text, name);
  } catch (const SceneError &e) {
    return e.what();
  }
  return "";
}
void expect_error(const std::string &text, std::initializer_list<const char *> parts)
{
  const std::string m = error_of(text);
  ASSERT_FALSE(m.empty()) << "no error for:\n" << text;
  EXPECT_NE(m.find("bad.toml"), std::string::npos) << m;
  for (const char *p : parts) EXPECT_NE(m.find(p), std::string::npos) << m << "  [missing " << p << "]";
}
}    // namespace

TEST(Scene, DefaultsAreTheHeadlineSystem)
{
  const Scene s = parse_scene("", "empty.toml");
  EXPECT_EQ(s.particles, 2100);
  EXPECT_EQ(s.radius, 14.5);
  EXPECT_EQ(s.amplitude, 0.348);
  EXPECT_EQ(s.frequency, 1.13);
  EXPECT_EQ(s.restitution, 0.91);
  EXPECT_EQ(s.wall_restitution, 0.68);
  EXPECT_EQ(s.base_restitution, 0.88);
  EXPECT_EQ(s.waveform, "sawtooth");
  EXPECT_EQ(s.tc, 0.0);
  EXPECT_EQ(s.tc_clocks, "pairs");
}

TEST(Scene, ParsesAllSectionsAndRoundTrips)
{
  const Scene s = parse_scene(R"([system]
particles = 300
radius = 6
[base]
waveform = "sine"
amplitude = 0.2
[particle]
restitution = 0.8
[wall]
restitution = 1
[run]
seed = 42
average = 10.5
[bins]
dz = 0.5
[hard]
tc = 1e-5
tc_clocks = "shared"
[soft]
tc = 0.002
dt_fraction = 0.05
level = 2
)",
                              "ok.toml");
  EXPECT_EQ(s.particles, 300);
  EXPECT_EQ(s.radius, 6.0);
  EXPECT_EQ(s.waveform, "sine");
  EXPECT_EQ(s.wall_restitution, 1.0);
  EXPECT_EQ(s.seed, 42);
  EXPECT_EQ(s.tc, 1e-5);
  EXPECT_EQ(s.tc_clocks, "shared");
  EXPECT_EQ(s.soft.at("dt_fraction"), "0.05");
  EXPECT_NE(s.to_json().find("\"level\": 2"), std::string::npos);
  const Scene t = parse_scene(s.to_toml(), "roundtrip");
  EXPECT_EQ(t.to_toml(), s.to_toml());
}

TEST(Scene, ErrorsNameKeyAndValue)
{
  expect_error("[system]\nparticle = 5\n", {"[system] particle", "unknown key"});
  expect_error("[system]\nparticles = \"many\"\n", {"[system] particles", "many", "integer"});
  expect_error("[system]\nparticles = 2100.0\n", {"[system] particles", "integer"});
  expect_error("[particle]\nrestitution = 1.5\n", {"[particle] restitution", "1.5", "[0, 1]"});
  expect_error("[wall]\nrestitution = -0.1\n", {"[wall] restitution", "-0.1"});
  expect_error("[base]\nrestitution = 2\n", {"[base] restitution", "2"});
  expect_error("[run]\naverage = -1\n", {"[run] average", "-1"});
  expect_error("[run]\nseed = -1\n", {"[run] seed", "-1", ">= 0"});
  expect_error("[run]\ntemperature = 1e12\n", {"[run] temperature", "1000000000000", "1e8"});
  expect_error("[run]\nequilibrate = -5\n", {"[run] equilibrate", "-5"});
  expect_error("[run]\nsample_interval = 0\n", {"[run] sample_interval"});
  expect_error("[system]\nradius = 0.3\n", {"[system] radius", "0.3"});
  expect_error("[system]\nparticles = 0\n", {"[system] particles", "0"});
  expect_error("[system]\nparticles = 5000\nradius = 3\n[run]\ninit_height = 2\n",
               {"[system] particles", "5000", "fit"});
  expect_error("[base]\nwaveform = \"square\"\n", {"[base] waveform", "square"});
  expect_error("[base]\nfrequency = 0\n", {"[base] frequency"});
  expect_error("[hard]\ntc = -1\n", {"[hard] tc", "-1"});
  expect_error("[hard]\ntc_clocks = \"one\"\n", {"[hard] tc_clocks", "one", "pairs"});
  expect_error("[soft]\nfoo = 1\n", {"[soft] foo", "unknown key"});
  expect_error("[nonsense]\nx = 1\n", {"[nonsense]", "unknown section"});
  expect_error("[system\nparticles = 1\n", {"syntax"});
  expect_error("[bins]\ndr = \"wide\"\n", {"[bins] dr", "wide", "number"});
}

TEST(Scene, OverridesUseTheSameValidation)
{
  Scene s = parse_scene("", "x.toml");
  apply_override(s, "base.waveform=sine");
  EXPECT_EQ(s.waveform, "sine");
  apply_override(s, "system.particles=700");
  EXPECT_EQ(s.particles, 700);
  apply_override(s, "base.frequency=11.3");
  EXPECT_EQ(s.frequency, 11.3);
  apply_override(s, "soft.level=\"fast\"");
  EXPECT_EQ(s.soft.at("level"), "\"fast\"");
  auto err = [&](const std::string &a) {
    Scene c = s;
    try {
      apply_override(c, a);
    } catch (const SceneError &e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err("wall.restitution=2").find("[wall] restitution"), std::string::npos);
  EXPECT_NE(err("wall.restitution=2").find("--set"), std::string::npos);
  EXPECT_NE(err("run.seed=abc").find("[run] seed"), std::string::npos);
  EXPECT_NE(err("run.bogus=1").find("[run] bogus"), std::string::npos);
  EXPECT_NE(err("nodot=1").find("section.key=value"), std::string::npos);
  EXPECT_NE(err("system.radius=0.2").find("[system] radius"), std::string::npos);
}

// toml11 3.7 reads out of bounds reporting invalid UTF-8 in a literal string (fuzzer find):
// the scene is checked first, with a message naming the file, line and byte
TEST(Scene, InvalidUtf8IsASceneErrorBeforeTomlParses)
{
  const std::string bad = "[system]\nparticles = 100\n'\xdb' = 1\n";
  try {
    parse_scene(bad, "bad.toml");
    FAIL() << "no error";
  } catch (const SceneError &e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.toml: TOML syntax error: line 3: not valid UTF-8 (byte 0xdb"),
              std::string::npos)
        << m;
  }
  // valid multi-byte UTF-8 (a comment with a Greek beta and an emoji) still parses
  EXPECT_NO_THROW(
      parse_scene("# \xce\xb2 \xf0\x9f\x99\x82\n[system]\nparticles = 100\n", "ok.toml"));
  // overlong, surrogate and > U+10FFFF forms are rejected
  for (const char *s : {"# \xc0\xaf\n", "# \xed\xa0\x80\n", "# \xf4\x90\x80\x80\n", "# \xe2\x82\n"})
    EXPECT_THROW(parse_scene(s, "x.toml"), SceneError) << s;
}

TEST(Scene, SoftStringsAreEscapedInTheDump)
{
  const Scene s = parse_scene("[soft]\nlevel = \"a\\\"b\\\\c\\td\"\ntc = inf\n", "q.toml");
  EXPECT_EQ(s.soft.at("level"), "\"a\\\"b\\\\c\\td\"");
  const Scene t = parse_scene(s.to_toml(), "roundtrip");    // must parse back
  EXPECT_EQ(t.soft.at("level"), s.soft.at("level"));
  EXPECT_NE(s.to_json().find("\"tc\": null"), std::string::npos);    // JSON has no inf
}

// The checks across keys wait for the complete scene: overrides apply in any order (a scene in
// the units of g = 1e-8 is reached through scenes that would be refused on the way)
TEST(Scene, ChecksAcrossKeysAfterAllOverrides)
{
  Scene s = parse_scene("", "x.toml");
  for (const char *a : {"system.gravity=1e-8", "run.sample_interval=1000", "run.average=2e5",
                        "run.equilibrate=5e4", "base.frequency=1.13e-4", "run.temperature=1e-8"})
    apply_override(s, a);
  EXPECT_NO_THROW(validate(s));
  EXPECT_NO_THROW(validate_run(s));
  s.sample_interval = 3e5;
  EXPECT_THROW(validate(s), SceneError);
}

// Runs the engine cannot follow meaningfully are refused with their numbers
TEST(Scene, RefusesRunsItCannotFollow)
{
  const auto why = [](const std::string &sets) {
    Scene s = parse_scene("[run]\nequilibrate = 5.0\naverage = 20.0\n", "x.toml");
    std::istringstream is(sets);
    std::string a;
    while (is >> a) apply_override(s, a);
    try {
      validate(s);
      validate_run(s);
    } catch (const SceneError &e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(why("system.gravity=1e-2"), "");
  // flights 100 times longer than the run: 2 v_b / g = 3.1e5 against 25
  EXPECT_NE(why("system.gravity=1e-5").find("comes back after 2 v / g = 314592, more than 100 "
                                            "times the whole run"),
            std::string::npos)
      << why("system.gravity=1e-5");
  // the thermal speed counts too (a still base)
  EXPECT_NE(why("base.amplitude=0 run.temperature=1 system.gravity=1e-5").find("v = 1 "),
            std::string::npos);
  // the base speed in the scene's units
  EXPECT_NE(why("system.gravity=1e-8").find("must be <= 1e4 sqrt(g d) = 1"), std::string::npos);
  EXPECT_NE(why("run.average=1e11").find("1.13e+11 base periods"), std::string::npos);
  // (machines with less than 60 GB: N = 1e8 needs about 60 GB)
  if (double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE)) < 6e10) {
    EXPECT_NE(why("system.particles=100000000 system.radius=3000").find("GB (600 bytes per"),
              std::string::npos);
  }
  EXPECT_NE(why("base.frequency=718 run.average=2e4").find("cells (more than 2.5e8"),
            std::string::npos)
      << why("base.frequency=718 run.average=2e4");
}
