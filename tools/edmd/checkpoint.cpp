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
constexpr uint32_t kVersion = kCheckpointVersion;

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

// A loaded state must be one the engine could have made: every index in range, every particle
// exactly once in the list of the cell it names, inside the grid (a walk of a corrupted list
// would loop or leave the arrays). O(N + cells); a file that fails is refused with what failed.
void check_state(const HugeVec<Particle> &p, const HugeVec<Sched> &sched, const CellGrid &cg,
                 const std::string &path)
{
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

}    // namespace

void Engine::save(const std::string &path) const
{
  tally_.check_bins_flushed();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write checkpoint " + tmp);
    Writer w{f};
    f.write(kMagic, 8);
    w.pod(kVersion);
    w.str(scene_.to_toml());
    fields(w);
    f.write(kMagic, 8);
    if (!f) throw std::runtime_error("cannot write checkpoint " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot rename checkpoint to " + path);
}

Engine Engine::load(const std::string &path)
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
  e.fields(r);
  f.read(magic, 8);
  r.check();
  if (std::memcmp(magic, kMagic, 8) != 0) throw std::runtime_error(path + ": corrupt checkpoint");
  e.restore(path);
  return e;
}

void Engine::restore(const std::string &path)
{
  CellGrid &cg = grid_;
  if (cg.nz < 1 || cg.nz >= (1 << 20))
    throw std::runtime_error(path + ": inconsistent checkpoint (cells)");
  cg.tiles = CellTiles(cg.nx, cg.ny, cg.nz + 1);
  if (cg.head.size() != cg.ncells())
    throw std::runtime_error(path + ": inconsistent checkpoint (cells)");
  if (p_.size() != size_t(scene_.particles) || sched_.size() != p_.size() ||
      ext_.size() != p_.size() || !tally_.fits(win_))
    throw std::runtime_error(path + ": inconsistent checkpoint");
  for (const Extra &x : ext_)
    if (x.species < 0 || x.species >= ns_ || x.r != kinds_[size_t(x.species)].r)
      throw std::runtime_error(path + ": inconsistent checkpoint (species)");
  check_state(p_, sched_, cg, path);
  reset_singles();
  setup_scan();
  count_sliding();
  setup_tails();
  // a pending base event's base velocity is in the wall/base cache, which is not stored:
  // recomputed from the particle's state (the same bits as when it was predicted)
  for (size_t i = 0; i < p_.size(); ++i)
    if (sched_[i].ev.type == kBase) {
      SingleCache &sc = single_[i];
      singles(int(i));
      sc.tb = predict_base(int(i), &sc.vb);
    }
  rebuild_calendar();
}

}    // namespace granvib::edmd
