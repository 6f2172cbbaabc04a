// Visits every particle j in the (2 reach + 1)^d cells around a point, with the separation
// r = x_point - x_j formed from cell-relative coordinates (see cell_grid.h).
//
// cell_start is the exclusive prefix of cell occupancy (ncells + 1 entries): the
// particles of cells a..b are the contiguous range [cell_start[a], cell_start[b + 1]).
// Along a non-periodic x axis the 2 reach + 1 cells of one (y, z) row are visited as one range
// (as DualSPHysics does), j's own x cell read from its record. Periodic axes wrap the cell
// index; the geometric offset stays the unwrapped one, so a pair across a periodic face
// gets its true short separation.
#pragma once

#include "neighbours/cell_grid.h"

namespace hydrosph {

template <class Visit>
HYDROSPH_HD void for_each_neighbour(const CellGrid& g, const uint32_t* __restrict__ cell_start,
                                    const float4v* __restrict__ poscell, const float4v& p,
                                    Visit&& visit) {
  int cx, cy, cz;
  g.coords(float_as_uint(p.w), cx, cy, cz);
  const int R = g.reach;
  const int ylo = g.active[1] ? -R : 0, yhi = g.active[1] ? R : 0;
  for (int dz = -R; dz <= R; ++dz) {
    int z = cz + dz;
    if (z < 0 || z >= g.n[2]) {
      if (!g.periodic[2] || g.n[2] < 2 * R + 1) continue;
      z = (z + g.n[2]) % g.n[2];
    }
    for (int dy = ylo; dy <= yhi; ++dy) {
      int y = cy + dy;
      if (y < 0 || y >= g.n[1]) {
        if (!g.periodic[1] || g.n[1] < 2 * R + 1) continue;
        y = (y + g.n[1]) % g.n[1];
      }
      const float oy = float(dy) * g.cs[1], oz = float(dz) * g.cs[2];
      const uint32_t row = g.index(0, y, z);
      if (!g.periodic[0]) {
        const int x0 = cx - R > 0 ? cx - R : 0;
        const int x1 = cx + R < g.n[0] ? cx + R : g.n[0] - 1;
        const uint32_t e = cell_start[row + uint32_t(x1) + 1];
        for (uint32_t j = cell_start[row + uint32_t(x0)]; j < e; ++j) {
          const float4v q = load_ro(poscell + j);
          const int dx = int(float_as_uint(q.w) - row) - cx;
          visit(j, p.x - q.x - float(dx) * g.cs[0], p.y - q.y - oy, p.z - q.z - oz);
        }
      } else {
        for (int dx = -R; dx <= R; ++dx) {
          if (g.n[0] < 2 * R + 1 && dx != 0) continue;
          const uint32_t c = row + uint32_t((cx + dx + g.n[0]) % g.n[0]);
          const float ox = float(dx) * g.cs[0];
          const uint32_t e = cell_start[c + 1];
          for (uint32_t j = cell_start[c]; j < e; ++j) {
            const float4v q = load_ro(poscell + j);
            visit(j, p.x - q.x - ox, p.y - q.y - oy, p.z - q.z - oz);
          }
        }
      }
    }
  }
}

// Fills cell_start from the sorted cell keys: thread i writes the starts of the cells
// between the previous particle's cell (exclusive) and its own (inclusive); the last
// particle also closes the table. Total work O(N + ncells), no atomics.
struct CellStartFill {
  const uint32_t* keys;
  uint32_t* cell_start;
  uint32_t n, ncells;
  HYDROSPH_HD void operator()(uint32_t i) const {
    const uint32_t k = keys[i];
    const uint32_t prev = i == 0 ? 0 : keys[i - 1] + 1;
    for (uint32_t c = prev; c <= k; ++c) cell_start[c] = i;
    if (i == n - 1)
      for (uint32_t c = k + 1; c <= ncells; ++c) cell_start[c] = n;
  }
};

}  // namespace hydrosph
