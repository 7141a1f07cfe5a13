// GRANVIB EDMD: the initial state (initial.h).
#include "initial.h"

#include "boundary.h"
#include "cell_grid.h"
#include "granvib_physics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

namespace granvib::edmd {

namespace {
// the placement, in placement order (cells: a grid of the scene's, for the overlap tests)
HugeVec<Particle> place(const Scene &s, CellGrid &cg, std::vector<Extra> *extra)
{
  Boundary wall;
  wall.setup(s);
  const int n = int(s.particles);
  std::mt19937_64 rng(static_cast<uint64_t>(s.seed));
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> G(0.0, std::sqrt(s.temperature));
  const double zlo = s.amplitude + 0.5 + 1e-9;
  double zhi = s.init_height;
  if (!(zhi > 0)) {
    const double area = wall.area();
    zhi = zlo + n * (kPi / 6.0) / (0.2 * area) + 1.0;
  }
  HugeVec<Particle> p(size_t(n), Particle{});
  // each placement's species (the larger first) and radius
  std::vector<Extra> ext(static_cast<size_t>(n));
  {
    std::vector<int> order(size_t(s.n_species()));
    for (int k = 0; k < s.n_species(); ++k) order[size_t(k)] = k;
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return s.diameter_of(a) > s.diameter_of(b); });
    size_t i = 0;
    for (const int k : order) {
      const long long cnt = s.species.empty() ? s.particles : s.species[size_t(k)].count;
      for (long long c = 0; c < cnt && i < size_t(n); ++c, ++i) {
        ext[i].species = k;
        ext[i].r = 0.5 * s.diameter_of(k);
      }
    }
  }
  const bool poly = s.polydisperse();
  cg.nz = 0;
  cg.head.clear();
  CellTiles unused;
  cg.grow(int(std::floor((zhi - cg.z0) / cg.cz)) + 2, p, &unused);
  for (int i = 0; i < n; ++i) {
    bool placed = false;
    const double ri = ext[size_t(i)].r;
    // a larger sphere: its centre ri - 1/2 further from the wall and the base
    const double lift = ri - 0.5, rwall = wall.rw - lift;
    for (int attempt = 0; attempt < 1000000 && !placed; ++attempt) {
      double x, y;
      wall.place([&] { return U(rng); }, &x, &y);
      const double z = zlo + (zhi - zlo) * U(rng);
      if (poly) {
        if (z < zlo + lift) continue;
        if (wall.has_wall() && x * x + y * y > rwall * rwall) continue;
      }
      // the contact distance to b, squared (1 for unit spheres)
      auto dmin2 = [&](int k) {
        if (!poly) return 1.0;
        const double d = ri + ext[size_t(k)].r;
        return d * d;
      };
      int ix, iy, iz;
      cg.coords_of(x, y, z, &ix, &iy, &iz);
      bool ok = true;
      if (cg.periodic)    // the neighbours' images across the box's sides too
        cg.each_image_neighbour(ix, iy, iz, [&](int c, double sx, double sy) {
          for (int k = c >= 0 && size_t(c) < cg.head.size() ? cg.head[size_t(c)] : -1;
               k >= 0 && ok; k = p[size_t(k)].next) {
            const Particle &b = p[size_t(k)];
            const double ddx = b.x + sx - x, ddy = b.y + sy - y, ddz = b.z - z;
            if (ddx * ddx + ddy * ddy + ddz * ddz < dmin2(k) + 1e-9) ok = false;
          }
        });
      for (int dz = -1; dz <= 1 && ok && !cg.periodic; ++dz)
        for (int dy = -1; dy <= 1 && ok; ++dy)
          for (int dx = -1; dx <= 1 && ok; ++dx) {
            const int jx = ix + dx, jy = iy + dy, jz = iz + dz;
            if (jx < 0 || jy < 0 || jz < 0 || jx >= cg.nx || jy >= cg.ny || jz >= cg.nz) continue;
            for (int k = cg.head[size_t(cg.cell_of(jx, jy, jz))]; k >= 0; k = p[size_t(k)].next) {
              const Particle &b = p[size_t(k)];
              const double ddx = b.x - x, ddy = b.y - y, ddz = b.z - z;
              if (ddx * ddx + ddy * ddy + ddz * ddz < dmin2(k) + 1e-9) {
                ok = false;
                break;
              }
            }
          }
      if (!ok) continue;
      Particle &a = p[size_t(i)];
      a.x = x;
      a.y = y;
      a.z = z;
      a.ix = ix;
      a.iy = iy;
      a.iz = iz;
      cg.insert(p.data(), i, cg.cell_of(ix, iy, iz));
      placed = true;
    }
    if (!placed)
      throw SceneError(s.source + ": [system] particles = " + std::to_string(n) +
                       ": cannot place the particles without overlap ([run] init_height)");
  }
  for (auto &a : p) {
    a.vx = G(rng);
    a.vy = G(rng);
    a.vz = G(rng);
    a.t = 0.0;
    a.t_last = a.t_wall = a.t_base = -kInf;
    a.count = 0;
    a.burst_t = -kInf;
    a.burst_n = 0;
  }
  if (extra) *extra = std::move(ext);
  return p;
}
}    // namespace

std::vector<Particle> initial_state(const Scene &s, std::vector<Extra> *extra)
{
  CellGrid cg;
  cg.setup(s);
  std::vector<Extra> ext;
  const HugeVec<Particle> p = place(s, cg, &ext);
  // the engine's numbering: cell order (memory locality of the neighbour scans)
  const std::vector<int> order = cg.order(p);
  std::vector<Particle> q(p.size());
  for (size_t k = 0; k < order.size(); ++k) q[k] = p[size_t(order[k])];
  if (extra) {
    extra->resize(p.size());
    for (size_t k = 0; k < order.size(); ++k) (*extra)[k] = ext[size_t(order[k])];
  }
  return q;
}

std::string lammps_data(const Scene &s, const std::vector<Particle> &p, double t,
                        const std::string &what, const std::vector<Extra> *extra)
{
  const auto g = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  double xlo = -s.radius, xhi = s.radius, ylo = -s.radius, yhi = s.radius;
  if (s.periodic()) {
    CellGrid cg;
    cg.setup(s);
    xlo = cg.x0, xhi = cg.x0 + cg.lx, ylo = cg.y0, yhi = cg.y0 + cg.ly;
  }
  double ztop = s.amplitude + 0.5;
  for (const Particle &a : p) ztop = std::max(ztop, a.z);
  std::ostringstream o;
  o << "GRANVIB " << what << ": " << s.source << ", seed " << s.seed << ", N = " << p.size()
    << ", t = " << g(t) << ", z from the mean base height, ids in the hard engine's numbering\n\n"
    << p.size() << " atoms\n" << s.n_species() << " atom types\n\n"
    << g(xlo) << ' ' << g(xhi) << " xlo xhi\n"
    << g(ylo) << ' ' << g(yhi) << " ylo yhi\n"
    << g(-s.amplitude - 1.0) << ' ' << g(ztop + 1.0) << " zlo zhi\n\nAtoms # sphere\n\n";
  // per species: its diameter and the density that gives its mass
  std::vector<std::string> diam, dens;
  for (int k = 0; k < s.n_species(); ++k) {
    const double d = s.diameter_of(k);
    diam.push_back(g(d));
    dens.push_back(g(s.mass_of(k) * 6.0 / (kPi * (d * d * d))));    // (6 / pi for d = m = 1)
  }
  const bool ext = extra && extra->size() == p.size();
  for (size_t i = 0; i < p.size(); ++i) {
    const int k = ext ? (*extra)[i].species : 0;
    o << i + 1 << ' ' << k + 1 << ' ' << diam[size_t(k)] << ' ' << dens[size_t(k)] << ' '
      << g(p[i].x) << ' ' << g(p[i].y) << ' ' << g(p[i].z) << '\n';
  }
  o << "\nVelocities\n\n";
  for (size_t i = 0; i < p.size(); ++i) {
    o << i + 1 << ' ' << g(p[i].vx) << ' ' << g(p[i].vy) << ' ' << g(p[i].vz);
    if (ext)
      o << ' ' << g((*extra)[i].wx) << ' ' << g((*extra)[i].wy) << ' ' << g((*extra)[i].wz) << '\n';
    else
      o << " 0 0 0\n";
  }
  return o.str();
}

std::vector<Particle> read_lammps_data(const Scene &s, const std::string &path,
                                       std::vector<Extra> *extra)
{
  std::ifstream f(path);
  if (!f) throw SceneError(path + ": cannot open the data file (--from-data)");
  const auto g = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  struct Row {
    double x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0, wx = 0, wy = 0, wz = 0;
    int species = 0;
    bool atom = false, vel = false;
  };
  const int ns = s.n_species();
  // a species' name in messages
  const auto species_name = [&](int k) {
    return s.species.empty() ? std::string("the scene's one species (d = m = 1)")
                             : "[[species]] " + std::to_string(k + 1) + " (" +
                                   s.species[size_t(k)].name + ")";
  };
  std::map<long long, Row> rows;
  std::string line, section;
  long long natoms = -1;
  bool first = true;
  while (std::getline(f, line)) {
    if (first) {    // the title line
      first = false;
      continue;
    }
    const std::string body = line.substr(0, line.find('#'));
    std::istringstream in(body);
    std::vector<std::string> tok;
    for (std::string w; in >> w;) tok.push_back(w);
    if (tok.empty()) continue;
    if (tok.size() == 2 && tok[1] == "atoms") {
      natoms = std::stoll(tok[0]);
      continue;
    }
    if (std::isalpha(static_cast<unsigned char>(tok[0][0]))) {    // a section header
      section = tok[0];
      if (section == "Atoms" && line.find('#') != std::string::npos &&
          line.find("sphere") == std::string::npos)
        throw SceneError(path + ": Atoms section of another atom style (" + line +
                         "): --from-data reads atom_style sphere (id type diameter density x y z)");
      continue;
    }
    if (section != "Atoms" && section != "Velocities") continue;
    const long long id = std::stoll(tok[0]);
    Row &r = rows[id];
    if (section == "Atoms") {
      if (tok.size() < 7)
        throw SceneError(path + ": atom " + tok[0] +
                         ": an Atoms row of atom_style sphere has id type diameter density x y z");
      const int type = std::stoi(tok[1]);
      if (type < 1 || type > ns)
        throw SceneError(path + ": atom " + tok[0] + ": type " + tok[1] + ": the scene has " +
                         std::to_string(ns) + (ns == 1 ? " species (type 1)" : " species (types 1 to " +
                         std::to_string(ns) + ", in the order of its [[species]])"));
      const int k = type - 1;
      const double d = std::stod(tok[2]), rho = std::stod(tok[3]);
      const double m = rho * kPi / 6.0 * d * d * d;
      const double dk = s.diameter_of(k), mk = s.mass_of(k);
      if (std::fabs(d - dk) > 1e-9 * dk)
        throw SceneError(path + ": atom " + tok[0] + ": type " + tok[1] + ", diameter " + g(d) +
                         ": " + species_name(k) + " has diameter " + g(dk));
      if (std::fabs(m - mk) > 1e-9 * mk)
        throw SceneError(path + ": atom " + tok[0] + ": type " + tok[1] + ", mass " + g(m) +
                         " (density " + g(rho) + "): " + species_name(k) + " has mass " + g(mk));
      r.species = k;
      r.x = std::stod(tok[4]);
      r.y = std::stod(tok[5]);
      r.z = std::stod(tok[6]);
      r.atom = true;
    } else {
      if (tok.size() < 4)
        throw SceneError(path + ": atom " + tok[0] + ": a Velocities row has id vx vy vz");
      r.vx = std::stod(tok[1]);
      r.vy = std::stod(tok[2]);
      r.vz = std::stod(tok[3]);
      if (tok.size() >= 7) {    // atom_style sphere: the spins
        r.wx = std::stod(tok[4]);
        r.wy = std::stod(tok[5]);
        r.wz = std::stod(tok[6]);
      }
      r.vel = true;
    }
  }
  if (natoms >= 0 && natoms != (long long)rows.size())
    throw SceneError(path + ": " + std::to_string(rows.size()) + " atoms in its sections, " +
                     std::to_string(natoms) + " in its header");
  if ((long long)rows.size() != s.particles)
    throw SceneError(path + ": " + std::to_string(rows.size()) + " atoms; the scene's [system] "
                     "particles = " + std::to_string(s.particles));
  CellGrid cg;
  cg.setup(s);
  // the base's height at t = 0 ([base] phase; 0 at phase 0: its mean height, moving up)
  BaseMotion bm;
  bm.waveform = s.waveform == "sine" ? Waveform::Sine : Waveform::Sawtooth;
  bm.amplitude = s.amplitude;
  bm.frequency = s.frequency;
  bm.phase = s.base_phase;
  const double zb0 = bm.z(0.0);
  std::vector<Particle> p;
  std::vector<Extra> ext;
  std::vector<long long> ids;
  std::vector<long long> per_species(size_t(ns), 0);
  p.reserve(rows.size());
  ext.reserve(rows.size());
  double dmax = 0.0;
  for (const auto &[id, r] : rows) {
    const std::string who = path + ": atom " + std::to_string(id);
    if (!r.atom) throw SceneError(who + ": a Velocities row without an Atoms row");
    if (!r.vel) throw SceneError(who + ": no Velocities row");
    const double ri = 0.5 * s.diameter_of(r.species);
    Particle a{};
    a.x = r.x, a.y = r.y, a.z = r.z, a.vx = r.vx, a.vy = r.vy, a.vz = r.vz;
    if (s.periodic()) {
      a.x = cg.x0 + std::fmod(std::fmod(a.x - cg.x0, cg.lx) + cg.lx, cg.lx);
      a.y = cg.y0 + std::fmod(std::fmod(a.y - cg.y0, cg.ly) + cg.ly, cg.ly);
    } else {
      const double rr = std::sqrt(a.x * a.x + a.y * a.y);
      if (rr > s.radius - ri + 1e-9)
        throw SceneError(who + ": centre at r = " + g(rr) +
                         ", beyond the wall contact r = R - " +
                         (ri == 0.5 ? std::string("1/2") : "r_i = R - " + g(ri)) + " = " +
                         g(s.radius - ri));
    }
    if (a.z < zb0 + ri - 1e-9) {
      if (zb0 == 0.0)
        throw SceneError(who + ": centre at z = " + g(a.z) + ", below the base contact z = " +
                         (ri == 0.5 ? std::string("1/2") : g(ri)) +
                         " (the base at its mean height at t = 0)");
      throw SceneError(who + ": centre at z = " + g(a.z) + ", below the base contact z = " +
                       g(zb0 + ri) + " (the base at z_b = " + g(zb0) + " at t = 0, [base] phase = " +
                       g(s.base_phase) + ")");
    }
    a.t = 0.0;
    a.t_last = a.t_wall = a.t_base = -kInf;
    a.burst_t = -kInf;
    p.push_back(a);
    Extra x{};
    x.wx = r.wx, x.wy = r.wy, x.wz = r.wz;
    x.r = ri;
    x.species = r.species;
    ext.push_back(x);
    ids.push_back(id);
    ++per_species[size_t(r.species)];
    dmax = std::max(dmax, 2.0 * ri);
  }
  for (size_t k = 0; k < s.species.size(); ++k)
    if (per_species[k] != s.species[k].count)
      throw SceneError(path + ": " + std::to_string(per_species[k]) + " atoms of type " +
                       std::to_string(k + 1) + "; " + species_name(int(k)) + " has count = " +
                       std::to_string(s.species[k].count));
  // overlaps: cells of the largest diameter over the atoms' extent (periodic box: wrapped)
  double zmax = 0.0;
  for (const Particle &a : p) zmax = std::max(zmax, a.z);
  const double xlo = s.periodic() ? cg.x0 : -s.radius, ylo = s.periodic() ? cg.y0 : -s.radius;
  const double wx = s.periodic() ? cg.lx : 2.0 * s.radius;
  const double wy = s.periodic() ? cg.ly : 2.0 * s.radius;
  const double cw = std::max(1.0, dmax);
  const int nx = std::max(1, int(std::floor(wx / cw))), ny = std::max(1, int(std::floor(wy / cw)));
  const double z_lo = std::min(0.0, zb0);
  const int nz = int(std::floor((zmax - z_lo) / cw)) + 2;
  const double cxw = wx / nx, cyw = wy / ny;
  std::vector<std::vector<int>> cell(size_t(nx) * size_t(ny) * size_t(nz));
  const auto cix = [&](double v, double lo, double w, int n) {
    return std::clamp(int(std::floor((v - lo) / w)), 0, n - 1);
  };
  const auto ciz = [&](double z) { return std::clamp(int(std::floor((z - z_lo) / cw)), 0, nz - 1); };
  for (int i = 0; i < int(p.size()); ++i) {
    const int ix = cix(p[size_t(i)].x, xlo, cxw, nx), iy = cix(p[size_t(i)].y, ylo, cyw, ny);
    const int iz = ciz(p[size_t(i)].z);
    cell[(size_t(iz) * size_t(ny) + size_t(iy)) * size_t(nx) + size_t(ix)].push_back(i);
  }
  for (int i = 0; i < int(p.size()); ++i) {
    const Particle &a = p[size_t(i)];
    const int ix = cix(a.x, xlo, cxw, nx), iy = cix(a.y, ylo, cyw, ny);
    const int iz = ciz(a.z);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int jx = ix + dx, jy = iy + dy;
          const int jz = iz + dz;
          if (jz < 0 || jz >= nz) continue;
          if (s.periodic()) {
            jx = (jx + nx) % nx;
            jy = (jy + ny) % ny;
          } else if (jx < 0 || jy < 0 || jx >= nx || jy >= ny)
            continue;
          for (int j : cell[(size_t(jz) * size_t(ny) + size_t(jy)) * size_t(nx) + size_t(jx)]) {
            if (j <= i) continue;
            double ddx = p[size_t(j)].x - a.x, ddy = p[size_t(j)].y - a.y;
            const double ddz = p[size_t(j)].z - a.z;
            if (s.periodic()) {
              ddx -= cg.lx * std::round(ddx / cg.lx);
              ddy -= cg.ly * std::round(ddy / cg.ly);
            }
            const double d2 = ddx * ddx + ddy * ddy + ddz * ddz;
            const double contact = ext[size_t(i)].r + ext[size_t(j)].r;
            if (d2 < (contact - 1e-9) * (contact - 1e-9))
              throw SceneError(path + ": atoms " + std::to_string(ids[size_t(i)]) + " and " +
                               std::to_string(ids[size_t(j)]) + " overlap (centre distance " +
                               g(std::sqrt(d2)) + " < " +
                               (contact == 1.0 ? std::string("1") : "r_i + r_j = " + g(contact)) +
                               "): hard spheres start apart");
          }
        }
  }
  if (extra) *extra = std::move(ext);
  return p;
}

}    // namespace granvib::edmd
