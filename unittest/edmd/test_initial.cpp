// The initial state (initial.h): the engine starts from it, and the LAMMPS data file carries it
// to the bit.
#include "initial.h"
#include "test_util.h"

#include <array>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>

using namespace granvib::edmd;

namespace {
Scene initial_scene(bool periodic)
{
  Scene s;
  s.particles = 300;
  s.radius = 5.0;
  s.seed = 11;
  if (periodic) {
    s.geometry = "periodic";
    s.box_x = 8.0;
    s.box_y = 6.0;
  }
  return s;
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}    // namespace

TEST(Initial, EngineStartsFromTheInitialState)
{
  for (bool periodic : {false, true}) {
    const Scene s = initial_scene(periodic);
    const std::vector<Particle> p = initial_state(s);
    const Engine e(s);
    ASSERT_EQ(p.size(), e.particles().size());
    for (size_t i = 0; i < p.size(); ++i) {
      const Particle &a = p[i], &b = e.particles()[i];
      EXPECT_TRUE(same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z) && same(a.vx, b.vx) &&
                  same(a.vy, b.vy) && same(a.vz, b.vz))
          << "particle " << i;
      EXPECT_EQ(a.count, 0u);
      EXPECT_EQ(a.t, 0.0);
    }
    // numbered in cell order: z cells never decrease along the numbering
    for (size_t i = 1; i < p.size(); ++i) EXPECT_LE(p[i - 1].iz, p[i].iz);
  }
}

// write, parse back: ids 1..N in the engine's order, m = 1, every position and velocity the same
// double
TEST(Initial, LammpsDataRoundTripsToTheBit)
{
  for (bool periodic : {false, true}) {
    const Scene s = initial_scene(periodic);
    const std::vector<Particle> p = initial_state(s);
    std::istringstream in(lammps_data(s, p));
    std::string line;
    std::getline(in, line);    // the comment line
    long long atoms = -1;
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    std::vector<std::array<double, 3>> x(p.size()), v(p.size());
    std::vector<int> seen_x(p.size(), 0), seen_v(p.size(), 0);
    int section = 0;    // 1 Atoms, 2 Velocities
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (line.find(" atoms") != std::string::npos && section == 0) {
        atoms = std::atoll(line.c_str());
        continue;
      }
      for (int a = 0; a < 3; ++a) {
        const std::string key = std::string(1, "xyz"[a]) + "lo " + "xyz"[a] + "hi";
        if (line.find(key) != std::string::npos) {
          ASSERT_EQ(std::sscanf(line.c_str(), "%lf %lf", &lo[a], &hi[a]), 2) << line;
        }
      }
      if (line == "Atoms # sphere") section = 1;
      else if (line == "Velocities") section = 2;
      else if (section > 0) {
        char *c = const_cast<char *>(line.c_str());
        const long id = std::strtol(c, &c, 10);
        ASSERT_GE(id, 1);
        ASSERT_LE(size_t(id), p.size());
        const size_t i = size_t(id - 1);
        if (section == 1) {
          EXPECT_EQ(std::strtol(c, &c, 10), 1);    // type
          EXPECT_EQ(std::strtod(c, &c), 1.0);      // diameter
          const double rho = std::strtod(c, &c);
          EXPECT_NEAR(rho * granvib::kPi / 6.0, 1.0, 1e-15);    // m = 1
          for (int a = 0; a < 3; ++a) x[i][size_t(a)] = std::strtod(c, &c);
          ++seen_x[i];
        } else {
          for (int a = 0; a < 3; ++a) v[i][size_t(a)] = std::strtod(c, &c);
          for (int a = 0; a < 3; ++a) EXPECT_EQ(std::strtod(c, &c), 0.0);
          ++seen_v[i];
        }
      }
    }
    EXPECT_EQ(atoms, (long long)p.size());
    for (size_t i = 0; i < p.size(); ++i) {
      ASSERT_EQ(seen_x[i], 1) << i;
      ASSERT_EQ(seen_v[i], 1) << i;
      const double px[3] = {p[i].x, p[i].y, p[i].z}, pv[3] = {p[i].vx, p[i].vy, p[i].vz};
      for (int a = 0; a < 3; ++a) {
        EXPECT_TRUE(same(x[i][size_t(a)], px[a])) << "particle " << i << " x_" << a;
        EXPECT_TRUE(same(v[i][size_t(a)], pv[a])) << "particle " << i << " v_" << a;
        EXPECT_GE(px[a], lo[a]);    // inside the box
        EXPECT_LT(px[a], hi[a]);
      }
    }
  }
}

// --from-data with species and spins: lammps_data -> read_lammps_data gives the same doubles,
// the same species and radii; each departure from the scene is its own error
namespace {
Scene two_species()
{
  Scene s;
  s.particles = 60;
  s.radius = 4.0;
  s.seed = 3;
  s.friction = 0.3;
  s.tangential_restitution = 0.4;
  s.tc = 1e-4;
  SpeciesKeys a, b;
  a.name = "small", a.count = 45, a.diameter = 1.0, a.mass = 1.0;
  b.name = "large", b.count = 15, b.diameter = 1.5, b.mass = 3.375;
  s.species = {a, b};
  validate(s);
  return s;
}

std::string write_tmp(const std::string &name, const std::string &text)
{
  const std::string path = ::testing::TempDir() + "granvib_initial_" + name + ".data";
  std::FILE *f = std::fopen(path.c_str(), "w");
  std::fputs(text.c_str(), f);
  std::fclose(f);
  return path;
}

// the message of read_lammps_data's SceneError (empty if it reads)
std::string read_error(const Scene &s, const std::string &text, const std::string &name)
{
  try {
    read_lammps_data(s, write_tmp(name, text));
  } catch (const SceneError &e) {
    return e.what();
  }
  return "";
}

// one data file of two atoms (type, diameter, density, x, y, z each)
std::string two_atoms(const std::string &a, const std::string &b, const std::string &ntypes = "2")
{
  return "test\n\n2 atoms\n" + ntypes + " atom types\n\n-4 4 xlo xhi\n-4 4 ylo yhi\n-2 10 zlo zhi\n"
         "\nAtoms # sphere\n\n1 " + a + "\n2 " + b +
         "\n\nVelocities\n\n1 0 0 0 0 0 0\n2 0 0 0 0 0 0\n";
}
}    // namespace

TEST(Initial, FromDataRoundTripsSpeciesAndSpins)
{
  const Scene s = two_species();
  std::vector<Extra> ext;
  const std::vector<Particle> p = initial_state(s, &ext);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> G(0.0, 1.0);
  for (Extra &x : ext) x.wx = G(rng), x.wy = G(rng), x.wz = G(rng);
  const std::string path = write_tmp("species", lammps_data(s, p, 0.0, "test", &ext));
  std::vector<Extra> back;
  const std::vector<Particle> q = read_lammps_data(s, path, &back);
  ASSERT_EQ(q.size(), p.size());
  ASSERT_EQ(back.size(), p.size());
  int large = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    EXPECT_TRUE(same(q[i].x, p[i].x) && same(q[i].y, p[i].y) && same(q[i].z, p[i].z)) << i;
    EXPECT_TRUE(same(q[i].vx, p[i].vx) && same(q[i].vy, p[i].vy) && same(q[i].vz, p[i].vz))
        << i;
    EXPECT_TRUE(same(back[i].wx, ext[i].wx) && same(back[i].wy, ext[i].wy) &&
                same(back[i].wz, ext[i].wz))
        << i;
    EXPECT_EQ(back[i].species, ext[i].species) << i;
    EXPECT_TRUE(same(back[i].r, ext[i].r)) << i;
    large += back[i].species == 1;
  }
  EXPECT_EQ(large, 15);
  // and the engine starts from them: its extras are the file's
  const Engine e(s, q, back);
  for (size_t i = 0; i < p.size(); ++i) {
    EXPECT_TRUE(same(e.extras()[i].wz, ext[i].wz)) << i;
    EXPECT_EQ(e.extras()[i].species, ext[i].species) << i;
  }
  // the smooth unit-sphere file: type 1, the spins read (0 here), r = 1/2
  const Scene u = initial_scene(false);
  const std::vector<Particle> pu = initial_state(u);
  std::vector<Extra> xu;
  const std::vector<Particle> qu =
      read_lammps_data(u, write_tmp("unit", lammps_data(u, pu)), &xu);
  ASSERT_EQ(qu.size(), pu.size());
  for (size_t i = 0; i < pu.size(); ++i) {
    EXPECT_TRUE(same(qu[i].z, pu[i].z) && same(qu[i].vz, pu[i].vz)) << i;
    EXPECT_EQ(xu[i].species, 0);
    EXPECT_EQ(xu[i].r, 0.5);
    EXPECT_EQ(xu[i].wx, 0.0);
  }
}

TEST(Initial, FromDataRefusesWhatTheScenesSpeciesAreNot)
{
  Scene s = two_species();
  s.species[0].count = 1, s.species[1].count = 1, s.particles = 2;
  const std::string d6 = "1.9098593171027440";      // 6 / pi: m = d^3
  // a type beyond the species
  EXPECT_NE(read_error(s, two_atoms("1 1 " + d6 + " 0 0 2", "3 1.5 " + d6 + " 0 0 5", "3"),
                       "type")
                .find("atom 2: type 3: the scene has 2 species (types 1 to 2"),
            std::string::npos);
  // a diameter that is not the species'
  EXPECT_NE(read_error(s, two_atoms("1 1 " + d6 + " 0 0 2", "2 1.4 " + d6 + " 0 0 5"), "diam")
                .find("atom 2: type 2, diameter 1.3999999999999999: [[species]] 2 (large) has "
                      "diameter 1.5"),
            std::string::npos);
  // a mass that is not the species' (density 1: m = pi 1.5^3 / 6)
  EXPECT_NE(read_error(s, two_atoms("1 1 " + d6 + " 0 0 2", "2 1.5 1 0 0 5"), "mass")
                .find("atom 2: type 2, mass 1.7671458676442586 (density 1): [[species]] 2 (large) "
                      "has mass 3.375"),
            std::string::npos);
  // counts per type
  EXPECT_NE(read_error(s, two_atoms("1 1 " + d6 + " 0 0 2", "1 1 " + d6 + " 0 0 5"), "count")
                .find("2 atoms of type 1; [[species]] 1 (small) has count = 1"),
            std::string::npos);
  // overlap at r_i + r_j = 1.25 (they are 1.2 apart; unit spheres would not overlap)
  EXPECT_NE(read_error(s, two_atoms("1 1 " + d6 + " 0 0 2", "2 1.5 " + d6 + " 0 0 3.2"), "ovl")
                .find("atoms 1 and 2 overlap (centre distance 1.2000000000000002 < r_i + r_j = "
                      "1.25)"),
            std::string::npos);
  EXPECT_EQ(read_error(s, two_atoms("1 1 " + d6 + " 0 0 2", "2 1.5 " + d6 + " 0 0 3.26"),
                       "apart"),
            "");
  // the wall at R - r_i = 3.25 for the large sphere
  EXPECT_NE(read_error(s, two_atoms("1 1 " + d6 + " 0 0 2", "2 1.5 " + d6 + " 3.3 0 5"), "wall")
                .find("atom 2: centre at r = 3.2999999999999998, beyond the wall contact r = R - "
                      "r_i = R - 0.75 = 3.25"),
            std::string::npos);
  // the base at r_i = 0.75
  EXPECT_NE(read_error(s, two_atoms("1 1 " + d6 + " 0 0 2", "2 1.5 " + d6 + " 0 0 0.7"), "base")
                .find("atom 2: centre at z = 0.69999999999999996, below the base contact z = "
                      "0.75"),
            std::string::npos);
  // the base at its phase: 0.25 puts the sawtooth at +A at t = 0
  s.base_phase = 0.25;
  EXPECT_NE(read_error(s, two_atoms("1 1 " + d6 + " 0 0 0.6", "2 1.5 " + d6 + " 0 0 5"), "phase")
                .find("atom 1: centre at z = 0.59999999999999998, below the base contact z = "
                      "0.84799999999999998 (the base at z_b = 0.34799999999999998 at t = 0, "
                      "[base] phase = 0.25)"),
            std::string::npos);
  // without [[species]]: type 1 only
  Scene u = initial_scene(false);
  u.particles = 2;
  EXPECT_NE(read_error(u, two_atoms("1 1 " + d6 + " 0 0 2", "2 1 " + d6 + " 0 0 5"), "one")
                .find("atom 2: type 2: the scene has 1 species (type 1)"),
            std::string::npos);
}

// [base] phase p: the run from phase p is the run from phase 0 shifted by p periods. A bed is
// run from phase 0 for a quarter period; its state there, restarted at t = 0 with phase 1/4,
// follows the same trajectory (to the round-off of nu t + 1/4 against nu (t + 1/(4 nu)))
TEST(Initial, BasePhaseShiftsTheBaseClock)
{
  for (const char *wave : {"sawtooth", "sine"}) {
    Scene s = initial_scene(false);
    s.particles = 40;
    s.waveform = wave;
    s.equilibrate = 1e9;
    s.average = 1.0;
    validate(s);
    const double tq = 0.25 / s.frequency, tau = 1.5 / s.frequency;
    Engine e0(s);
    e0.run_until(tq);
    // (compared by id: the engine may renumber its particles)
    const auto by_id = [](const Engine &e, double t) {
      std::vector<Particle> q(e.particles().size());
      for (size_t i = 0; i < q.size(); ++i) {
        const Particle a = e.state_at(int(i), t);
        Particle &b = q[e.particles()[i].id];
        b = Particle{};
        b.x = a.x, b.y = a.y, b.z = a.z, b.vx = a.vx, b.vy = a.vy, b.vz = a.vz;
        b.t_last = b.t_wall = b.t_base = -kInf;
        b.burst_t = -kInf;
      }
      return q;
    };
    const std::vector<Particle> mid = by_id(e0, tq);
    e0.run_until(tq + tau);
    Scene sq = s;
    sq.base_phase = 0.25;
    Engine e1(sq, mid);
    e1.run_until(tau);
    ASSERT_GT(e1.collisions(), 20u) << wave;
    const std::vector<Particle> end0 = by_id(e0, tq + tau), end1 = by_id(e1, tau);
    double worst = 0.0;
    for (size_t i = 0; i < mid.size(); ++i) {
      const Particle &a = end0[i], &b = end1[i];
      worst = std::max({worst, std::fabs(a.z - b.z), std::fabs(a.vz - b.vz),
                        std::fabs(a.x - b.x)});
    }
    EXPECT_LT(worst, 1e-9) << wave;
    // and not the run at phase 0 from the same state
    Engine e2(s, mid);
    e2.run_until(tau);
    const std::vector<Particle> end2 = by_id(e2, tau);
    double apart = 0.0;
    for (size_t i = 0; i < mid.size(); ++i) apart = std::max(apart, std::fabs(end0[i].vz - end2[i].vz));
    EXPECT_GT(apart, 1e-3) << wave;
  }
}
