// GRANVIB EDMD: the index of a cell of the padded cell grid, with the cell heads in tiles.
//
// The grid has columns -1 .. nx, rows -1 .. ny and layers -1, 0, 1, ... (the padding is empty).
// The heads lie in tiles of 4 x 4 columns, one 64-byte line of int32 each (x fastest in a tile,
// then y): a 27-cell neighbourhood reads 6 - 12 lines of heads (6.75 on average) instead of the
// 9 - 18 (10.1) of rows along x. The layers of a tile are consecutive lines (a stack; stacks
// x-major, then y), so the three layers of a neighbourhood are adjacent lines, which memory
// delivers at about the cost of one (doc/performance.md); the grid grows upwards by
// re-laying the stacks out (Engine::grow_z). The step to a neighbour along x or y depends on
// where the cell lies in its tile (xstep, ystep); along z it is one line (layer). A stack holds
// one layer more than the grid (empty: the top layer's neighbours above exist), and one more
// where its stride would be a multiple of 4 kB (the x neighbours' lines would fall into the same
// L1 sets).
#ifndef GRANVIB_EDMD_CELL_TILES_H
#define GRANVIB_EDMD_CELL_TILES_H

#include <cstddef>

namespace granvib::edmd {

struct CellTiles {
  static constexpr int kBits = 2, kTile = 1 << kBits, kCells = kTile * kTile;
  static constexpr int layer = kCells;    // index stride of one layer
  int ntx = 1, nty = 1;                   // tiles per row, rows of tiles (padding included)
  int stack = 2 * kCells;                 // index stride of one stack of tiles

  CellTiles() = default;
  // nlayers: the grid's layers, padding included
  CellTiles(int nx, int ny, int nlayers)
      : ntx((nx + 2 + kTile - 1) / kTile), nty((ny + 2 + kTile - 1) / kTile),
        stack((nlayers + 1 + ((nlayers + 1) % 64 == 0)) * kCells)
  {
  }
  // cell (ix, iy, iz), each from -1 (padding)
  int cell_of(int ix, int iy, int iz) const
  {
    const int X = ix + 1, Y = iy + 1, Z = iz + 1;
    return ((Y >> kBits) * ntx + (X >> kBits)) * stack + Z * kCells + (Y & (kTile - 1)) * kTile +
           (X & (kTile - 1));
  }
  // the inverse of cell_of (iz >= the grid's layers for the spare lines of a stack)
  void coords(int c, int *ix, int *iy, int *iz) const
  {
    const int in = c % kCells, t = c / stack;
    *ix = (t % ntx) * kTile + in % kTile - 1;
    *iy = (t / ntx) * kTile + in / kTile - 1;
    *iz = c % stack / kCells - 1;
  }
  size_t ncells() const { return size_t(stack) * size_t(ntx) * size_t(nty); }
  // index step to the neighbour of cell c at x + d or y + d (d = -1 or 1)
  int xstep(int c, int d) const
  {
    const int x = c & (kTile - 1);
    return d > 0 ? (x == kTile - 1 ? stack - (kTile - 1) : 1)
                 : (x == 0 ? -(stack - (kTile - 1)) : -1);
  }
  int ystep(int c, int d) const
  {
    const int y = (c >> kBits) & (kTile - 1), row = ntx * stack;
    return d > 0 ? (y == kTile - 1 ? row - (kTile - 1) * kTile : kTile)
                 : (y == 0 ? -(row - (kTile - 1) * kTile) : -kTile);
  }
  // index step from cell c across face 0..5 (-x, +x, -y, +y, -z, +z)
  int face_offset(int c, int face) const
  {
    return face < 2   ? xstep(c, 2 * face - 1)
           : face < 4 ? ystep(c, 2 * face - 5)
                      : (2 * face - 9) * layer;
  }
  // f(k) for the 27 cells k around cell c (c included), in scan order: layers z - 1, z, z + 1,
  // in each the rows y - 1, y, y + 1, in each x - 1, x, x + 1. (The steps are copied into locals
  // first: f's stores of int32 may alias this object's ints, which gcc would reload each time.)
  template <class F> void each_neighbour(int c, F &&f) const
  {
    const int lz = layer, xm = xstep(c, -1), xp = xstep(c, 1), ym = ystep(c, -1), yp = ystep(c, 1);
    const auto row = [&](int r) {
      f(r + xm);
      f(r);
      f(r + xp);
    };
    for (int l = c - lz; l <= c + lz; l += lz) {
      row(l + ym);
      row(l);
      row(l + yp);
    }
  }
  // f(k) for the 9 cells k of the plane one step beyond face 0..5 of cell c (the cells that
  // become adjacent when a particle enters c across that face), in scan order (z, y, x)
  template <class F> void each_in_plane(int c, int face, F &&f) const
  {
    const int lz = layer, c1 = c + face_offset(c, face);
    const int ym = ystep(c1, -1), yp = ystep(c1, 1);
    if (face < 2) {    // x face: 9 single cells, (z, y)
      for (int l = c1 - lz; l <= c1 + lz; l += lz) {
        f(l + ym);
        f(l);
        f(l + yp);
      }
      return;
    }
    // y face: 3 rows along x at z - 1, z, z + 1; z face: 3 rows along x at y - 1, y, y + 1
    const int xm = xstep(c1, -1), xp = xstep(c1, 1);
    const int om = face < 4 ? -lz : ym, op = face < 4 ? lz : yp;
    const auto row = [&](int r) {
      f(r + xm);
      f(r);
      f(r + xp);
    };
    row(c1 + om);
    row(c1);
    row(c1 + op);
  }
};

}    // namespace granvib::edmd

#endif
