// The initial state (initial.h): the engine starts from it, and the LAMMPS data file carries it
// to the bit.
#include "initial.h"
#include "test_util.h"

#include <array>
#include <cstdlib>
#include <cstring>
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
