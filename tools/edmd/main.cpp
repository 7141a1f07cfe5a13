// granvib-edmd: command-line driver of the GRANVIB event-driven engine.
//   granvib-edmd SCENE.toml [--set section.key=value ...] [--out DIR] [--quiet] [--resume DIR]
//                [--stop-at T]
//   granvib-edmd SCENE.toml [--set ...] --initial-data FILE
//     writes the scene's initial state as a LAMMPS data file (initial.h) and exits
//   granvib-edmd SCENE.toml [--set ...] --from-data FILE [--out DIR] [--quiet] [--stop-at T]
//     starts from the state in a LAMMPS data file (the format of --initial-data; ids in order,
//     types as the scene's [[species]], spins from the Velocities rows; read_lammps_data in
//     initial.h) at t = 0 instead of the scene's generated initial state
// DIR/snapshots.dump: a LAMMPS text dump every [run] snapshot_interval (snapshot.h);
// DIR/final.data: the state at the window's end as a LAMMPS data file (initial.h), from which
// `granvib run --engine soft --start-from DIR` starts a soft run.
// Exit codes: 0 done (or stopped at --stop-at with a checkpoint), 1 runtime error,
// 2 usage/scene error, 3 inelastic collapse (tc = 0), 130 interrupted (checkpoint written).
#include "engine.h"
#include "initial.h"
#include "output.h"
#include "snapshot.h"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace granvib::edmd;
namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_signal = 0;
void on_signal(int s) { g_signal = s; }

using Clock = std::chrono::steady_clock;

struct Driver {
  Engine *e = nullptr;
  bool quiet = false;
  std::string out;
  Clock::time_point t0, last_progress, last_ckpt;
  double ckpt_interval = 0;
  uint64_t ev0 = 0;
  double sim0 = 0;
  bool ckpt_failed = false;
};

void write_atomic(const std::string &path, const std::string &content)
{
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << content;
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, path);
}

double seconds(Clock::time_point a, Clock::time_point b)
{
  return std::chrono::duration<double>(b - a).count();
}

void checkpoint(Driver &d)
{
  Engine &e = *d.e;
  const auto now = Clock::now();
  e.run_clock().wall_seconds += seconds(d.t0, now);
  e.run_clock().events += e.events() - d.ev0;
  // keep the bookkeeping consistent for a later save in the same process
  d.t0 = now;
  d.ev0 = e.events();
  e.save(d.out + "/checkpoint.bin");
  d.last_ckpt = now;
}

bool poll(void *ctx)
{
  Driver &d = *static_cast<Driver *>(ctx);
  if (g_signal) return true;
  const auto now = Clock::now();
  if (!d.quiet && seconds(d.last_progress, now) >= 1.0) {
    d.last_progress = now;
    const Engine &e = *d.e;
    const double el = seconds(d.t0, now);
    const double rate = el > 0 ? double(e.events() - d.ev0) / el : 0.0;
    const double simrate = el > 0 ? (e.now() - d.sim0) / el : 0.0;
    const double eta = simrate > 0 ? (e.t_end() - e.now()) / simrate : 0.0;
    const Results r = e.results();
    char beta[64];
    if (e.now() < e.scene().equilibrate)
      std::snprintf(beta, sizeof beta, "equilibrating");
    else
      std::snprintf(beta, sizeof beta, "beta = %.4f", r.beta);
    std::fprintf(stderr, "t = %.4g / %.4g (%.1f%%)  %.3g events/s  ETA %.0f s  %s\n", e.now(),
                 e.t_end(), 100.0 * e.now() / e.t_end(), rate, eta, beta);
  }
  if (d.ckpt_interval > 0 && seconds(d.last_ckpt, now) >= d.ckpt_interval) checkpoint(d);
  return false;
}

int usage(const char *msg)
{
  if (msg) std::fprintf(stderr, "granvib-edmd: %s\n", msg);
  std::fprintf(stderr,
               "usage: granvib-edmd SCENE.toml [--set section.key=value ...] [--out DIR] "
               "[--quiet] [--resume DIR] [--stop-at T]\n"
               "       granvib-edmd SCENE.toml [--set section.key=value ...] --initial-data "
               "FILE\n"
               "       granvib-edmd SCENE.toml [--set section.key=value ...] --from-data FILE "
               "[--out DIR] [--quiet] [--stop-at T]\n");
  return 2;
}

}    // namespace

int main(int argc, char **argv)
{
  std::string scene_path, out, resume, initial_data, from_data;
  std::vector<std::string> sets;
  bool quiet = false;
  double stop_at = -1.0;
  for (int a = 1; a < argc; ++a) {
    const std::string s = argv[a];
    auto need = [&](const char *what) -> std::string {
      if (a + 1 >= argc) throw std::invalid_argument(std::string(what) + " needs a value");
      return argv[++a];
    };
    try {
      if (s == "--set")
        sets.push_back(need("--set"));
      else if (s.rfind("--set=", 0) == 0)
        sets.push_back(s.substr(6));
      else if (s == "--out")
        out = need("--out");
      else if (s == "--resume")
        resume = need("--resume");
      else if (s == "--initial-data")
        initial_data = need("--initial-data");
      else if (s == "--from-data")
        from_data = need("--from-data");
      else if (s == "--quiet" || s == "-q")
        quiet = true;
      else if (s == "--stop-at") {
        const std::string v = need("--stop-at");
        char *end = nullptr;
        stop_at = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !(stop_at >= 0.0))
          return usage(("--stop-at " + v + ": must be a simulated time >= 0").c_str());
      }
      else if (s == "--help" || s == "-h") {
        usage(nullptr);
        return 0;
      } else if (!s.empty() && s[0] == '-')
        return usage(("unknown option " + s).c_str());
      else if (scene_path.empty())
        scene_path = s;
      else
        return usage("more than one scene file");
    } catch (const std::exception &ex) {
      return usage(ex.what());
    }
  }
  if (scene_path.empty() && resume.empty()) return usage("no scene file");
  if (!from_data.empty() && !resume.empty())
    return usage("--from-data cannot be combined with --resume (the checkpoint holds the state)");
  if (!from_data.empty() && !initial_data.empty())
    return usage("--from-data cannot be combined with --initial-data");
  if (!initial_data.empty()) {
    if (!resume.empty()) return usage("--initial-data cannot be combined with --resume");
    if (!out.empty() || stop_at >= 0.0)
      return usage("--initial-data writes the initial state only (no --out, no --stop-at)");
    try {
      Scene sc = load_scene(scene_path);
      for (const auto &a : sets) apply_override(sc, a);
      validate(sc);    // (the soft engine's scene: not validate_run, the hard engine's limits)
      std::vector<Extra> ext;
      const std::vector<Particle> init = initial_state(sc, &ext);
      const std::string data = lammps_data(sc, init, 0.0,
                                           "initial state (granvib-edmd --initial-data)", &ext);
      std::ofstream f(initial_data, std::ios::binary | std::ios::trunc);
      f << data;
      f.close();
      if (!f) {
        std::fprintf(stderr, "granvib-edmd: error: cannot write the initial state to %s\n",
                     initial_data.c_str());
        return 1;
      }
    } catch (const SceneError &ex) {
      std::fprintf(stderr, "granvib-edmd: error: %s\n", ex.what());
      return 2;
    } catch (const std::exception &ex) {
      std::fprintf(stderr, "granvib-edmd: error: %s\n", ex.what());
      return 1;
    }
    if (!quiet) std::fprintf(stderr, "granvib-edmd: initial state -> %s\n", initial_data.c_str());
    return 0;
  }

  std::unique_ptr<Engine> engine;
  try {
    if (!resume.empty()) {
      if (!sets.empty()) return usage("--set cannot be combined with --resume");
      engine = std::make_unique<Engine>(Engine::load(resume + "/checkpoint.bin"));
      if (out.empty()) out = resume;
    } else {
      Scene sc = load_scene(scene_path);
      for (const auto &a : sets) apply_override(sc, a);
      validate(sc);
      validate_run(sc);
      if (out.empty()) out = "edmd_" + fs::path(scene_path).stem().string();
      if (!from_data.empty()) {
        std::vector<Extra> ext;    // each atom's species (its type), radius and spin
        std::vector<Particle> init = read_lammps_data(sc, from_data, &ext);
        engine = std::make_unique<Engine>(sc, std::move(init), std::move(ext));
      }
      else
        engine = std::make_unique<Engine>(sc);
    }
  } catch (const SceneError &ex) {
    std::fprintf(stderr, "granvib-edmd: error: %s\n", ex.what());
    return 2;
  } catch (const std::exception &ex) {
    std::fprintf(stderr, "granvib-edmd: error: %s\n", ex.what());
    return resume.empty() ? 2 : 1;
  }

  try {
    fs::create_directories(out);
  } catch (const std::exception &ex) {
    std::fprintf(stderr, "granvib-edmd: cannot create output directory %s: %s\n", out.c_str(),
                 ex.what());
    return 1;
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  Driver d;
  d.e = engine.get();
  d.quiet = quiet;
  d.out = out;
  d.t0 = d.last_progress = d.last_ckpt = Clock::now();
  d.ckpt_interval = engine->scene().checkpoint_interval;
  d.ev0 = engine->events();
  d.sim0 = engine->now();
  engine->hooks.poll = poll;
  engine->hooks.poll_ctx = &d;
  Engine &e = *engine;
  std::unique_ptr<SnapshotWriter> snapshots;
  try {
    if (e.scene().snapshot_interval > 0) {
      snapshots = std::make_unique<SnapshotWriter>(out + "/snapshots.dump", !resume.empty(),
                                                   e.next_snapshot());
      snapshots->attach(e);
    }
  } catch (const std::exception &ex) {
    std::fprintf(stderr, "granvib-edmd: error: %s\n", ex.what());
    return 1;
  }
  try {
    write_atomic(out + "/scene.toml", e.scene().to_toml());
    const double t_stop = stop_at >= 0 ? stop_at : granvib::edmd::kInf;
    const bool done = e.run_until(t_stop);
    if (!done) {
      checkpoint(d);
      if (g_signal) {
        std::fprintf(stderr, "granvib-edmd: interrupted (signal %d) at t = %.9g; checkpoint %s\n",
                     int(g_signal), e.now(), (out + "/checkpoint.bin").c_str());
        return 130;
      }
      if (!quiet)
        std::fprintf(stderr, "granvib-edmd: stopped at t = %.9g; checkpoint %s/checkpoint.bin\n",
                     stop_at, out.c_str());
      return 0;
    }
  } catch (const CollapseError &ex) {
    std::fprintf(stderr, "granvib-edmd: %s\n", ex.what());
    return 3;
  } catch (const std::exception &ex) {
    std::fprintf(stderr, "granvib-edmd: error: %s\n", ex.what());
    return 1;
  }
  // whole-run figures: every segment of a resumed run and every stretch between periodic
  // checkpoints (checkpoint() moves the elapsed time into wall_before); the engine's event and
  // collision counters are totals since t = 0 (checkpointed)
  const double wall = e.run_clock().wall_seconds + seconds(d.t0, Clock::now());
  const uint64_t events = e.events(), colls = e.collisions();
  try {
    // summary.json marks a finished run: it is written last, after the profiles
    write_atomic(out + "/" + e.boundary().map_file(), e.profiles_map_csv());
    write_atomic(out + "/profiles_z.csv", e.profiles_z_csv());
    for (int k = 0; k < int(e.scene().species.size()) && e.scene().species.size() > 1; ++k)
      write_atomic(out + "/profiles_z." + e.scene().species[size_t(k)].name + ".csv",
                   species_z_csv(e, k));
    const std::vector<Extra> final_extras = extras_by_id(e);
    write_atomic(out + "/final.data",
                 lammps_data(e.scene(), states_by_id(e, e.t_end()), e.t_end(),
                             "state at the end of the run (granvib-edmd DIR/final.data)",
                             &final_extras));
    write_atomic(out + "/summary.json", e.summary_json(wall, events, colls));
  } catch (const std::exception &ex) {
    std::fprintf(stderr, "granvib-edmd: error: %s\n", ex.what());
    return 1;
  }
  if (!quiet) {
    const Results r = e.results();
    char wall_ratio[64] = "no wall";
    if (r.wall)
      std::snprintf(wall_ratio, sizeof wall_ratio, "beta_wall = %.4f +- %.4f", r.beta_wall,
                    r.beta_wall_err);
    std::fprintf(stderr,
                 "granvib-edmd: done, t = %g, %llu events in %.2f s (%.3g events/s, %.3g "
                 "collisions/s), beta = %.4f +- %.4f, %s -> %s\n",
                 r.time, (unsigned long long)events, wall, events / wall, colls / wall, r.beta,
                 r.beta_err, wall_ratio, out.c_str());
    if (!r.steady.steady) {
      std::fprintf(stderr, "granvib-edmd: warning: the averaging window is not steady:\n");
      for (const std::string &why : r.steady.reasons)
        std::fprintf(stderr, "  %s\n", why.c_str());
    }
  }
  return 0;
}
