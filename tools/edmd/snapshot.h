// GRANVIB EDMD: particle snapshots ([run] snapshot_interval) as a LAMMPS text dump, the format
// `dump custom` writes and OVITO and `read_dump` read. One frame per snapshot time t = k
// snapshot_interval (k = 0, 1, ... while t <= the window's end; Engine::Hooks::on_snapshot):
//   ITEM: TIME                       t (%.17g)
//   ITEM: TIMESTEP                   k (the frame's index: t = k snapshot_interval)
//   ITEM: NUMBER OF ATOMS            N
//   ITEM: BOX BOUNDS ff ff ff        the cylinder's bounding square [-R, R]^2 and z from A + 1
//                                    below the mean base height to 1 above the highest centre
//                                    (the periodic box: `pp pp ff`, its x and y sides)
//   ITEM: ATOMS id type x y z vx vy vz radius
// one row per particle in the order of the ids (1..N: the initial state's numbering, the ids of
// `--initial-data`), its state at t (Engine::state_at: sliding, riding or in a tail too), type
// 1, radius 1/2, numbers as %.17g; z from the mean base height.
#ifndef GRANVIB_EDMD_SNAPSHOT_H
#define GRANVIB_EDMD_SNAPSHOT_H

#include <array>
#include <cstdint>
#include <fstream>
#include "records.h"

#include <string>
#include <vector>

namespace granvib::edmd {

class Engine;
struct Particle;

// every particle's state at t (Engine::state_at) in the order of the ids, the initial state's
// numbering (t: not before the engine's last event)
std::vector<Particle> states_by_id(const Engine &e, double t);
// the particles' extras (species, radius, spin) in the same order (by id)
std::vector<Extra> extras_by_id(const Engine &e);

// the frame of the engine's state at t (frame k)
std::string dump_frame(const Engine &e, uint64_t k, double t);

// Writes the frames to a file as the engine reaches them: attach() sets the engine's hook.
// A new run starts the file afresh; a resumed run keeps the frames before the engine's next
// snapshot (Engine::next_snapshot, from the checkpoint) and drops any later ones (written after
// that checkpoint by the run that stopped), so that the file has each frame once.
class SnapshotWriter {
public:
  SnapshotWriter(const std::string &path, bool resume, uint64_t next_k);
  void attach(Engine &e);
  void write(const Engine &e, uint64_t k, double t);    // one frame, appended and flushed
  const std::string &path() const { return path_; }

private:
  std::string path_;
  std::ofstream f_;
  const Engine *e_ = nullptr;
  static void hook(void *ctx, uint64_t k, double t);
};

// A dump read back (tests, tools): every frame with its time, index, box and atom rows.
struct DumpFrame {
  double time = 0.0;
  uint64_t step = 0;
  std::string bounds;                      // e.g. "pp pp ff"
  std::array<double, 6> box{};             // xlo xhi ylo yhi zlo zhi
  std::vector<std::string> columns;        // the ATOMS item's column names
  std::vector<std::vector<double>> rows;   // one per atom, in file order
};
// throws std::runtime_error naming the line on a malformed dump
std::vector<DumpFrame> read_dump(const std::string &text);
// the byte offset in text after the leading whole frames with steps < k: where the first frame
// with step >= k, or the first torn (incomplete) or malformed one begins
size_t dump_frames_before(const std::string &text, uint64_t k);

}    // namespace granvib::edmd

#endif
