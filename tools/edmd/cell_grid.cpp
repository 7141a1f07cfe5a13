// GRANVIB EDMD: the cell grid (cell_grid.h).
#include "cell_grid.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace granvib::edmd {

namespace {
constexpr double kCellMargin = 1.0 + 1e-9;    // cell edge >= d (1 + margin)
}

void CellGrid::setup(const Scene &s)
{
  // at most max(1024, 8 N) columns: a wide dilute cylinder gets wider cells, not a grid that
  // outgrows memory; any cell edge >= d is exact, and the paper's systems are far below the cap
  const double max_columns = std::max(1024.0, 8.0 * double(s.particles));
  const double edge = s.max_diameter() * kCellMargin;    // the largest contact distance
  periodic = s.periodic();
  if (periodic) {
    // (box lengths >= 4 d: at least 3 columns and rows, so that a wrapped neighbourhood holds
    // each cell once)
    lx = s.box_x;
    ly = s.box_y;
    nx = std::max(3, int(std::floor(lx / edge)));
    ny = std::max(3, int(std::floor(ly / edge)));
    const double shrink = std::sqrt(max_columns / (double(nx) * double(ny)));
    if (shrink < 1.0) {
      nx = std::max(3, int(std::floor(nx * shrink)));
      ny = std::max(3, int(std::floor(ny * shrink)));
    }
    cx = lx / nx;
    cy = ly / ny;
    x0 = -0.5 * lx;
    y0 = -0.5 * ly;
  } else {
    nx = ny = std::max(1, int(std::floor(2.0 * s.radius / edge)));
    if (double(nx) * double(ny) > max_columns) nx = ny = int(std::floor(std::sqrt(max_columns)));
    cx = cy = 2.0 * s.radius / nx;
    x0 = y0 = -s.radius;
  }
  cz = edge;
  z0 = -s.amplitude - 1.0;
  nz = 1;
  tiles = CellTiles(nx, ny, nz + 1);
  head.clear();
}

bool CellGrid::in_grid(int c) const
{
  if (c < 0 || size_t(c) >= ncells()) return false;
  int ix, iy, iz;
  tiles.coords(c, &ix, &iy, &iz);
  return ix >= 0 && ix < nx && iy >= 0 && iy < ny && iz >= 0 && iz + 1 < nz;
}

void CellGrid::coords_of(double x, double y, double z, int *ix, int *iy, int *iz) const
{
  *ix = std::clamp(int(std::floor((x - x0) / cx)), 0, nx - 1);
  *iy = std::clamp(int(std::floor((y - y0) / cy)), 0, ny - 1);
  *iz = std::max(0, int(std::floor((z - z0) / cz)));
}

// The keys are read in one pass and sorted with their indices: a sort whose comparisons read
// the particles' cold lines missed the cache on most of them at N = 210000 (~3 % of the run).
std::vector<int> CellGrid::order(const HugeVec<Particle> &p) const
{
  const size_t n = p.size();
  std::vector<std::pair<int64_t, int>> kv(n);
  for (size_t k = 0; k < n; ++k) kv[k] = {order_key(p[k]), int(k)};
  std::sort(kv.begin(), kv.end());
  std::vector<int> ord(n);
  for (size_t k = 0; k < n; ++k) ord[k] = kv[k].second;
  return ord;
}

void CellGrid::build(HugeVec<Particle> &p)
{
  const int n = int(p.size());
  int izmax = 0;
  for (auto &a : p) {
    coords_of(a.x, a.y, a.z, &a.ix, &a.iy, &a.iz);
    izmax = std::max(izmax, a.iz);
  }
  nz = 0;
  head.clear();
  CellTiles old;
  grow(izmax + 2, p, &old);
  for (int i = 0; i < n; ++i) {
    const Particle &a = p[size_t(i)];
    insert(p.data(), i, cell_of(a.ix, a.iy, a.iz));
  }
}

void CellGrid::relink(HugeVec<Particle> &p)
{
  std::fill(head.begin(), head.end(), -1);
  for (int k = int(p.size()) - 1; k >= 0; --k) insert(p.data(), k, p[size_t(k)].cell);
}

int CellGrid::renumber(const CellTiles &old, int c) const
{
  if (c < 0) return c;
  int ix, iy, jz;
  old.coords(c, &ix, &iy, &jz);
  return tiles.cell_of(ix, iy, jz);
}

bool CellGrid::grow(int iz, HugeVec<Particle> &p, CellTiles *old)
{
  if (iz < nz) return false;
  const int nn = std::max(iz + 1, nz + nz / 4 + 4);
  *old = tiles;
  tiles = CellTiles(nx, ny, nn + 1);
  HugeVec<int32_t> h(tiles.ncells(), -1);
  const bool renumbered = !head.empty();
  if (renumbered) {
    for (int jz = -1; jz < nz; ++jz)
      for (int iy = -1; iy <= ny; ++iy)
        for (int ix = -1; ix <= nx; ++ix)
          h[size_t(tiles.cell_of(ix, iy, jz))] = head[size_t(old->cell_of(ix, iy, jz))];
    for (auto &a : p) a.cell = tiles.cell_of(a.ix, a.iy, a.iz);
  }
  nz = nn;
  head.swap(h);
  return renumbered;
}

}    // namespace granvib::edmd
