// Visits every particle j in the cells around a point ((2 reach_x + 1) along x times
// (2 reach_yz + 1) across), with the separation r = x_point - x_j formed from cell-relative
// coordinates (see cell_grid.h).
//
// Each cell table is the exclusive prefix of its group's cell occupancy (ncells + 1
// entries): the group's particles of cells a..b are the contiguous range
// [table[a], table[b + 1]).
// Along a non-periodic x axis the 2 reach_x + 1 cells of one (y, z) row are visited as one range
// (as DualSPHysics does), j's own x cell read from its record. Periodic axes wrap the cell
// index; the geometric offset stays the unwrapped one, so a pair across a periodic face
// gets its true short separation.
//
// The particles are sorted by (group, cell): first the non-fluid particles (boundary and
// Lennard-Jones walls) cell by cell, then the fluid cell by cell, as DualSPHysics keeps
// them (Dominguez, Crespo & Gomez-Gesteira 2013, Comput. Phys. Commun. 184:617).
// cell_start holds two tables, one per group, sharing the entry between them (2 ncells + 1
// entries, group_cell_key below). A loop over the neighbours of a boundary particle or of a
// probe, which needs the fluid alone, walks the fluid table only (Among::fluid): a wall
// without fluid around visits no candidate, and a warp of wall particles no longer walks
// its wall neighbours to discard them. A fluid particle walks both tables (Among::all),
// the same candidates as one table of all particles, in one more range per row.
//
// The stencil is trimmed to the point's support sphere (radius g.support): a row whose
// (y, z) slab lies farther than the support from the point is skipped, and each row's x
// range keeps only the cells that the sphere's chord through the slab reaches. In 3D with
// cells of 2h this visits 165 h^3 instead of 216 h^3 (76 % of the candidates, 8.1 rows
// instead of 9, a Monte Carlo over the point's place in its cell); every candidate left
// out lies outside the support (its sorted cell does, as for the untrimmed stencil), so
// the sums are unchanged.
#pragma once

#include "neighbours/cell_grid.h"

namespace hydrosph {

enum class Among : uint32_t { all = 0, fluid = 1 };  // the first table walked (0 non-fluid, 1 fluid)

// The sort key of a particle in cell `cell`: its group's table offset plus its cell.
HYDROSPH_HD uint32_t group_cell_key(uint32_t cell, bool fluid, uint32_t ncells) { return fluid ? ncells + cell : cell; }

// RX, R = the grid's reach along x and across as constants (below), so that the compiler
// unrolls the row loops.
template <int RX, int R, class Visit>
HYDROSPH_HD void for_each_neighbour_within(const CellGrid& g, const uint32_t* __restrict__ cell_start,
                                           const float4v* __restrict__ poscell, const float4v& p,
                                           Among among, Visit& visit) {
  const uint32_t t0 = uint32_t(among);
  int cx, cy, cz;
  g.coords(float_as_uint(p.w), cx, cy, cz);
  const int ylo = g.active[1] ? -R : 0, yhi = g.active[1] ? R : 0;
  const float s2 = g.support * g.support, inv_csx = 1.f / g.cs[0];
  for (int dz = -R; dz <= R; ++dz) {
    int z = cz + dz;
    if (z < 0 || z >= g.n[2]) {
      if (!g.periodic[2] || g.n[2] < 2 * R + 1) continue;
      z = (z + g.n[2]) % g.n[2];
    }
    // the point's distance along z to the slab of rows dz: [dz cs, (dz + 1) cs) in the
    // frame of the point's cell
    const float oz = float(dz) * g.cs[2];
    const float ez = fmaxf(0.f, fmaxf(oz - p.z, p.z - oz - g.cs[2]));
    for (int dy = ylo; dy <= yhi; ++dy) {
      int y = cy + dy;
      if (y < 0 || y >= g.n[1]) {
        if (!g.periodic[1] || g.n[1] < 2 * R + 1) continue;
        y = (y + g.n[1]) % g.n[1];
      }
      const float oy = float(dy) * g.cs[1];
      const float ey = fmaxf(0.f, fmaxf(oy - p.y, p.y - oy - g.cs[1]));
      const float d2 = ey * ey + ez * ez;
      if (d2 >= s2) continue;  // the whole row is outside the support
      // the x cells (relative to the point's) that the chord of half-length ext reaches
      const float ext = sqrtf(s2 - d2);
      const int lo = int(fmaxf(float(-RX), floorf((p.x - ext) * inv_csx)));
      const int hi = int(fminf(float(RX), floorf((p.x + ext) * inv_csx)));
      const uint32_t row = g.index(0, y, z);
      if (!g.periodic[0]) {
        const int x0 = cx + lo > 0 ? cx + lo : 0;
        const int x1 = cx + hi < g.n[0] ? cx + hi : g.n[0] - 1;
        if (x1 < x0) continue;
        // Per candidate only what depends on j (most candidates fall outside the support,
        // so this loop's few instructions are a large part of the force kernel): the row
        // offsets are taken off p once, and j's x cell offset dx (|dx| <= reach) becomes a
        // float by the exponent trick: the bits 0x4B400000 + dx are the float
        // 1.5 * 2^23 + dx exactly, so one integer add and one float subtraction replace
        // the slower int-to-float conversion.
        const float py = p.y - oy, pz = p.z - oz;
        const uint32_t bias = row + uint32_t(cx) - 0x4B400000u;
        for (uint32_t t = t0; t < 2; ++t) {
          const uint32_t* cs = cell_start + t * g.ncells;
          const uint32_t e = cs[row + uint32_t(x1) + 1];
          for (uint32_t j = cs[row + uint32_t(x0)]; j < e; ++j) {
            const float4v q = load_ro(poscell + j);
            const float dx = uint_as_float(float_as_uint(q.w) - bias) - 12582912.f;
            visit(j, p.x - q.x - dx * g.cs[0], py - q.y, pz - q.z);
          }
        }
      } else {
        for (int dx = -RX; dx <= RX; ++dx) {
          if (dx < lo || dx > hi || (g.n[0] < 2 * RX + 1 && dx != 0)) continue;
          const uint32_t c = row + uint32_t((cx + dx + g.n[0]) % g.n[0]);
          const float ox = float(dx) * g.cs[0];
          for (uint32_t t = t0; t < 2; ++t) {
            const uint32_t* cs = cell_start + t * g.ncells;
            const uint32_t e = cs[c + 1];
            for (uint32_t j = cs[c]; j < e; ++j) {
              const float4v q = load_ro(poscell + j);
              visit(j, p.x - q.x - ox, p.y - q.y - oy, p.z - q.z - oz);
            }
          }
        }
      }
    }
  }
}

template <class Visit>
HYDROSPH_HD void for_each_neighbour(const CellGrid& g, const uint32_t* __restrict__ cell_start,
                                    const float4v* __restrict__ poscell, const float4v& p, Among among,
                                    Visit&& visit) {
  // The reaches are 1 or 2 (grid_setup.h); as constants they let the compiler unroll the
  // row loops (measured: docs/benchmarks.md).
  if (g.reach == 1) {
    for_each_neighbour_within<1, 1>(g, cell_start, poscell, p, among, visit);
  } else if (g.reach_yz == 1) {
    for_each_neighbour_within<2, 1>(g, cell_start, poscell, p, among, visit);
  } else {
    for_each_neighbour_within<2, 2>(g, cell_start, poscell, p, among, visit);
  }
}

// Fills cell_start from the sorted keys (nkeys = 2 ncells of group_cell_key): thread i
// writes the starts of the keys between the previous particle's (exclusive) and its own
// (inclusive); the last particle also closes the table. Total work O(N + nkeys), no atomics.
struct CellStartFill {
  const uint32_t* keys;
  uint32_t* cell_start;
  uint32_t n, nkeys;
  HYDROSPH_HD void operator()(uint32_t i) const {
    const uint32_t k = keys[i];
    const uint32_t prev = i == 0 ? 0 : keys[i - 1] + 1;
    for (uint32_t c = prev; c <= k; ++c) cell_start[c] = i;
    if (i == n - 1)
      for (uint32_t c = k + 1; c <= nkeys; ++c) cell_start[c] = n;
  }
};

}  // namespace hydrosph
