// GRANVIB EDMD: scene parsing and validation (toml11).
#include "scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <toml.hpp>

namespace granvib::edmd {
namespace {

enum class Kind { Int, Float, String };

struct KeyDef {
  const char *section;
  const char *key;
  Kind kind;
  long long Scene::*ival;
  double Scene::*dval;
  std::string Scene::*sval;
};

const std::vector<KeyDef> &keys()
{
  static const std::vector<KeyDef> k = {
      {"system", "particles", Kind::Int, &Scene::particles, nullptr, nullptr},
      {"system", "radius", Kind::Float, nullptr, &Scene::radius, nullptr},
      {"system", "gravity", Kind::Float, nullptr, &Scene::gravity, nullptr},
      {"base", "waveform", Kind::String, nullptr, nullptr, &Scene::waveform},
      {"base", "amplitude", Kind::Float, nullptr, &Scene::amplitude, nullptr},
      {"base", "frequency", Kind::Float, nullptr, &Scene::frequency, nullptr},
      {"base", "restitution", Kind::Float, nullptr, &Scene::base_restitution, nullptr},
      {"particle", "restitution", Kind::Float, nullptr, &Scene::restitution, nullptr},
      {"wall", "restitution", Kind::Float, nullptr, &Scene::wall_restitution, nullptr},
      {"run", "seed", Kind::Int, &Scene::seed, nullptr, nullptr},
      {"run", "temperature", Kind::Float, nullptr, &Scene::temperature, nullptr},
      {"run", "equilibrate", Kind::Float, nullptr, &Scene::equilibrate, nullptr},
      {"run", "average", Kind::Float, nullptr, &Scene::average, nullptr},
      {"run", "sample_interval", Kind::Float, nullptr, &Scene::sample_interval, nullptr},
      {"run", "blocks", Kind::Int, &Scene::blocks, nullptr, nullptr},
      {"run", "checkpoint_interval", Kind::Float, nullptr, &Scene::checkpoint_interval, nullptr},
      {"run", "init_height", Kind::Float, nullptr, &Scene::init_height, nullptr},
      {"bins", "dr", Kind::Float, nullptr, &Scene::dr, nullptr},
      {"bins", "dz", Kind::Float, nullptr, &Scene::dz, nullptr},
      {"bins", "zmax", Kind::Float, nullptr, &Scene::zmax, nullptr},
      {"bins", "attribution", Kind::String, nullptr, nullptr, &Scene::attribution},
      {"hard", "tc", Kind::Float, nullptr, &Scene::tc, nullptr},
      {"hard", "tc_clocks", Kind::String, nullptr, nullptr, &Scene::tc_clocks},
  };
  return k;
}

const char *const kSoftKeys[] = {"tc", "dt_fraction", "level"};

std::string fmt(double v)
{
  char b[64];
  std::snprintf(b, sizeof b, "%.15g", v);
  if (std::strtod(b, nullptr) != v) std::snprintf(b, sizeof b, "%.17g", v);
  std::string s(b);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string literal(const toml::value &v)
{
  std::ostringstream os;
  if (v.is_string()) {
    os << '"';
    for (const unsigned char ch : v.as_string().str) {
      switch (ch) {
      case '"': os << "\\\""; break;
      case '\\': os << "\\\\"; break;
      case '\b': os << "\\b"; break;
      case '\t': os << "\\t"; break;
      case '\n': os << "\\n"; break;
      case '\f': os << "\\f"; break;
      case '\r': os << "\\r"; break;
      default:
        if (ch < 0x20 || ch == 0x7f) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", unsigned(ch));
          os << b;
        } else {
          os << char(ch);
        }
      }
    }
    os << '"';
  } else if (v.is_integer()) {
    os << v.as_integer();
  } else if (v.is_floating()) {
    os << fmt(v.as_floating());
  } else if (v.is_boolean()) {
    os << (v.as_boolean() ? "true" : "false");
  } else {
    os << v;
  }
  return os.str();
}

std::string where(const std::string &file, const std::string &sec, const std::string &key)
{
  return file + ": [" + sec + "] " + key;
}

void set_value(Scene &s, const std::string &file, const std::string &sec, const std::string &key,
               const toml::value &v)
{
  if (sec == "soft") {
    for (const char *k : kSoftKeys)
      if (key == k) {
        if (!(v.is_integer() || v.is_floating() || v.is_string() || v.is_boolean()))
          throw SceneError(where(file, sec, key) + " = " + literal(v) + ": must be a scalar");
        s.soft[key] = literal(v);
        return;
      }
    throw SceneError(where(file, sec, key) + " = " + literal(v) +
                     ": unknown key (known in [soft]: tc, dt_fraction, level)");
  }
  for (const KeyDef &d : keys()) {
    if (sec != d.section || key != d.key) continue;
    switch (d.kind) {
    case Kind::Int:
      if (!v.is_integer())
        throw SceneError(where(file, sec, key) + " = " + literal(v) + ": must be an integer");
      s.*(d.ival) = v.as_integer();
      return;
    case Kind::Float:
      if (v.is_integer())
        s.*(d.dval) = static_cast<double>(v.as_integer());
      else if (v.is_floating())
        s.*(d.dval) = v.as_floating();
      else
        throw SceneError(where(file, sec, key) + " = " + literal(v) + ": must be a number");
      return;
    case Kind::String:
      if (!v.is_string())
        throw SceneError(where(file, sec, key) + " = " + literal(v) + ": must be a string");
      s.*(d.sval) = v.as_string().str;
      return;
    }
  }
  throw SceneError(where(file, sec, key) + " = " + literal(v) + ": unknown key");
}

void apply_table(Scene &s, const toml::value &root, const std::string &file)
{
  if (!root.is_table()) throw SceneError(file + ": not a TOML table");
  for (const auto &[sec, tab] : root.as_table()) {
    static const char *const sections[] = {"system", "base", "particle", "wall",
                                           "run",    "bins", "hard",     "soft"};
    bool known = false;
    for (const char *k : sections) known = known || sec == k;
    if (!known) throw SceneError(file + ": unknown section [" + sec + "]");
    if (!tab.is_table()) throw SceneError(file + ": [" + sec + "] must be a table");
    for (const auto &[key, v] : tab.as_table()) set_value(s, file, sec, key, v);
  }
}

[[noreturn]] void bad(const Scene &s, const char *sec, const char *key, double v, const char *why)
{
  throw SceneError(where(s.source, sec, key) + " = " + fmt(v) + ": " + why);
}

// Offset of the first byte where `t` is not valid UTF-8 (overlong forms, surrogates and code
// points above U+10FFFF included), or npos. TOML documents must be UTF-8, and toml11 3.7 reads
// out of bounds when it reports invalid UTF-8 inside a literal string (found by the fuzzer:
// fuzz/regressions/invalid_utf8_in_literal_string.toml), so the scene is checked before parsing.
size_t invalid_utf8(const std::string &t)
{
  const auto *u = reinterpret_cast<const unsigned char *>(t.data());
  const size_t n = t.size();
  for (size_t i = 0; i < n;) {
    const unsigned c = u[i];
    size_t len = 1;
    unsigned lo = 0x80, hi = 0xBF;    // allowed range of the second byte
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (i + len > n || u[i + 1] < lo || u[i + 1] > hi) return i;
    for (size_t k = 2; k < len; ++k)
      if (u[i + k] < 0x80 || u[i + k] > 0xBF) return i;
    i += len;
  }
  return std::string::npos;
}

}    // namespace

Scene parse_scene(const std::string &text, const std::string &name)
{
  Scene s;
  s.source = name;
  if (const size_t bad = invalid_utf8(text); bad != std::string::npos) {
    const auto line = 1 + std::count(text.begin(), text.begin() + long(bad), '\n');
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", unsigned((unsigned char) text[bad]));
    throw SceneError(name + ": TOML syntax error: line " + std::to_string(line) +
                     ": not valid UTF-8 (byte " + hex + " at offset " + std::to_string(bad) +
                     "); a scene file is UTF-8 TOML");
  }
  std::istringstream is(text);
  toml::value root;
  try {
    root = toml::parse(is, name);
  } catch (const std::exception &e) {
    throw SceneError(name + ": TOML syntax error: " + e.what());
  }
  apply_table(s, root, name);
  validate(s);
  return s;
}

Scene load_scene(const std::string &path)
{
  std::ifstream f(path, std::ios::binary);
  if (!f) throw SceneError(path + ": cannot open scene file");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_scene(ss.str(), path);
}

void apply_override(Scene &s, const std::string &a)
{
  const auto eq = a.find('=');
  const auto dot = a.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq)
    throw SceneError("--set " + a + ": expected section.key=value");
  const std::string sec = a.substr(0, dot), key = a.substr(dot + 1, eq - dot - 1);
  const std::string val = a.substr(eq + 1);
  toml::value v;
  try {
    std::istringstream is("v = " + val);
    v = toml::parse(is, "--set").as_table().at("v");
  } catch (const std::exception &) {
    v = toml::value(val);    // bare word, e.g. waveform=sine
  }
  const std::string file = "--set";
  static const char *const sections[] = {"system", "base", "particle", "wall",
                                         "run",    "bins", "hard",     "soft"};
  bool known = false;
  for (const char *k : sections) known = known || sec == k;
  if (!known) throw SceneError("--set " + a + ": unknown section [" + sec + "]");
  const std::string saved = s.source;
  set_value(s, file, sec, key, v);
  s.source = "--set " + a;
  validate(s);
  s.source = saved;
}

void validate(const Scene &s)
{
  auto unit = [&](const char *sec, const char *key, double v) {
    if (!(v >= 0.0 && v <= 1.0)) bad(s, sec, key, v, "restitution must be in [0, 1]");
  };
  if (s.particles < 1) bad(s, "system", "particles", double(s.particles), "must be >= 1");
  if (s.particles > 100000000)
    bad(s, "system", "particles", double(s.particles), "too many (> 1e8)");
  if (!(s.radius > 0.5) || !std::isfinite(s.radius))
    bad(s, "system", "radius", s.radius, "must be > 0.5 (a particle of diameter 1 must fit)");
  if (!(s.gravity > 0.0) || !std::isfinite(s.gravity))
    bad(s, "system", "gravity", s.gravity, "must be > 0");
  if (s.waveform != "sawtooth" && s.waveform != "sine")
    throw SceneError(where(s.source, "base", "waveform") + " = \"" + s.waveform +
                     "\": must be \"sawtooth\" or \"sine\"");
  {
    // the base predictor resolves base segments in time; beyond this speed (the paper's largest
    // is 15.7) round-off in the base phase exceeds the collision tolerance
    const double vb = (s.waveform == "sine" ? 2.0 * M_PI : 4.0) * s.amplitude * s.frequency;
    if (vb > 1e4 && std::isfinite(s.frequency) && std::isfinite(s.amplitude)) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "the base speed (4 or 2 pi) A nu = %.6g (with [base] amplitude = %.6g) must be "
                    "<= 1e4 sqrt(g d)", vb, s.amplitude);
      bad(s, "base", "frequency", s.frequency, why);
    }
  }
  if (s.attribution != "contact" && s.attribution != "particles")
    throw SceneError(where(s.source, "bins", "attribution") + " = \"" + s.attribution +
                     "\": must be \"contact\" or \"particles\"");
  if (s.tc_clocks != "per-kind" && s.tc_clocks != "shared")
    throw SceneError(where(s.source, "hard", "tc_clocks") + " = \"" + s.tc_clocks +
                     "\": must be \"per-kind\" or \"shared\"");
  if (!(s.amplitude >= 0.0) || !std::isfinite(s.amplitude))
    bad(s, "base", "amplitude", s.amplitude, "must be >= 0");
  if (!(s.frequency > 0.0) || !std::isfinite(s.frequency))
    bad(s, "base", "frequency", s.frequency, "must be > 0");
  unit("base", "restitution", s.base_restitution);
  unit("particle", "restitution", s.restitution);
  unit("wall", "restitution", s.wall_restitution);
  if (!(s.temperature >= 0.0) || !std::isfinite(s.temperature))
    bad(s, "run", "temperature", s.temperature, "must be >= 0");
  // initial speeds up to ~1e4 sqrt(g d), the base speed bound (the predictors resolve base
  // segments and cell crossings in time; 1e12 ended in an internal predict_base error)
  if (s.temperature > 1e8)
    bad(s, "run", "temperature", s.temperature, "must be <= 1e8 m g d");
  if (s.seed < 0) bad(s, "run", "seed", double(s.seed), "must be >= 0 (as granvib requires)");
  if (!(s.equilibrate >= 0.0) || !std::isfinite(s.equilibrate))
    bad(s, "run", "equilibrate", s.equilibrate, "must be a time >= 0");
  if (!(s.average > 0.0) || !std::isfinite(s.average))
    bad(s, "run", "average", s.average, "must be a time > 0");
  if (!(s.sample_interval > 0.0) || !std::isfinite(s.sample_interval))
    bad(s, "run", "sample_interval", s.sample_interval, "must be a time > 0");
  if (s.sample_interval > s.average)
    bad(s, "run", "sample_interval", s.sample_interval, "must not exceed [run] average");
  if (s.blocks < 1 || s.blocks > 100000) bad(s, "run", "blocks", double(s.blocks), "must be in [1, 1e5]");
  if (!(s.checkpoint_interval >= 0.0))
    bad(s, "run", "checkpoint_interval", s.checkpoint_interval, "must be >= 0 (seconds)");
  if (!(s.init_height >= 0.0) || !std::isfinite(s.init_height))
    bad(s, "run", "init_height", s.init_height, "must be >= 0 (0 = automatic)");
  if (s.init_height > 1e5)
    bad(s, "run", "init_height", s.init_height,
        "must be <= 1e5 (the cell grid keeps a layer of cells per particle diameter of height)");
  if (s.init_height > 0.0) {
    // random sequential placement jams near packing 0.38; allow up to 0.3 of the fill volume
    const double rw = s.radius - 0.5;
    const double h = s.init_height - (s.amplitude + 0.5);
    const double cap = h > 0 ? 1.8 * std::max(rw, 0.5) * std::max(rw, 0.5) * h : 0.0;    // 0.3 packing
    if (double(s.particles) > cap)
      bad(s, "system", "particles", double(s.particles),
          "cannot fit in the initial fill region ([run] init_height too small for N)");
  }
  if (!(s.dr > 0.0) || !std::isfinite(s.dr)) bad(s, "bins", "dr", s.dr, "must be > 0");
  if (!(s.dz > 0.0) || !std::isfinite(s.dz)) bad(s, "bins", "dz", s.dz, "must be > 0");
  if (!(s.zmax > 0.0) || !std::isfinite(s.zmax)) bad(s, "bins", "zmax", s.zmax, "must be > 0");
  if (s.zmax / s.dz * (s.radius / s.dr) > 5e7) bad(s, "bins", "dz", s.dz, "too many bins (> 5e7)");
  if (!(s.tc >= 0.0) || !std::isfinite(s.tc)) bad(s, "hard", "tc", s.tc, "must be a time >= 0");
}

Window Scene::window() const
{
  Window w;
  const double n = average * frequency;    // periods asked for
  w.blocks = std::min(blocks, std::max(1LL, std::llround(n)));
  w.periods_per_block = std::max(1LL, std::llround(n / double(w.blocks)));
  w.block = double(w.periods_per_block) / frequency;
  w.start_blocks = (long long) std::ceil(equilibrate / w.block - 1e-9);
  w.start = double(w.start_blocks) * w.block;
  w.end = double(w.start_blocks + w.blocks) * w.block;
  return w;
}

std::string Scene::to_toml() const
{
  std::ostringstream o;
  o << "[system]\nparticles = " << particles << "\nradius = " << fmt(radius)
    << "\ngravity = " << fmt(gravity) << "\n\n[base]\nwaveform = \"" << waveform
    << "\"\namplitude = " << fmt(amplitude) << "\nfrequency = " << fmt(frequency)
    << "\nrestitution = " << fmt(base_restitution) << "\n\n[particle]\nrestitution = "
    << fmt(restitution) << "\n\n[wall]\nrestitution = " << fmt(wall_restitution)
    << "\n\n[run]\nseed = " << seed << "\ntemperature = " << fmt(temperature)
    << "\nequilibrate = " << fmt(equilibrate) << "\naverage = " << fmt(average)
    << "\nsample_interval = " << fmt(sample_interval) << "\nblocks = " << blocks
    << "\ncheckpoint_interval = " << fmt(checkpoint_interval)
    << "\ninit_height = " << fmt(init_height) << "\n\n[bins]\ndr = " << fmt(dr)
    << "\ndz = " << fmt(dz) << "\nzmax = " << fmt(zmax) << "\nattribution = \"" << attribution
    << "\"\n\n[hard]\ntc = " << fmt(tc) << "\ntc_clocks = \"" << tc_clocks << "\"\n";
  if (!soft.empty()) {
    o << "\n[soft]\n";
    for (const auto &[k, v] : soft) o << k << " = " << v << "\n";
  }
  return o.str();
}

std::string Scene::to_json() const
{
  auto js = [](const std::string &v) -> std::string {
    // TOML literal -> JSON literal: escaped strings, integers, booleans and finite floats are
    // valid JSON as they are; inf and nan are not
    if (v.find("inf") != std::string::npos && v[0] != '"') return "null";
    if (v.find("nan") != std::string::npos && v[0] != '"') return "null";
    return v;
  };
  std::ostringstream o;
  o << "{\"system\": {\"particles\": " << particles << ", \"radius\": " << fmt(radius)
    << ", \"gravity\": " << fmt(gravity) << "}, \"base\": {\"waveform\": \"" << waveform
    << "\", \"amplitude\": " << fmt(amplitude) << ", \"frequency\": " << fmt(frequency)
    << ", \"restitution\": " << fmt(base_restitution) << "}, \"particle\": {\"restitution\": "
    << fmt(restitution) << "}, \"wall\": {\"restitution\": " << fmt(wall_restitution)
    << "}, \"run\": {\"seed\": " << seed << ", \"temperature\": " << fmt(temperature)
    << ", \"equilibrate\": " << fmt(equilibrate) << ", \"average\": " << fmt(average)
    << ", \"sample_interval\": " << fmt(sample_interval) << ", \"blocks\": " << blocks
    << ", \"checkpoint_interval\": " << fmt(checkpoint_interval)
    << ", \"init_height\": " << fmt(init_height) << "}, \"bins\": {\"dr\": " << fmt(dr)
    << ", \"dz\": " << fmt(dz) << ", \"zmax\": " << fmt(zmax) << ", \"attribution\": \""
    << attribution << "\"}, \"hard\": {\"tc\": "
    << fmt(tc) << ", \"tc_clocks\": \"" << tc_clocks << "\"}, \"soft\": {";
  bool first = true;
  for (const auto &[k, v] : soft) {
    o << (first ? "" : ", ") << "\"" << k << "\": " << js(v);
    first = false;
  }
  o << "}}";
  return o.str();
}

}    // namespace granvib::edmd
