// Particle snapshots ([run] snapshot_interval, snapshot.h): a frame at every multiple of the
// interval up to the window's end, each the engine's states at that instant (particles sliding,
// riding and in tails included), in the initial state's numbering through renumberings; the
// trajectory the same with them on and off; a resumed run's file with every frame once.
#include "snapshot.h"

#include "initial.h"

#include "test_util.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <gtest/gtest.h>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace granvib::edmd;

namespace {
// strong driving (v_b = 7.86) in a narrow cylinder: particles slide on the wall, ride the base
// and run wall tails; renumbered every 128 N events
Scene snap_scene(double interval)
{
  Scene s;
  s.particles = 150;
  s.radius = 4.5;
  s.seed = 17;
  s.frequency = 5.65;
  s.equilibrate = 5;
  s.average = 10;
  s.sample_interval = 0.25;
  s.blocks = 4;
  s.zmax = 25;
  s.snapshot_interval = interval;
  return s;
}

std::string slurp(const std::string &path)
{
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// every frame as the engine hands it over, with the states straight from state_at (by id)
struct Capture {
  Engine *e = nullptr;
  std::vector<uint64_t> k;
  std::vector<double> t;
  std::vector<std::vector<Particle>> states;
  std::string dump;
  int special = 0;    // frames with particles sliding, riding or in a tail
  static void hook(void *ctx, uint64_t k, double t)
  {
    Capture &c = *static_cast<Capture *>(ctx);
    c.k.push_back(k);
    c.t.push_back(t);
    std::vector<Particle> q(c.e->particles().size());
    for (int i = 0; i < int(q.size()); ++i) {
      const Particle a = c.e->state_at(i, t);
      q[a.id] = a;
    }
    c.states.push_back(q);
    c.dump += dump_frame(*c.e, k, t);
    c.special += c.e->sliding_now() + c.e->riding_now() + c.e->tails_now() > 0;
  }
  void attach(Engine &eng)
  {
    e = &eng;
    eng.hooks.on_snapshot = hook;
    eng.hooks.on_snapshot_ctx = this;
  }
};
}    // namespace

TEST(Snapshot, FramesAtTheirTimesWithTheEngineStates)
{
  const double dt = 0.25;
  Engine e(snap_scene(dt));
  Capture c;
  c.attach(e);
  ASSERT_TRUE(e.run_until(kInf));
  const size_t n_frames = size_t(std::floor(e.t_end() / dt)) + 1;
  ASSERT_EQ(c.k.size(), n_frames);
  EXPECT_GT(c.special, 5);    // the states of sliding, riding and tail particles are in it
  const std::vector<DumpFrame> f = read_dump(c.dump);
  ASSERT_EQ(f.size(), n_frames);
  const std::vector<std::string> cols = {"id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"};
  for (size_t m = 0; m < n_frames; ++m) {
    EXPECT_EQ(c.k[m], m);
    EXPECT_EQ(c.t[m], double(m) * dt);
    EXPECT_LE(c.t[m], e.t_end());
    EXPECT_EQ(f[m].time, c.t[m]);
    EXPECT_EQ(f[m].step, m);
    EXPECT_EQ(f[m].bounds, "ff ff ff");
    EXPECT_EQ(f[m].columns, cols);
    EXPECT_EQ(f[m].box[0], -4.5);
    EXPECT_EQ(f[m].box[3], 4.5);
    EXPECT_EQ(f[m].box[4], -0.348 - 1.0);
    ASSERT_EQ(f[m].rows.size(), 150u);
    for (size_t i = 0; i < 150; ++i) {
      const std::vector<double> &r = f[m].rows[i];
      const Particle &a = c.states[m][i];
      ASSERT_EQ(r[0], double(i + 1));
      EXPECT_EQ(r[1], 1.0);
      // %.17g: the same doubles back
      ASSERT_EQ(r[2], a.x) << "frame " << m << " id " << i + 1;
      ASSERT_EQ(r[3], a.y);
      ASSERT_EQ(r[4], a.z);
      ASSERT_EQ(r[5], a.vx);
      ASSERT_EQ(r[6], a.vy);
      ASSERT_EQ(r[7], a.vz);
      EXPECT_EQ(r[8], 0.5);
      EXPECT_LE(r[4] + 1.0, f[m].box[5]);
    }
  }
  // the first frame is the initial state, in its own numbering (the ids of --initial-data)
  const std::vector<Particle> init = initial_state(snap_scene(dt));
  for (size_t i = 0; i < 150; ++i) {
    EXPECT_EQ(f[0].rows[i][2], init[i].x);
    EXPECT_EQ(f[0].rows[i][7], init[i].vz);
  }
  // an identity stays with its particle: between frames a particle moves less than it could
  // have in dt at the speed it had (ids mixed up by a renumbering would jump)
  int far = 0;
  for (size_t m = 1; m < n_frames; ++m)
    for (size_t i = 0; i < 150; ++i) {
      const std::vector<double> &a = f[m - 1].rows[i], &b = f[m].rows[i];
      const double d = std::hypot(b[2] - a[2], b[3] - a[3], b[4] - a[4]);
      far += d > 1.5 * 9.0;    // the bed's particles move at most a few v_b per frame
    }
  EXPECT_EQ(far, 0);
}

TEST(Snapshot, TheTrajectoryIsTheSameWithThemOnAndOff)
{
  Engine off(snap_scene(0.0));
  ASSERT_TRUE(off.run_until(kInf));
  Engine on(snap_scene(0.1));
  Capture c;
  c.attach(on);
  ASSERT_TRUE(on.run_until(kInf));
  ASSERT_GT(c.k.size(), 100u);
  EXPECT_EQ(on.events(), off.events());
  EXPECT_EQ(on.collisions(), off.collisions());
  EXPECT_EQ(on.results().beta, off.results().beta);
  EXPECT_EQ(on.results().T[2], off.results().T[2]);
  EXPECT_EQ(on.profiles_map_csv(), off.profiles_map_csv());
  EXPECT_EQ(on.profiles_z_csv(), off.profiles_z_csv());
  // no hook, no frames: the run is the same too
  Engine bare(snap_scene(0.1));
  ASSERT_TRUE(bare.run_until(kInf));
  EXPECT_EQ(bare.events(), off.events());
}

TEST(Snapshot, PeriodicBoxBounds)
{
  Scene s;
  s.geometry = "periodic";
  s.box_x = 6.0;
  s.box_y = 5.0;
  s.particles = 80;
  s.seed = 3;
  s.equilibrate = 2;
  s.average = 2;
  s.zmax = 10;
  s.snapshot_interval = 0.5;
  Engine e(s);
  Capture c;
  c.attach(e);
  ASSERT_TRUE(e.run_until(kInf));
  const std::vector<DumpFrame> f = read_dump(c.dump);
  ASSERT_GE(f.size(), 8u);
  for (const DumpFrame &fr : f) {
    EXPECT_EQ(fr.bounds, "pp pp ff");
    EXPECT_DOUBLE_EQ(fr.box[1] - fr.box[0], 6.0);
    EXPECT_DOUBLE_EQ(fr.box[3] - fr.box[2], 5.0);
    for (const auto &r : fr.rows) {
      EXPECT_GE(r[2], fr.box[0] - 1e-9);
      EXPECT_LE(r[2], fr.box[1] + 1e-9);
    }
  }
}

// A run checkpointed mid-way that went on writing frames (and was killed inside one) and is
// then resumed: the file ends up with every frame once, byte for byte the uninterrupted run's.
TEST(Snapshot, ResumeAppendsExactlyTheMissingFrames)
{
  const std::string tag = std::to_string(::getpid());
  const std::string full_path = "edmd_snap_full_" + tag + ".dump",
                    path = "edmd_snap_" + tag + ".dump", ck = "edmd_snap_" + tag + ".bin";
  {
    Engine full(snap_scene(0.25));
    SnapshotWriter w(full_path, false, full.next_snapshot());
    w.attach(full);
    ASSERT_TRUE(full.run_until(kInf));
  }
  const std::string want = slurp(full_path);
  for (double split : {3.1, 8.0}) {    // during the transient and during averaging
    {
      Engine first(snap_scene(0.25));
      SnapshotWriter w(path, false, first.next_snapshot());
      w.attach(first);
      ASSERT_FALSE(first.run_until(split));
      first.save(ck);
      ASSERT_FALSE(first.run_until(split + 1.6));    // frames after the checkpoint
    }
    {
      std::ofstream torn(path, std::ios::binary | std::ios::app);    // killed inside a frame
      torn << "ITEM: TIME\n9.75\nITEM: TIMESTEP\n39\nITEM: NUMBER OF ATOMS\n150\nITEM: BO";
    }
    ASSERT_GT(slurp(path).size(), 0u);
    Engine second = Engine::load(ck);
    EXPECT_EQ(second.next_snapshot(), uint64_t(std::ceil(split / 0.25)));
    {
      SnapshotWriter w(path, true, second.next_snapshot());
      w.attach(second);
      ASSERT_TRUE(second.run_until(kInf));
    }
    const std::string got = slurp(path);
    EXPECT_EQ(read_dump(got).size(), read_dump(want).size());
    EXPECT_TRUE(got == want) << "split " << split;
  }
  std::remove(full_path.c_str());
  std::remove(path.c_str());
  std::remove(ck.c_str());
}

TEST(Snapshot, FramesBeforeAnIndex)
{
  const auto frame = [](int k, bool time) {
    return std::string(time ? "ITEM: TIME\n" + std::to_string(0.5 * k) + "\n" : "") +
           "ITEM: TIMESTEP\n" + std::to_string(k) +
           "\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
           "ITEM: ATOMS id type x y z vx vy vz radius\n1 1 0 0 0 0 0 0 0.5\n"
           "2 1 0 0 0 0 0 0 0.5\n";
  };
  const std::string a = frame(0, true), b = frame(1, true), c = frame(2, false);
  const std::string all = a + b + c;
  EXPECT_EQ(dump_frames_before(all, 0), 0u);
  EXPECT_EQ(dump_frames_before(all, 1), a.size());
  EXPECT_EQ(dump_frames_before(all, 2), (a + b).size());
  EXPECT_EQ(dump_frames_before(all, 3), all.size());
  EXPECT_EQ(dump_frames_before(all, 99), all.size());
  // a frame torn anywhere is dropped, even one before k
  for (size_t cut = 1; cut < b.size(); ++cut)
    ASSERT_EQ(dump_frames_before(a + b.substr(0, cut), 5), a.size()) << cut;
  EXPECT_EQ(read_dump(all).size(), 3u);
  EXPECT_EQ(read_dump(all)[1].time, 0.5);
  EXPECT_THROW(read_dump(a + b.substr(0, b.size() - 5)), std::runtime_error);
}

// The final state as granvib-edmd writes it (DIR/final.data): the states at the window's end
// by id, read back from the data file to the same doubles, with the time in the comment line.
TEST(Snapshot, FinalStateDataFile)
{
  Engine e(snap_scene(0.0));
  ASSERT_TRUE(e.run_until(kInf));
  const double t = e.t_end();
  const std::string text = lammps_data(e.scene(), states_by_id(e, t), t, "final state");
  char title[64];
  std::snprintf(title, sizeof title, ", t = %.17g,", t);
  EXPECT_NE(text.substr(0, text.find('\n')).find(title), std::string::npos);
  std::vector<Particle> want(150);
  for (int i = 0; i < 150; ++i) {
    const Particle a = e.state_at(i, t);
    want[a.id] = a;
  }
  std::istringstream in(text);
  std::string line;
  int section = 0, atoms = 0, vels = 0;
  while (std::getline(in, line)) {
    if (line.rfind("Atoms", 0) == 0) section = 1;
    else if (line.rfind("Velocities", 0) == 0) section = 2;
    std::istringstream r(line);
    int id = 0, type = 0;
    double a = 0, b = 0, c = 0, d = 0, f = 0;
    if (section == 1 && (r >> id >> type >> a >> b >> c >> d >> f)) {
      ASSERT_GE(id, 1);
      ASSERT_LE(id, 150);
      EXPECT_EQ(c, want[id - 1].x);
      EXPECT_EQ(d, want[id - 1].y);
      EXPECT_EQ(f, want[id - 1].z);
      ++atoms;
    } else if (section == 2 && (r >> id >> a >> b >> c)) {
      EXPECT_EQ(a, want[id - 1].vx);
      EXPECT_EQ(b, want[id - 1].vy);
      EXPECT_EQ(c, want[id - 1].vz);
      ++vels;
    }
  }
  EXPECT_EQ(atoms, 150);
  EXPECT_EQ(vels, 150);
}
