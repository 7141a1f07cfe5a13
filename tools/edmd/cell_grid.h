// GRANVIB EDMD: the cell grid: cell lists over the padded grid of CellTiles (build, insert,
// remove, growth upwards, the cell order particles are numbered in), the gather of a cell's
// members for a neighbour scan, and the prefetches of cell heads and first members.
#ifndef GRANVIB_EDMD_CELL_GRID_H
#define GRANVIB_EDMD_CELL_GRID_H

#include "cell_tiles.h"
#include "records.h"
#include "scene.h"

#include <vector>

namespace granvib::edmd {

class CellGrid {
public:
  // padded grid (CellTiles): columns -1 .. nx, rows -1 .. ny, layers -1 .. nz - 1 (the
  // padding is empty, and the top layer nz - 1 is kept empty), so every 27-cell neighbourhood
  // exists
  CellTiles tiles;
  // cell lists: head over the padded grid, the (only) link in the particle's hot line (a
  // neighbour scan reads that line anyway)
  HugeVec<int32_t> head;
  int nx = 1, ny = 1, nz = 1;
  double cx = 1, cy = 1, cz = 1, x0 = 0, y0 = 0, z0 = 0;
  // periodic in x and y ([system] geometry = "periodic"): the box [x0, x0 + lx) x [y0, y0 + ly),
  // nx, ny >= 3 columns and rows; a particle leaving the outer column enters the opposite one
  // (Engine::apply_cell moves it by one box length), and a neighbourhood wraps around
  // (each_image_neighbour). The padding stays empty.
  bool periodic = false;
  double lx = 0, ly = 0;

  // cells over the square [-R, R]^2 (or the periodic box) and z from below the lowest base
  // position; no layers yet
  void setup(const Scene &s);

  int cell_of(int ix, int iy, int iz) const { return tiles.cell_of(ix, iy, iz); }
  size_t ncells() const { return tiles.ncells(); }
  int face_offset(int c, int face) const { return tiles.face_offset(c, face); }
  // a cell inside the grid, below its (empty) top layer: its 27 neighbours exist
  bool in_grid(int c) const;
  // the cell coordinates of a point (x and y clamped into the grid, z >= 0)
  void coords_of(double x, double y, double z, int *ix, int *iy, int *iz) const;
  // the key of the cell order in which particles are numbered (rows along x, then y, then z:
  // the numbering does not depend on the tiling)
  int64_t order_key(const Particle &a) const
  {
    return (int64_t(a.iz) * (ny + 2) + a.iy) * (nx + 2) + a.ix;
  }
  // the particles' indices in cell order (ties in index order, as a stable sort gives)
  std::vector<int> order(const HugeVec<Particle> &p) const;

  // every particle's cell coordinates from its position, and the lists (the grid grown to fit)
  void build(HugeVec<Particle> &p);
  // the lists again from the particles' cells (after a renumbering)
  void relink(HugeVec<Particle> &p);
  // make layer iz exist (and a spare one above). Returns true when cells were renumbered
  // (layers are innermost in the cell index: more layers re-lay the heads out and renumber the
  // particles' cells; *old receives the former tiling, for the other holders of cell indices)
  bool grow(int iz, HugeVec<Particle> &p, CellTiles *old);
  // cell c of the tiling `old` in the current tiling
  int renumber(const CellTiles &old, int c) const;

  void insert(Particle *p, int i, int c)
  {
    Particle &a = p[i];
    a.cell = c;
    a.next = head[size_t(c)];
    head[size_t(c)] = i;
  }
  // Singly linked cell lists: a removal walks the cell's list from its head (a cell holds ~1
  // particle, and at prefetch depth 2 its first member's line is prefetched: the crossing's scan
  // neighbourhood includes the old cell). As fast as a back-link array, one array and two writes
  // per move fewer.
  void remove(Particle *p, int i)
  {
    const int nx_ = p[i].next;
    int32_t *link = &head[size_t(p[i].cell)];
    while (*link != i) link = &p[size_t(*link)].next;
    *link = nx_;
  }

  // Periodic box: the particle's cell is in an outer column or row, so that its neighbourhood
  // wraps (elsewhere the scans read the particles themselves, as in the cylinder)
  bool at_side(const Particle &a) const
  {
    return a.ix == 0 || a.iy == 0 || a.ix == nx - 1 || a.iy == ny - 1;
  }
  // Periodic box: f(cell, sx, sy) for the 27 cells around (ix, iy, iz) in scan order (z, y, x),
  // with the shift (sx, sy) that moves a member of that cell to its image next to (ix, iy)
  // (0, or one box length across the boundary). nx, ny >= 3: each cell appears once.
  template <class F> void each_image_neighbour(int ix, int iy, int iz, F &&f) const
  {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) image_cell(ix + dx, iy + dy, iz + dz, f);
  }
  // the 9 cells of the plane one step beyond face 0..5 of the cell (ix, iy, iz) a particle has
  // just entered across that face, as CellTiles::each_in_plane
  template <class F> void each_image_in_plane(int ix, int iy, int iz, int face, F &&f) const
  {
    const int ax = face >> 1, step = face & 1 ? 1 : -1;    // axis 0 x, 1 y, 2 z
    for (int u = -1; u <= 1; ++u)
      for (int v = -1; v <= 1; ++v) {
        // scan order (z, y, x): the two free axes, the slower one outer
        const int jx = ax == 0 ? ix + step : ix + v;
        const int jy = ax == 1 ? iy + step : ax == 0 ? iy + v : iy + u;
        const int jz = ax == 2 ? iz + step : iz + u;
        image_cell(jx, jy, jz, f);
      }
  }

  // Appends the members of cell c to idx[n ...] and returns the new count. The first member
  // without a branch (most cells hold 0 or 1 particle): written always, counted if present (sign
  // masks, so that the compiler does not turn the selections into branches); the loop runs only
  // for the second and further members. Writes one entry beyond the count.
  int gather(const Particle *pp, int c, int32_t *idx, int n) const
  {
    const int h = head[size_t(c)], none = h >> 31;    // -1 for an empty cell, else 0
    idx[n] = h;
    n += 1 + none;
    for (int k = pp[h & ~none].next | none; k >= 0; k = pp[k].next) idx[n++] = k;
    return n;
  }

  // the cell heads around cell c: in each of its 3 layers the 3 x 3 columns lie in 1 - 4 tiles,
  // each holding the heads of one corner column
  void prefetch_heads(int c) const
  {
    const int sz = tiles.layer, xm = tiles.xstep(c, -1), xp = tiles.xstep(c, 1);
    const int ym = tiles.ystep(c, -1), yp = tiles.ystep(c, 1);
    for (int dz = -sz; dz <= sz; dz += sz) {
      const int32_t *h = &head[size_t(c + dz)];
      prefetch(h + ym + xm);
      prefetch(h + ym + xp);
      prefetch(h + yp + xm);
      prefetch(h + yp + xp);
    }
  }
  template <class F> void image_cell(int jx, int jy, int jz, F &f) const
  {
    double sx = 0.0, sy = 0.0;
    if (jx < 0) jx += nx, sx = -lx;
    else if (jx >= nx) jx -= nx, sx = lx;
    if (jy < 0) jy += ny, sy = -ly;
    else if (jy >= ny) jy -= ny, sy = ly;
    f(cell_of(jx, jy, jz), sx, sy);
  }
  // the first member of each of the 27 cells around c (an empty cell prefetches particle 0)
  void prefetch_members(const Particle *pp, int c) const
  {
    const int32_t *hd = head.data();
    tiles.each_neighbour(c, [&](int k) {
      const int h = hd[k], m = h & ~(h >> 31);
      prefetch(&pp[size_t(m)]);    // its list link is in that line
    });
  }
};

}    // namespace granvib::edmd

#endif
