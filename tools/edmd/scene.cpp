// GRANVIB EDMD: scene parsing and validation (toml11); the keys, their defaults and bounds are
// scene_schema.h, generated from python/granvib/scene_schema.toml.
#include "scene.h"

#include "base.h"
#include "granvib_physics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <toml.hpp>

namespace granvib::edmd {
namespace {

// the sections, in schema order
const std::vector<std::string> &sections()
{
  static const std::vector<std::string> v = [] {
    std::vector<std::string> out;
    for (const KeyInfo &k : scene_keys())
      if (std::find(out.begin(), out.end(), k.section) == out.end()) out.push_back(k.section);
    return out;
  }();
  return v;
}

bool known_section(const std::string &sec)
{
  const auto &v = sections();
  return std::find(v.begin(), v.end(), sec) != v.end();
}

const KeyInfo *find_key(const std::string &sec, const std::string &key)
{
  for (const KeyInfo &k : scene_keys())
    if (sec == k.section && key == k.name) return &k;
  return nullptr;
}

std::string known_keys(const std::string &sec)
{
  std::string out;
  for (const KeyInfo &k : scene_keys())
    if (sec == k.section) out += (out.empty() ? "" : ", ") + std::string(k.name);
  return out;
}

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
  const KeyInfo *d = find_key(sec, key);
  if (!d) {
    if (sec == "soft")
      throw SceneError(where(file, sec, key) + " = " + literal(v) +
                       ": unknown key (known in [soft]: " + known_keys(sec) + ")");
    throw SceneError(where(file, sec, key) + " = " + literal(v) + ": unknown key");
  }
  if (!d->ival && !d->dval && !d->sval) {    // [soft]: any scalar, kept verbatim
    if (!(v.is_integer() || v.is_floating() || v.is_string() || v.is_boolean()))
      throw SceneError(where(file, sec, key) + " = " + literal(v) + ": must be a scalar");
    s.soft[key] = literal(v);
    return;
  }
  switch (d->type) {
  case KeyType::Int:
    if (!v.is_integer())
      throw SceneError(where(file, sec, key) + " = " + literal(v) + ": must be an integer");
    s.*(d->ival) = v.as_integer();
    return;
  case KeyType::Float:
    if (v.is_integer())
      s.*(d->dval) = static_cast<double>(v.as_integer());
    else if (v.is_floating())
      s.*(d->dval) = v.as_floating();
    else
      throw SceneError(where(file, sec, key) + " = " + literal(v) + ": must be a number");
    return;
  case KeyType::String:
    if (!v.is_string())
      throw SceneError(where(file, sec, key) + " = " + literal(v) + ": must be a string");
    s.*(d->sval) = v.as_string().str;
    return;
  case KeyType::Bool: break;    // only in [soft]
  }
  throw SceneError(where(file, sec, key) + " = " + literal(v) + ": unknown key");
}

void entry_field(SpeciesKeys &e, const std::string &key, const toml::value &v, double x);
void entry_field(SpeciesPairKeys &e, const std::string &key, const toml::value &v, double x);
bool within(const KeyInfo &k, double v);
std::string bounds_text(const KeyInfo &k);

bool list_section(const std::string &sec) { return sec == "species" || sec == "species_pair"; }

// one field of a [[species]] or [[species_pair]] entry (number n of the array, from 1)
template <class E>
void set_entry(E &e, const std::string &file, const std::string &sec, size_t n,
               const std::string &key, const toml::value &v)
{
  const std::string at = file + ": [[" + sec + "]] " + std::to_string(n) + ": " + key + " = " +
                         literal(v) + ": ";
  const KeyInfo *d = find_key(sec, key);
  if (!d) throw SceneError(at + "unknown field (known: " + known_keys(sec) + ")");
  if (d->type == KeyType::String && !v.is_string()) throw SceneError(at + "must be a string");
  if (d->type == KeyType::Int && !v.is_integer()) throw SceneError(at + "must be an integer");
  if (d->type == KeyType::Float && !(v.is_integer() || v.is_floating()))
    throw SceneError(at + "must be a number");
  const double x = v.is_integer() ? double(v.as_integer()) : v.is_floating() ? v.as_floating() : 0.0;
  if (d->type != KeyType::String && (!std::isfinite(x) || !within(*d, x)))
    throw SceneError(at + "must be " + bounds_text(*d) + " (" + d->help + ")");
  entry_field(e, key, v, x);
}

void entry_field(SpeciesKeys &e, const std::string &key, const toml::value &v, double x)
{
  if (key == "name") e.name = v.as_string().str;
  if (key == "count") e.count = (long long) x;
  if (key == "diameter") e.diameter = x;
  if (key == "mass") e.mass = x;
}
void entry_field(SpeciesPairKeys &e, const std::string &key, const toml::value &v, double x)
{
  if (key == "a") e.a = v.as_string().str;
  if (key == "b") e.b = v.as_string().str;
  if (key == "restitution") e.restitution = x;
  if (key == "friction") e.friction = x;
  if (key == "tangential_restitution") e.tangential_restitution = x;
}

template <class E>
void set_list(std::vector<E> &out, const std::string &file, const std::string &sec,
              const toml::value &arr)
{
  if (!arr.is_array())
    throw SceneError(file + ": [" + sec + "] must be an array of tables, [[" + sec + "]]");
  out.clear();
  for (const toml::value &entry : arr.as_array()) {
    if (!entry.is_table())
      throw SceneError(file + ": [[" + sec + "]] entries must be tables");
    E e;
    for (const auto &[key, v] : entry.as_table()) set_entry(e, file, sec, out.size() + 1, key, v);
    out.push_back(e);
  }
}

void apply_table(Scene &s, const toml::value &root, const std::string &file)
{
  if (!root.is_table()) throw SceneError(file + ": not a TOML table");
  bool particles_given = false;
  for (const auto &[sec, tab] : root.as_table()) {
    if (!known_section(sec)) throw SceneError(file + ": unknown section [" + sec + "]");
    if (sec == "species") {
      set_list(s.species, file, sec, tab);
      continue;
    }
    if (sec == "species_pair") {
      set_list(s.species_pairs, file, sec, tab);
      continue;
    }
    if (sec == "system" && tab.is_table() && tab.as_table().count("particles")) particles_given = true;
    if (!tab.is_table()) throw SceneError(file + ": [" + sec + "] must be a table");
    for (const auto &[key, v] : tab.as_table()) set_value(s, file, sec, key, v);
  }
  // a species' mass defaults to the first species' density; [system] particles is the
  // species' sum (given as well, it must equal it: validate)
  for (SpeciesKeys &e : s.species)
    if (std::isnan(e.mass)) e.mass = e.diameter * e.diameter * e.diameter;
  if (!s.species.empty() && !particles_given) {
    long long n = 0;
    for (const SpeciesKeys &e : s.species) n += e.count;
    s.particles = n;
  }
}

[[noreturn]] void bad(const Scene &s, const char *sec, const char *key, double v, const char *why)
{
  throw SceneError(where(s.source, sec, key) + " = " + fmt(v) + ": " + why);
}

// "in [0, 1]", "> 0.5", "<= 1e8": a key's bounds as a message says them
std::string bounds_text(const KeyInfo &k)
{
  if (k.has_min && k.has_max)
    return std::string("in ") + (k.min_open ? "(" : "[") + k.min_text + ", " + k.max_text +
           (k.max_open ? ")" : "]");
  if (k.has_min) return std::string(k.min_open ? "> " : ">= ") + k.min_text;
  return std::string(k.max_open ? "< " : "<= ") + k.max_text;
}

bool within(const KeyInfo &k, double v)
{
  if (k.has_min && (k.min_open ? !(v > k.min) : !(v >= k.min))) return false;
  if (k.has_max && (k.max_open ? !(v < k.max) : !(v <= k.max))) return false;
  return true;
}

double number(const Scene &s, const KeyInfo &k)
{
  return k.ival ? double(s.*(k.ival)) : s.*(k.dval);
}

std::string value_text(const Scene &s, const KeyInfo &k)
{
  if (k.ival) return std::to_string(s.*(k.ival));
  if (k.dval) return fmt(s.*(k.dval));
  return "\"" + s.*(k.sval) + "\"";
}

// one key against its schema entry
void check_key(const Scene &s, const KeyInfo &k)
{
  const std::string at = where(s.source, k.section, k.name) + " = " + value_text(s, k) + ": ";
  if (k.sval) {
    const std::string &v = s.*(k.sval);
    if (k.choices.empty() || std::find(k.choices.begin(), k.choices.end(), v) != k.choices.end())
      return;
    std::string one;
    for (size_t i = 0; i < k.choices.size(); ++i)
      one += (i ? (i + 1 == k.choices.size() ? " or " : ", ") : "") + ("\"" + k.choices[i] + "\"");
    throw SceneError(at + "must be " + one);
  }
  const double v = number(s, k);
  if (k.dval && !std::isfinite(v)) throw SceneError(at + "must be a finite number (" + k.help + ")");
  if (!within(k, v)) throw SceneError(at + "must be " + bounds_text(k) + " (" + k.help + ")");
}

// a key whose value must not exceed another's ([run] sample_interval <= [run] average)
void check_max_key(const Scene &s, const KeyInfo &k)
{
  if (!*k.max_key) return;
  const std::string mk = k.max_key;
  const auto dot = mk.find('.');
  const KeyInfo *o = find_key(mk.substr(0, dot), mk.substr(dot + 1));
  if (!o || !(o->ival || o->dval) || !(k.ival || k.dval))
    throw std::logic_error("scene schema: max_key " + mk + " of [" + k.section + "] " + k.name +
                           " is not a number key");
  if (number(s, k) > number(s, *o))
    throw SceneError(where(s.source, k.section, k.name) + " = " + value_text(s, k) +
                     ": must not exceed [" + o->section + "] " + o->name + " = " +
                     value_text(s, *o));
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

namespace {
void validate_keys(const Scene &s);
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
  if (!known_section(sec)) throw SceneError("--set " + a + ": unknown section [" + sec + "]");
  if (list_section(sec))
    throw SceneError("--set " + a + ": [[" + sec + "]] entries are given in the scene file, not by --set");
  const std::string saved = s.source;
  set_value(s, file, sec, key, v);
  s.source = "--set " + a;
  validate_keys(s);
  s.source = saved;
}

namespace {
// each key against its schema bounds
void validate_keys(const Scene &s)
{
  for (const KeyInfo &k : scene_keys())
    if (k.ival || k.dval || k.sval) check_key(s, k);
}

// the checks across keys (once the scene is complete: validate)
void validate_across(const Scene &s)
{
  for (const KeyInfo &k : scene_keys())
    if (k.ival || k.dval || k.sval) check_max_key(s, k);
  if (s.init_height > 0.0) {
    // random sequential placement jams near packing 0.38; allow up to 0.3 of the fill volume
    const double rw = s.radius - 0.5;
    const double h = s.init_height - (s.amplitude + 0.5);
    const double area = s.periodic() ? s.box_x * s.box_y : kPi * std::max(rw, 0.5) * std::max(rw, 0.5);
    const double cap = h > 0 ? 0.3 / (kPi / 6.0) * area * h : 0.0;    // 0.3 packing
    if (double(s.particles) > cap)
      bad(s, "system", "particles", double(s.particles),
          "cannot fit in the initial fill region ([run] init_height too small for N)");
  }
  if (s.zmax / s.dz * (s.lateral() / s.dr) > 5e7) bad(s, "bins", "dz", s.dz, "too many bins (> 5e7)");
}

}    // namespace

// [[species]] and [[species_pair]]: names, units, counts; the defaults filled in
void validate_species(const Scene &s)
{
  auto at = [&](const char *sec, size_t n) {
    return s.source + ": [[" + sec + "]] " + std::to_string(n + 1) + ": ";
  };
  long long total = 0;
  for (size_t i = 0; i < s.species.size(); ++i) {
    const SpeciesKeys &e = s.species[i];
    if (e.name.empty()) throw SceneError(at("species", i) + "name missing");
    for (const char ch : e.name)
      if (!(std::isalnum((unsigned char) ch) || ch == '_' || ch == '-'))
        throw SceneError(at("species", i) + "name = \"" + e.name +
                         "\": letters, digits, _ and - only (it names output keys and files)");
    for (size_t j = 0; j < i; ++j)
      if (s.species[j].name == e.name)
        throw SceneError(at("species", i) + "name = \"" + e.name + "\": given twice");
    if (e.count < 1) throw SceneError(at("species", i) + "count missing (number of spheres, >= 1)");
    if (i == 0 && (e.diameter != 1.0 || e.mass != 1.0))
      throw SceneError(at("species", i) + "diameter = " + fmt(e.diameter) + ", mass = " +
                       fmt(e.mass) + ": the first species sets the units d = m = 1 (give it "
                       "diameter = 1 and mass = 1, and the others relative to it)");
    total += e.count;
  }
  if (!s.species.empty() && total != s.particles)
    bad(s, "system", "particles", double(s.particles),
        ("must equal the [[species]] counts' sum " + std::to_string(total) +
         " (or be left out)").c_str());
  auto index = [&](const std::string &name, size_t i, const char *field) {
    for (size_t k = 0; k < s.species.size(); ++k)
      if (s.species[k].name == name) return k;
    throw SceneError(at("species_pair", i) + field + " = \"" + name +
                     "\": not a [[species]] name");
  };
  for (size_t i = 0; i < s.species_pairs.size(); ++i) {
    const SpeciesPairKeys &e = s.species_pairs[i];
    const size_t a = index(e.a, i, "a"), b = index(e.b, i, "b");
    for (size_t j = 0; j < i; ++j) {
      const SpeciesPairKeys &o = s.species_pairs[j];
      if ((o.a == e.a && o.b == e.b) || (o.a == e.b && o.b == e.a))
        throw SceneError(at("species_pair", i) + "the pair " + e.a + ", " + e.b + " given twice");
    }
    (void) a, (void) b;
  }
}

void validate(const Scene &s)
{
  validate_keys(s);
  validate_species(s);
  validate_across(s);
}

double Scene::max_diameter() const
{
  double d = 1.0;
  for (const SpeciesKeys &e : species) d = std::max(d, e.diameter);
  return d;
}

bool Scene::polydisperse() const
{
  for (const SpeciesKeys &e : species)
    if (e.diameter != 1.0 || e.mass != 1.0) return true;
  return false;
}

Scene::Contact Scene::pair_contact(int a, int b) const
{
  Contact c{restitution, friction, tangential_restitution};
  const std::string &na = species.empty() ? std::string() : species[size_t(a)].name;
  const std::string &nb = species.empty() ? std::string() : species[size_t(b)].name;
  for (const SpeciesPairKeys &e : species_pairs)
    if ((e.a == na && e.b == nb) || (e.a == nb && e.b == na)) {
      if (!std::isnan(e.restitution)) c.restitution = e.restitution;
      if (!std::isnan(e.friction)) c.friction = e.friction;
      if (!std::isnan(e.tangential_restitution)) c.tangential_restitution = e.tangential_restitution;
    }
  return c;
}

bool Scene::rough() const
{
  if (wall_contact().rough() && !periodic()) return true;
  if (base_contact().rough()) return true;
  for (int a = 0; a < n_species(); ++a)
    for (int b = a; b < n_species(); ++b)
      if (pair_contact(a, b).rough()) return true;
  return false;
}

void validate_run(const Scene &s)
{
  // the exact continuations of grazing sequences (sliding on the wall, riding on the base) are
  // those of smooth unit spheres; elsewhere the TC model ends them (Engine::init_common)
  if (s.tc <= 0.0) {
    const char *why = nullptr;
    if (s.polydisperse())
      why = "[[species]] of other diameters or masses: the wall's and the base's grazing "
            "sequences are ended by the TC model (sliding and riding are those of unit spheres)";
    else if (s.wall_contact().rough() && !s.periodic())
      why = "a rough wall ([wall] friction > 0 and tangential_restitution > -1): a rough "
            "sphere's grazing sequence on the wall is ended by the TC model (it tends to rolling, "
            "not to smooth sliding)";
    else if (s.base_contact().rough())
      why = "a rough base ([base] friction > 0 and tangential_restitution > -1): a rough "
            "sphere's bounces on the base are ended by the TC model (not by smooth riding)";
    if (why)
      bad(s, "hard", "tc", s.tc,
          (std::string("must be > 0 with ") + why + "; e.g. --set hard.tc=1e-4").c_str());
  }
  if (s.periodic() && std::min(s.box_x, s.box_y) < 3.0 * s.max_diameter())
    bad(s, "system", "box_x", std::min(s.box_x, s.box_y),
        ("the periodic box's sides must be at least 3 of the largest diameter (" +
         fmt(s.max_diameter()) + ")").c_str());
  {
    // the base predictor resolves base segments in time; beyond this speed (the paper's largest
    // is 15.7 sqrt(g d)) round-off in the base phase exceeds the collision tolerance
    const double vb = base_speed(s), vmax = 1e4 * std::sqrt(s.gravity);
    if (vb > vmax) {
      char why[240];
      std::snprintf(why, sizeof why,
                    "the base speed (4 or 2 pi) A nu = %.6g (with [base] amplitude = %.6g) must be "
                    "<= 1e4 sqrt(g d) = %.6g", vb, s.amplitude, vmax);
      bad(s, "base", "frequency", s.frequency, why);
    }
  }
  // Flights the run can follow meaningfully. v: the speed particles leave the base or the
  // initial gas with (the base's peak speed, or the thermal speed sqrt(T)); a flight at it
  // lasts 2 v / g.
  const double run = s.equilibrate + s.average;
  const double v = std::max(base_speed(s), std::sqrt(s.temperature));
  const double flight = 2.0 * v / s.gravity;
  char why[400];
  if (flight > 100.0 * run) {
    std::snprintf(why, sizeof why,
                  "a particle leaving the base at v = %.6g (the base's peak speed or sqrt(T)) "
                  "comes back after 2 v / g = %.6g, more than 100 times the whole run "
                  "([run] equilibrate + average = %.6g): nothing would return within it "
                  "(raise the gravity, lower the base speed or run longer)",
                  v, flight, run);
    bad(s, "system", "gravity", s.gravity, why);
  }
  // the base phase nu t over the run and its flights (at most 100 runs long): at 7e13 periods a
  // sine search step (1/64 of a period) is below the round-off of t
  if (s.frequency * run > 1e11) {
    std::snprintf(why, sizeof why,
                  "the run spans nu (equilibrate + average) = %.6g base periods ([base] "
                  "frequency = %.6g); beyond 1e11 the base's phase loses the precision its "
                  "contacts need", s.frequency * run, s.frequency);
    bad(s, "run", "average", s.average, why);
  }
  // the cell grid follows the highest particle: over the height a flight at 2 v reaches
  // within the run (at most (2 v)^2 / 2 g), one layer of cells per d
  const double vmax = 2.0 * v;
  const double height = std::min(vmax * vmax / (2.0 * s.gravity), vmax * run);
  const double side = std::floor(2.0 * s.radius) + 2.0;
  const double columns =
      std::min(side * side, std::max(1024.0, 8.0 * double(s.particles)) + 4.0 * side);
  if (height * columns > 2.5e8) {
    std::snprintf(why, sizeof why,
                  "particles leaving the base at up to 2 v = %.6g rise to about z = %.6g "
                  "within the run: the cell grid over that height needs %.3g cells (more than "
                  "2.5e8; lower the base speed or raise the gravity)",
                  vmax, height, height * columns);
    bad(s, "base", "frequency", s.frequency, why);
  }
  // memory: about 600 bytes per particle (its state, event, memo and caches, the calendar) and
  // 4 per cell, against this machine's physical memory
  const double bytes = 600.0 * double(s.particles) + 4.0 * height * columns;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  const double mem = pages > 0 && page > 0 ? double(pages) * double(page) : 0.0;
  if (mem > 0.0 && bytes > mem) {
    std::snprintf(why, sizeof why,
                  "the engine needs about %.3g GB (600 bytes per particle and the cell grid), "
                  "more than this machine's %.3g GB", bytes / 1e9, mem / 1e9);
    bad(s, "system", "particles", double(s.particles), why);
  }
}

double base_speed(const Scene &s)
{
  BaseMotion b;
  b.waveform = waveform_of(s.waveform);
  b.amplitude = s.amplitude;
  b.frequency = s.frequency;
  return b.peak_speed();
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
  std::string sec;
  for (const KeyInfo &k : scene_keys()) {
    if (!(k.ival || k.dval || k.sval)) continue;
    if (k.section != sec) {
      o << (sec.empty() ? "" : "\n") << "[" << k.section << "]\n";
      sec = k.section;
    }
    o << k.name << " = " << value_text(*this, k) << "\n";
  }
  for (const SpeciesKeys &e : species)
    o << "\n[[species]]\nname = \"" << e.name << "\"\ncount = " << e.count
      << "\ndiameter = " << fmt(e.diameter) << "\nmass = " << fmt(e.mass) << "\n";
  for (const SpeciesPairKeys &e : species_pairs) {
    o << "\n[[species_pair]]\na = \"" << e.a << "\"\nb = \"" << e.b << "\"\n";
    if (!std::isnan(e.restitution)) o << "restitution = " << fmt(e.restitution) << "\n";
    if (!std::isnan(e.friction)) o << "friction = " << fmt(e.friction) << "\n";
    if (!std::isnan(e.tangential_restitution))
      o << "tangential_restitution = " << fmt(e.tangential_restitution) << "\n";
  }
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
  o << "{";
  std::string sec;
  for (const KeyInfo &k : scene_keys()) {
    if (!(k.ival || k.dval || k.sval)) continue;
    if (k.section != sec) {
      o << (sec.empty() ? "\"" : "}, \"") << k.section << "\": {";
      sec = k.section;
    } else {
      o << ", ";
    }
    o << "\"" << k.name << "\": " << value_text(*this, k);
  }
  o << "}, \"species\": [";
  for (size_t i = 0; i < species.size(); ++i) {
    const SpeciesKeys &e = species[i];
    o << (i ? ", " : "") << "{\"name\": \"" << e.name << "\", \"count\": " << e.count
      << ", \"diameter\": " << fmt(e.diameter) << ", \"mass\": " << fmt(e.mass) << "}";
  }
  o << "], \"species_pair\": [";
  for (size_t i = 0; i < species_pairs.size(); ++i) {
    const SpeciesPairKeys &e = species_pairs[i];
    auto num = [&](double x) { return std::isnan(x) ? std::string("null") : fmt(x); };
    o << (i ? ", " : "") << "{\"a\": \"" << e.a << "\", \"b\": \"" << e.b
      << "\", \"restitution\": " << num(e.restitution) << ", \"friction\": "
      << num(e.friction) << ", \"tangential_restitution\": " << num(e.tangential_restitution)
      << "}";
  }
  o << "], \"soft\": {";
  bool first = true;
  for (const auto &[k, v] : soft) {
    o << (first ? "" : ", ") << "\"" << k << "\": " << js(v);
    first = false;
  }
  o << "}}";
  return o.str();
}

namespace {
std::string json_string(const std::string &t)
{
  std::string o = "\"";
  for (const unsigned char ch : t) {
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += char(ch);
    } else if (ch < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", unsigned(ch));
      o += b;
    } else {
      o += char(ch);
    }
  }
  return o + "\"";
}

const char *type_name(KeyType t)
{
  switch (t) {
  case KeyType::Int: return "int";
  case KeyType::Float: return "float";
  case KeyType::String: return "string";
  case KeyType::Bool: return "bool";
  }
  return "?";
}
}    // namespace

std::string schema_json()
{
  const Scene d;    // the compiled defaults
  std::ostringstream o;
  o << "{\"keys\": [";
  bool first = true;
  for (const KeyInfo &k : scene_keys()) {
    o << (first ? "\n  " : ",\n  ") << "{\"section\": " << json_string(k.section)
      << ", \"name\": " << json_string(k.name) << ", \"type\": \"" << type_name(k.type)
      << "\", \"field\": " << (*k.field ? json_string(k.field) : "null") << ", \"default\": ";
    first = false;
    if (k.ival || k.dval || k.sval)
      o << value_text(d, k);
    else if (*k.default_toml)
      o << k.default_toml;    // [soft]: a TOML literal of a finite number, string or bool
    else
      o << "null";
    o << ", \"unit\": " << json_string(k.unit) << ", \"help\": " << json_string(k.help)
      << ", \"min\": " << (k.has_min ? fmt(k.min) : "null")
      << ", \"min_open\": " << (k.min_open ? "true" : "false")
      << ", \"max\": " << (k.has_max ? fmt(k.max) : "null")
      << ", \"max_open\": " << (k.max_open ? "true" : "false")
      << ", \"max_key\": " << (*k.max_key ? json_string(k.max_key) : "null")
      << ", \"list\": " << (k.list ? "true" : "false") << ", \"choices\": [";
    for (size_t i = 0; i < k.choices.size(); ++i) o << (i ? ", " : "") << json_string(k.choices[i]);
    o << "]}";
  }
  o << "\n]}\n";
  return o.str();
}

}    // namespace granvib::edmd
