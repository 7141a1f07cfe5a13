// GRANVIB EDMD: particle snapshots (snapshot.h).
#include "snapshot.h"

#include "cell_grid.h"
#include "engine.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace granvib::edmd {

namespace {
void num(std::string &o, double v)
{
  char b[40];
  const int n = std::snprintf(b, sizeof b, "%.17g", v);
  o.append(b, size_t(n));
}
}    // namespace

std::vector<Particle> states_by_id(const Engine &e, double t)
{
  const int n = int(e.particles().size());
  std::vector<Particle> q(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Particle a = e.state_at(i, t);
    q[size_t(a.id)] = a;
  }
  return q;
}

std::vector<Extra> extras_by_id(const Engine &e)
{
  const size_t n = e.particles().size();
  std::vector<Extra> x(n);
  for (size_t i = 0; i < n; ++i) x[size_t(e.particles()[i].id)] = e.extras()[i];
  return x;
}

std::string dump_frame(const Engine &e, uint64_t k, double t)
{
  const Scene &s = e.scene();
  const int n = int(e.particles().size());
  const std::vector<Particle> q = states_by_id(e, t);
  double ztop = s.amplitude + 0.5;
  for (const Particle &a : q) ztop = std::max(ztop, a.z);
  double xlo = -s.radius, xhi = s.radius, ylo = -s.radius, yhi = s.radius;
  if (s.periodic()) {
    CellGrid cg;
    cg.setup(s);
    xlo = cg.x0, xhi = cg.x0 + cg.lx, ylo = cg.y0, yhi = cg.y0 + cg.ly;
  }
  std::string o;
  o.reserve(size_t(n) * 180 + 256);
  o += "ITEM: TIME\n";
  num(o, t);
  o += "\nITEM: TIMESTEP\n" + std::to_string(k) + "\nITEM: NUMBER OF ATOMS\n" +
       std::to_string(n) + (s.periodic() ? "\nITEM: BOX BOUNDS pp pp ff\n"
                                         : "\nITEM: BOX BOUNDS ff ff ff\n");
  const double lo[3] = {xlo, ylo, -s.amplitude - 1.0}, hi[3] = {xhi, yhi, ztop + 1.0};
  for (int d = 0; d < 3; ++d) {
    num(o, lo[d]);
    o += ' ';
    num(o, hi[d]);
    o += '\n';
  }
  // the species as the type; the spin where the spheres are rough
  const bool spin = e.rough(), kinds = !s.species.empty();
  const std::vector<Extra> x = spin || kinds || e.polydisperse() ? extras_by_id(e) : std::vector<Extra>{};
  o += spin ? "ITEM: ATOMS id type x y z vx vy vz radius omegax omegay omegaz\n"
            : "ITEM: ATOMS id type x y z vx vy vz radius\n";
  for (int i = 0; i < n; ++i) {
    const Particle &a = q[size_t(i)];
    o += std::to_string(i + 1);
    o += ' ';
    o += std::to_string(x.empty() ? 1 : x[size_t(i)].species + 1);
    for (const double v : {a.x, a.y, a.z, a.vx, a.vy, a.vz}) {
      o += ' ';
      num(o, v);
    }
    if (x.empty()) {
      o += " 0.5\n";
      continue;
    }
    o += ' ';
    num(o, x[size_t(i)].r);
    if (spin)
      for (const double v : {x[size_t(i)].wx, x[size_t(i)].wy, x[size_t(i)].wz}) {
        o += ' ';
        num(o, v);
      }
    o += '\n';
  }
  return o;
}

SnapshotWriter::SnapshotWriter(const std::string &path, bool resume, uint64_t next_k) : path_(path)
{
  std::string keep;
  if (resume) {
    std::ifstream in(path, std::ios::binary);
    if (in) {
      std::ostringstream ss;
      ss << in.rdbuf();
      keep = ss.str();
      keep.resize(dump_frames_before(keep, next_k));
    }
  }
  f_.open(path, std::ios::binary | std::ios::trunc);
  if (!f_) throw std::runtime_error("cannot write the snapshots " + path);
  f_ << keep;
  f_.flush();
  if (!f_) throw std::runtime_error("cannot write the snapshots " + path);
}

void SnapshotWriter::attach(Engine &e)
{
  e_ = &e;
  e.hooks.on_snapshot = hook;
  e.hooks.on_snapshot_ctx = this;
}

void SnapshotWriter::write(const Engine &e, uint64_t k, double t)
{
  f_ << dump_frame(e, k, t);
  f_.flush();    // whole frames on disk before a checkpoint records the next one
  if (!f_) throw std::runtime_error("cannot write the snapshots " + path_);
}

void SnapshotWriter::hook(void *ctx, uint64_t k, double t)
{
  SnapshotWriter &w = *static_cast<SnapshotWriter *>(ctx);
  w.write(*w.e_, k, t);
}

size_t dump_frames_before(const std::string &text, uint64_t k)
{
  size_t pos = 0;
  bool ok = true;
  // the next line (without its newline); ok = false at the end of the text or on a line
  // without its newline (torn)
  const auto line = [&]() {
    const size_t e = text.find('\n', pos);
    if (e == std::string::npos) {
      ok = false;
      return std::string();
    }
    std::string l = text.substr(pos, e - pos);
    pos = e + 1;
    return l;
  };
  const auto integer = [&](const std::string &v, unsigned long long *x) {
    char *end = nullptr;
    *x = std::strtoull(v.c_str(), &end, 10);
    return !v.empty() && *end == '\0';
  };
  size_t start = 0;    // the frame being read begins here
  while (start < text.size()) {
    pos = start;
    std::string l = line();
    if (ok && l == "ITEM: TIME") {
      line();
      l = line();
    }
    unsigned long long step = 0, n = 0;
    if (!ok || l != "ITEM: TIMESTEP" || !integer(line(), &step) || !ok || step >= k) return start;
    if (line() != "ITEM: NUMBER OF ATOMS" || !integer(line(), &n) || !ok) return start;
    if (line().rfind("ITEM: BOX BOUNDS", 0) != 0 || !ok) return start;
    for (int d = 0; d < 3; ++d) line();
    if (line().rfind("ITEM: ATOMS", 0) != 0 || !ok) return start;
    for (unsigned long long i = 0; i < n && ok; ++i) line();
    if (!ok) return start;
    start = pos;
  }
  return text.size();
}

std::vector<DumpFrame> read_dump(const std::string &text)
{
  std::vector<DumpFrame> frames;
  std::istringstream in(text);
  std::string line;
  long lineno = 0;
  const auto bad = [&](const std::string &what) {
    throw std::runtime_error("dump line " + std::to_string(lineno) + ": " + what);
  };
  const auto next = [&]() {
    if (!std::getline(in, line)) bad("unexpected end of the dump");
    ++lineno;
    return line;
  };
  double time = 0.0;
  bool have_time = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    if (line == "ITEM: TIME") {
      time = std::stod(next());
      have_time = true;
      continue;
    }
    if (line != "ITEM: TIMESTEP") bad("expected ITEM: TIMESTEP, got '" + line + "'");
    DumpFrame f;
    f.time = have_time ? time : 0.0;
    have_time = false;
    f.step = std::stoull(next());
    if (next() != "ITEM: NUMBER OF ATOMS") bad("expected ITEM: NUMBER OF ATOMS");
    const long n = std::stol(next());
    if (next().rfind("ITEM: BOX BOUNDS ", 0) != 0) bad("expected ITEM: BOX BOUNDS");
    f.bounds = line.substr(17);
    for (int d = 0; d < 3; ++d) {
      std::istringstream b(next());
      if (!(b >> f.box[size_t(2 * d)] >> f.box[size_t(2 * d + 1)])) bad("bad box bounds");
    }
    if (next().rfind("ITEM: ATOMS ", 0) != 0) bad("expected ITEM: ATOMS");
    std::istringstream c(line.substr(12));
    for (std::string w; c >> w;) f.columns.push_back(w);
    for (long i = 0; i < n; ++i) {
      std::istringstream r(next());
      std::vector<double> row;
      for (double v; r >> v;) row.push_back(v);
      if (row.size() != f.columns.size()) bad("an atom row without one value per column");
      f.rows.push_back(std::move(row));
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

}    // namespace granvib::edmd
