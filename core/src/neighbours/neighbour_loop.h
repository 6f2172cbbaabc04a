// Visits every particle j in the cells around a point ((2 reach_x + 1) along x times
// (2 reach_yz + 1) across), with the separation r = x_point - x_j formed from cell-relative
// coordinates (see cell_grid.h).
//
// cell_start is the exclusive prefix of cell occupancy (ncells + 1 entries): the
// particles of cells a..b are the contiguous range [cell_start[a], cell_start[b + 1]).
// Along a non-periodic x axis the 2 reach_x + 1 cells of one (y, z) row are visited as one range
// (as DualSPHysics does), j's own x cell read from its record. Periodic axes wrap the cell
// index; the geometric offset stays the unwrapped one, so a pair across a periodic face
// gets its true short separation.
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

// RX, R = the grid's reach along x and across as constants (below), so that the compiler
// unrolls the row loops.
template <int RX, int R, class Visit>
HYDROSPH_HD void for_each_neighbour_within(const CellGrid& g, const uint32_t* __restrict__ cell_start,
                                           const float4v* __restrict__ poscell, const float4v& p,
                                           Visit& visit) {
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
        const uint32_t e = cell_start[row + uint32_t(x1) + 1];
        // Per candidate only what depends on j (most candidates fall outside the support,
        // so this loop's few instructions are a large part of the force kernel): the row
        // offsets are taken off p once, and j's x cell offset dx (|dx| <= reach) becomes a
        // float by the exponent trick: the bits 0x4B400000 + dx are the float
        // 1.5 * 2^23 + dx exactly, so one integer add and one float subtraction replace
        // the slower int-to-float conversion.
        const float py = p.y - oy, pz = p.z - oz;
        const uint32_t bias = row + uint32_t(cx) - 0x4B400000u;
        for (uint32_t j = cell_start[row + uint32_t(x0)]; j < e; ++j) {
          const float4v q = load_ro(poscell + j);
          const float dx = uint_as_float(float_as_uint(q.w) - bias) - 12582912.f;
          visit(j, p.x - q.x - dx * g.cs[0], py - q.y, pz - q.z);
        }
      } else {
        for (int dx = -RX; dx <= RX; ++dx) {
          if (dx < lo || dx > hi || (g.n[0] < 2 * RX + 1 && dx != 0)) continue;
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

template <class Visit>
HYDROSPH_HD void for_each_neighbour(const CellGrid& g, const uint32_t* __restrict__ cell_start,
                                    const float4v* __restrict__ poscell, const float4v& p,
                                    Visit&& visit) {
  // The reaches are 1 or 2 (grid_setup.h); as constants they let the compiler unroll the
  // row loops (measured: docs/benchmarks.md).
  if (g.reach == 1) {
    for_each_neighbour_within<1, 1>(g, cell_start, poscell, p, visit);
  } else if (g.reach_yz == 1) {
    for_each_neighbour_within<2, 1>(g, cell_start, poscell, p, visit);
  } else {
    for_each_neighbour_within<2, 2>(g, cell_start, poscell, p, visit);
  }
}

// Whether any cell of the whole stencil around p (the cells for_each_neighbour_within may
// visit, a superset of the trimmed ones) has its flag set; periodic axes wrap as there.
template <int RX, int R>
HYDROSPH_HD bool any_cell_flagged_within(const CellGrid& g, const uint8_t* __restrict__ flags, const float4v& p) {
  int c[3];
  g.coords(float_as_uint(p.w), c[0], c[1], c[2]);
  const int reach[3] = {RX, g.active[1] ? R : 0, R};
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = c[a] - reach[a];
    hi[a] = c[a] + reach[a];
    if (!g.periodic[a] || g.n[a] < 2 * reach[a] + 1) {  // clamped (a short periodic axis: its cells)
      lo[a] = lo[a] < 0 ? 0 : lo[a];
      hi[a] = hi[a] >= g.n[a] ? g.n[a] - 1 : hi[a];
    }
  }
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x)
        if (flags[g.index((x + g.n[0]) % g.n[0], (y + g.n[1]) % g.n[1], (z + g.n[2]) % g.n[2])]) return true;
  return false;
}

HYDROSPH_HD bool any_cell_flagged(const CellGrid& g, const uint8_t* __restrict__ flags, const float4v& p) {
  if (g.reach == 1) return any_cell_flagged_within<1, 1>(g, flags, p);
  if (g.reach_yz == 1) return any_cell_flagged_within<2, 1>(g, flags, p);
  return any_cell_flagged_within<2, 2>(g, flags, p);
}

// flags[c] = 1 where cell c holds a particle of kind `kind` (one thread per cell, over its
// range of the sorted particles).
struct CellsHoldingKind {
  const uint32_t* cell_start;
  const uint8_t* kinds;
  uint8_t kind;
  uint8_t* flags;
  HYDROSPH_HD void operator()(uint32_t c) const {
    uint8_t any = 0;
    for (uint32_t j = cell_start[c]; j < cell_start[c + 1] && !any; ++j) any = kinds[j] == kind;
    flags[c] = any;
  }
};

// The number of the n sorted keys below c (strict = true) or not above c: the lower or
// upper bound, by binary search.
HYDROSPH_HD uint32_t count_sorted_keys_before(const uint32_t* keys, uint32_t n, uint32_t c, bool strict) {
  uint32_t lo = 0, hi = n;
  while (lo < hi) {
    const uint32_t mid = lo + (hi - lo) / 2;
    if (strict ? keys[mid] < c : keys[mid] <= c)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

// cell_start[c] = the first of the n sorted keys that is >= c (a lower bound by binary
// search; one thread per entry, c = 0..ncells): the exclusive prefix of the cell
// occupancy. Each entry costs O(log n) and none waits on another: the per-particle fill
// this replaces (each particle writing the starts of the empty cells before its own) left
// every run of empty cells to one thread, and the 1 M SPHERIC 2 case has 106,807 empty
// cells above its walls in one run at the end of the table.
struct CellStartSearch {
  const uint32_t* keys;
  uint32_t n;
  uint32_t* cell_start;
  HYDROSPH_HD void operator()(uint32_t c) const { cell_start[c] = count_sorted_keys_before(keys, n, c, true); }
};

// Two key-sorted runs of (key, value) pairs, a then b, merged into out, one item per pair
// (items 0..na+nb-1): pair i of a lands at i + (keys of b below its key), pair j of b at
// j + (keys of a not above its key), so on equal keys a's pairs come first and each run
// keeps its order, which is the order a stable sort of a followed by b gives. Every
// position is computed independently (O(log) each, no temporary storage), and the same
// code runs on both backends.
struct MergeSortedRuns {
  const uint32_t *keys_a, *vals_a;
  uint32_t na;
  const uint32_t *keys_b, *vals_b;
  uint32_t nb;
  uint32_t *keys_out, *vals_out;
  HYDROSPH_HD void operator()(uint32_t t) const {
    const bool in_a = t < na;
    const uint32_t i = in_a ? t : t - na;
    const uint32_t key = in_a ? keys_a[i] : keys_b[i];
    const uint32_t at = i + (in_a ? count_sorted_keys_before(keys_b, nb, key, true)
                                  : count_sorted_keys_before(keys_a, na, key, false));
    keys_out[at] = key;
    vals_out[at] = in_a ? vals_a[i] : vals_b[i];
  }
};

}  // namespace hydrosph
