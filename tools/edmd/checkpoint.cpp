// GRANVIB EDMD: checkpoints (checkpoint.h).
#include "checkpoint.h"

#include "engine.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace granvib::edmd {

namespace {
constexpr char kMagic[8] = {'G', 'V', 'E', 'D', 'M', 'D', 'C', 'K'};
// the format's version: raised with every change of the layout of what is written (records,
// cell heads, bins); older files are refused by name
constexpr uint32_t kVersion = 18;

struct Writer {
  std::ofstream &f;
  template <class T> void pod(const T &v) { f.write(reinterpret_cast<const char *>(&v), sizeof v); }
  template <class T, class A> void vec(const std::vector<T, A> &v)
  {
    const uint64_t n = v.size();
    pod(n);
    if (n) f.write(reinterpret_cast<const char *>(v.data()), std::streamsize(n * sizeof(T)));
  }
  void str(const std::string &s)
  {
    const uint64_t n = s.size();
    pod(n);
    f.write(s.data(), std::streamsize(n));
  }
};
struct Reader {
  std::ifstream &f;
  std::string path;
  void check()
  {
    if (!f) throw std::runtime_error(path + ": truncated or unreadable checkpoint");
  }
  template <class T> void pod(T &v)
  {
    f.read(reinterpret_cast<char *>(&v), sizeof v);
    check();
  }
  template <class T, class A> void vec(std::vector<T, A> &v)
  {
    uint64_t n = 0;
    pod(n);
    if (n > (uint64_t(1) << 34)) throw std::runtime_error(path + ": corrupt checkpoint");
    v.resize(n);
    if (n) f.read(reinterpret_cast<char *>(v.data()), std::streamsize(n * sizeof(T)));
    check();
  }
  void str(std::string &s)
  {
    uint64_t n = 0;
    pod(n);
    if (n > (uint64_t(1) << 30)) throw std::runtime_error(path + ": corrupt checkpoint");
    s.resize(n);
    f.read(s.data(), std::streamsize(n));
    check();
  }
};
}    // namespace

void Checkpoint::save(const Engine &e, const std::string &path)
{
  e.tally_.check_bins_flushed();
  const Tally &t = e.tally_;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write checkpoint " + tmp);
    Writer w{f};
    f.write(kMagic, 8);
    w.pod(kVersion);
    w.str(e.scene_.to_toml());
    w.pod(e.now_);
    w.pod(e.started_);
    w.pod(e.ended_);
    w.pod(e.next_sample_);
    w.pod(e.next_snap_);
    w.pod(e.events_);
    w.pod(e.collisions_);
    w.pod(t.e_start);
    w.pod(t.e_end);
    w.pod(t.led);
    w.pod(e.clock_.wall_seconds);
    w.pod(e.clock_.events);
    w.pod(e.grid_.nz);
    w.vec(e.p_);
    w.vec(e.sched_);
    w.vec(e.grid_.head);
    w.vec(t.blk_);
    w.vec(t.bin_s_);
    w.vec(t.bin_d_);
    w.pod(t.tsum_);
    w.pod(t.nsamples_);
    w.pod(e.stuck_events_);
    w.pod(e.stuck_t_);
    f.write(kMagic, 8);
    if (!f) throw std::runtime_error("cannot write checkpoint " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot rename checkpoint to " + path);
}

Engine Checkpoint::load(const std::string &path)
{
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open checkpoint");
  Reader r{f, path};
  char magic[8];
  f.read(magic, 8);
  r.check();
  if (std::memcmp(magic, kMagic, 8) != 0) throw std::runtime_error(path + ": not a checkpoint");
  uint32_t ver = 0;
  r.pod(ver);
  if (ver != kVersion)
    throw std::runtime_error(path + ": checkpoint version " + std::to_string(ver) +
                             " not supported (expected " + std::to_string(kVersion) + ")");
  std::string text;
  r.str(text);
  Engine e;
  e.scene_ = parse_scene(text, path + " (embedded scene)");
  e.init_common();
  Tally &t = e.tally_;
  r.pod(e.now_);
  r.pod(e.started_);
  r.pod(e.ended_);
  r.pod(e.next_sample_);
  r.pod(e.next_snap_);
  r.pod(e.events_);
  r.pod(e.collisions_);
  r.pod(t.e_start);
  r.pod(t.e_end);
  r.pod(t.led);
  r.pod(e.clock_.wall_seconds);
  r.pod(e.clock_.events);
  CellGrid &cg = e.grid_;
  r.pod(cg.nz);
  if (cg.nz >= 1 && cg.nz < (1 << 20)) cg.tiles = CellTiles(cg.nx, cg.ny, cg.nz + 1);
  r.vec(e.p_);
  r.vec(e.sched_);
  e.reset_singles();
  r.vec(cg.head);
  if (cg.nz < 1 || cg.head.size() != cg.ncells())
    throw std::runtime_error(path + ": inconsistent checkpoint (cells)");
  e.scan_.resize(e.p_.size());
  r.vec(t.blk_);
  r.vec(t.bin_s_);
  r.vec(t.bin_d_);
  r.pod(t.tsum_);
  r.pod(t.nsamples_);
  r.pod(e.stuck_events_);
  r.pod(e.stuck_t_);
  f.read(magic, 8);
  r.check();
  if (std::memcmp(magic, kMagic, 8) != 0) throw std::runtime_error(path + ": corrupt checkpoint");
  const size_t nbins = t.bins() * size_t(t.blocks());
  if (e.p_.size() != size_t(e.scene_.particles) || e.sched_.size() != e.p_.size() ||
      t.blk_.size() != size_t(e.win_.blocks) || t.bin_s_.size() != nbins ||
      t.bin_d_.size() != nbins)
    throw std::runtime_error(path + ": inconsistent checkpoint");
  check(e, path);
  e.count_sliding();
  e.setup_tails();
  // a pending base event's base velocity is in the wall/base cache, which is not stored:
  // recomputed from the particle's state (the same bits as when it was predicted)
  for (size_t i = 0; i < e.p_.size(); ++i)
    if (e.sched_[i].ev.type == kBase) {
      SingleCache &sc = e.single_[i];
      e.singles(int(i));
      sc.tb = e.predict_base(int(i), &sc.vb);
    }
  e.rebuild_calendar();
  return e;
}

// A loaded state must be one the engine could have made: every index in range, every particle
// exactly once in the list of the cell it names, inside the grid (a walk of a corrupted list
// would loop or leave the arrays). O(N + cells); a file that fails is refused with what failed.
void Checkpoint::check(const Engine &e, const std::string &path)
{
  const CellGrid &cg = e.grid_;
  const auto &p = e.p_;
  const auto &sched = e.sched_;
  const auto bad = [&](const std::string &what) {
    throw std::runtime_error(path + ": inconsistent checkpoint (" + what + ")");
  };
  const int n = int(p.size());
  const auto in_grid = [&](int c) { return cg.in_grid(c); };
  for (int i = 0; i < n; ++i) {
    const Particle &a = p[i];
    if (a.next < -1 || a.next >= n) bad("cell list link of particle " + std::to_string(i));
    if (!in_grid(a.cell) || a.cell != cg.cell_of(a.ix, a.iy, a.iz))
      bad("cell of particle " + std::to_string(i));
    const Event &ev = sched[i].ev;
    // no event (t = inf), or one whose cell (the prefetch reads around it) is inside the grid
    const bool ok =
        ev.type == kNone
            ? !(ev.t < kInf)
            : in_grid(ev.cell) &&
                  (ev.type == kWall || ev.type == kBase ||
                   (ev.type == kPair && ev.partner >= 0 && ev.partner < n && ev.partner != i) ||
                   (ev.type == kCell && ev.partner >= 0 && ev.partner < 6));
    if (!ok) bad("event of particle " + std::to_string(i));
    const PairMemo &m = sched[i].memo;
    if (m.k1 < -1 || m.k1 >= n || m.k2 < -1 || m.k2 >= n)
      bad("pair memo of particle " + std::to_string(i));
  }
  std::vector<char> seen(size_t(n), 0);
  size_t listed = 0;
  for (size_t c = 0; c < cg.head.size(); ++c)
    for (int k = cg.head[c]; k != -1; k = p[size_t(k)].next) {
      if (k < 0 || k >= n) bad("cell head " + std::to_string(c));
      if (seen[size_t(k)] || size_t(p[size_t(k)].cell) != c)
        bad("particle " + std::to_string(k) + " in the list of cell " + std::to_string(c));
      seen[size_t(k)] = 1;
      ++listed;
    }
  if (listed != size_t(n)) bad(std::to_string(n - listed) + " particles in no cell list");
}

}    // namespace granvib::edmd
