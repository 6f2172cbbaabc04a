// Domain decomposition: a cell-to-rank map over the solver's cell grid, and the device
// records and functors that move particles between ranks.
//
// The owner of each cell comes from the case (/decomposition, docs/formats.md: a block
// grid painted with ranks) or, without it, from slabs of cell layers along the longest
// non-periodic axis balanced by particle count (the report's multi-GPU split). Both are
// the same per-cell owner table, so there is one exchange path.
//
// Every rank keeps the whole cell grid (its table is small next to the particles) but
// holds only the particles of its cells and, as halo rows, copies of the particles of
// other ranks' cells within `halo` cells (Chebyshev distance, wrapping along periodic
// axes) of one of its own: enough for every pair of an owned particle (halo = the stencil
// reach; twice that when the SPS stress or the no-slip wall velocity of a halo row is
// itself a neighbour sum). Halo rows are neighbours only: not integrated, rebuilt every
// step. The ranks that need a cell are precomputed once on the host as a 64-bit mask per
// cell (so at most 64 ranks) and uploaded; selection, compaction and packing run on the
// device.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "hydrosph/case.h"
#include "neighbours/cell_grid.h"

namespace hydrosph {

constexpr int kMaxRanks = 64;  // bits of the per-cell mask of the ranks that need a cell

struct Decomposition {
  int ranks = 1;
  int halo = 1;                     // halo cells around an owned cell
  std::vector<uint8_t> owner;       // per cell: the rank that integrates its particles
  std::vector<uint64_t> needed_by;  // per cell: other ranks owning a cell within `halo` of it
  // Ranks that share halo cells with rank r, ascending (the relation is symmetric).
  std::vector<int> neighbours(int r) const {
    uint64_t m = 0;
    for (size_t c = 0; c < owner.size(); ++c)
      if (owner[c] == r) m |= needed_by[c];
    std::vector<int> v;
    for (int q = 0; q < ranks; ++q)
      if ((m >> q) & 1u) v.push_back(q);
    return v;
  }
};

// The cell of a position, as the device bins it (wrapped along periodic axes, clamped).
inline uint32_t cell_of(const CellGrid& g, double x, double y, double z) {
  double3v p{x, y, z};
  bool outside;
  return float_as_uint(g.locate(p, outside).w);
}

// Particles of the case in each cell.
inline std::vector<size_t> case_cell_counts(const Case& c, const CellGrid& g) {
  std::vector<size_t> count(g.ncells, 0);
  const auto& x = c.particles.position;
  for (size_t i = 0; i < c.particles.size(); ++i) ++count[cell_of(g, x[3 * i], x[3 * i + 1], x[3 * i + 2])];
  return count;
}

// Without /decomposition: the longest non-periodic active axis, its layers cut so that
// each rank holds about the same number of particles of the case. Throws InputError when
// a slab would be narrower than the halo (it would be all halo).
inline std::vector<uint8_t> slab_owners(const Case& c, const CellGrid& g, int ranks, int halo) {
  int axis = 0;
  double best = -1;
  for (int a = 0; a < 3; ++a)
    if (g.active[a] && !g.periodic[a] && g.length[a] > best) {
      best = g.length[a];
      axis = a;
    }
  if (best < 0) throw InputError("mpi: every axis is periodic; the slab decomposition needs a non-periodic one");
  const int n = g.n[axis];
  const std::vector<size_t> per_cell = case_cell_counts(c, g);
  std::vector<size_t> count(size_t(n), 0);
  for (uint32_t cell = 0; cell < g.ncells; ++cell) {
    int k[3];
    g.coords(cell, k[0], k[1], k[2]);
    count[size_t(k[axis])] += per_cell[cell];
  }
  const double total = double(c.particles.size());
  std::vector<int> first(size_t(ranks) + 1, n);  // first cell layer of each rank
  first[0] = 0;
  double run = 0;
  int r = 1;
  for (int l = 0; l < n && r < ranks; ++l) {
    run += count[size_t(l)];
    // cut after layer l once this rank has its share, leaving >= halo layers per rank
    while (r < ranks && run >= total * r / ranks && l + 1 - first[size_t(r) - 1] >= halo) {
      first[size_t(r)] = l + 1;
      ++r;
    }
  }
  for (int q = 0; q < ranks; ++q)
    if (first[size_t(q) + 1] - first[size_t(q)] < halo)
      throw InputError("mpi: " + std::to_string(ranks) + " ranks cut the " + std::to_string(n) +
                       " cell layers along axis " + std::to_string(axis) + " into slabs narrower than the " +
                       std::to_string(halo) + " halo layers a slab needs; use fewer ranks");
  std::vector<uint8_t> owner(g.ncells);
  for (uint32_t cell = 0; cell < g.ncells; ++cell) {
    int k[3];
    g.coords(cell, k[0], k[1], k[2]);
    owner[cell] = uint8_t(std::upper_bound(first.begin(), first.end(), k[axis]) - first.begin() - 1);
  }
  return owner;
}

// With /decomposition: cell i along axis a (of n_a cells) takes block
// floor((i + 1/2) B_a / n_a) of the B_a blocks, the block that holds its centre on a block
// grid laid uniformly over the cell grid (so B_a = n_a is the cell-to-rank map itself).
// `where` names the dataset for the message of a rank left without cells.
inline std::vector<uint8_t> map_owners(const CaseDecomposition& d, const CellGrid& g, const std::string& where) {
  std::vector<uint8_t> owner(g.ncells);
  std::vector<size_t> cells(size_t(d.ranks), 0);
  for (uint32_t cell = 0; cell < g.ncells; ++cell) {
    int k[3];
    size_t b[3];
    g.coords(cell, k[0], k[1], k[2]);
    for (int a = 0; a < 3; ++a) b[a] = size_t((2 * int64_t(k[a]) + 1) * int64_t(d.blocks[a]) / (2 * int64_t(g.n[a])));
    const int r = d.cell_rank[b[0] + size_t(d.blocks[0]) * (b[1] + size_t(d.blocks[1]) * b[2])];
    owner[cell] = uint8_t(r);
    ++cells[size_t(r)];
  }
  for (int r = 0; r < d.ranks; ++r)
    if (!cells[size_t(r)])
      throw InputError(where + ": rank " + std::to_string(r) + " owns no cell of the solver's " +
                       std::to_string(g.n[0]) + " x " + std::to_string(g.n[1]) + " x " + std::to_string(g.n[2]) +
                       " cell grid (x, y, z): its blocks are finer than the cells (2h) and hold no cell centre");
  return owner;
}

// Per cell: the bit mask of the owners of the cells within `radius` cells of it
// (Chebyshev distance, wrapping along periodic axes). The box neighbourhood is separable:
// a dilation of the owner bits along x, then y, then z.
inline std::vector<uint64_t> owners_within(const std::vector<uint8_t>& owner, const CellGrid& g, int radius) {
  std::vector<uint64_t> m(g.ncells), t(g.ncells);
  for (uint32_t c = 0; c < g.ncells; ++c) m[c] = uint64_t(1) << owner[c];
  for (int a = 0; a < 3; ++a) {
    if (g.n[a] == 1) continue;
    for (uint32_t c = 0; c < g.ncells; ++c) {
      int k[3];
      g.coords(c, k[0], k[1], k[2]);
      uint64_t acc = 0;
      for (int o = -radius; o <= radius; ++o) {
        int j[3] = {k[0], k[1], k[2]};
        j[a] += o;
        if (g.periodic[a]) {
          j[a] = ((j[a] % g.n[a]) + g.n[a]) % g.n[a];
        } else if (j[a] < 0 || j[a] >= g.n[a]) {
          continue;
        }
        acc |= m[g.index(j[0], j[1], j[2])];
      }
      t[c] = acc;
    }
    m.swap(t);
  }
  return m;
}

// needed_by[c]: the ranks other than c's owner that own a cell within `halo` cells of c.
inline Decomposition make_decomposition(std::vector<uint8_t> owner, const CellGrid& g, int ranks, int halo) {
  Decomposition d;
  d.ranks = ranks;
  d.halo = halo;
  std::vector<uint64_t> m = owners_within(owner, g, halo);
  for (uint32_t c = 0; c < g.ncells; ++c) m[c] &= ~(uint64_t(1) << owner[c]);
  d.owner = std::move(owner);
  d.needed_by = std::move(m);
  return d;
}

// Border cells, for the overlap of the predicted-state exchange with the force
// evaluation: bit kBorderReach of cell c is set when a cell of another rank lies within
// `reach` cells of c (a neighbour sum of a particle of c reads halo rows), bit
// kBorderHalo when one lies within `halo` cells (the force sum of a particle of c reads,
// through the SPS stress or the no-slip wall velocity of a neighbour, a neighbour sum that
// reads halo rows; halo = 2 reach then, else halo = reach and the bits agree).
constexpr uint8_t kBorderReach = 1, kBorderHalo = 2;
inline std::vector<uint8_t> border_cells(const Decomposition& d, const CellGrid& g, int reach) {
  std::vector<uint8_t> b(g.ncells, 0);
  std::vector<uint64_t> m = owners_within(d.owner, g, reach);
  for (uint32_t c = 0; c < g.ncells; ++c)
    if (m[c] & ~(uint64_t(1) << d.owner[c])) b[c] |= kBorderReach;
  if (d.halo != reach) m = owners_within(d.owner, g, d.halo);
  for (uint32_t c = 0; c < g.ncells; ++c)
    if (m[c] & ~(uint64_t(1) << d.owner[c])) b[c] |= kBorderHalo;
  return b;
}

// What crosses between ranks: a particle's full state (migration, halo rows of state n) and
// the predicted state of a halo row (the second force evaluation of a step).
struct ParticleRecord {
  double3v pos;
  float4v velrho;
  float mass;
  int32_t group, id;
  uint32_t kind;
};
struct PredictedRecord {
  float4v poscell;  // the same grid on every rank: the record is exact as it is
  float4v velrho;
};

// flag[i] = 1 for a live owned row that goes to rank `to`: a migrant (its cell is owned
// by `to`) or, with halo_rows, a halo row (`to` owns a cell within the halo of its cell).
struct SelectForRank {
  const float4v* poscell;
  const uint8_t* halo;
  const uint8_t* cell_owner;
  const uint64_t* needed_by;
  uint32_t* flag;
  uint32_t dead_key;
  int to, halo_rows;
  HYDROSPH_HD void operator()(uint32_t i) const {
    const uint32_t c = float_as_uint(poscell[i].w);
    uint32_t f = 0;
    if (c != dead_key && !halo[i])
      f = halo_rows ? uint32_t((needed_by[c] >> unsigned(to)) & 1u) : uint32_t(cell_owner[c] == to);
    flag[i] = f;
  }
};

// 1 for a live owned row whose cell belongs to a rank that is neither this one nor a
// neighbour: it moved further than the halo in one step and no exchange can carry it.
struct StrayRow {
  const float4v* poscell;
  const uint8_t* halo;
  const uint8_t* cell_owner;
  uint32_t dead_key;
  uint64_t reachable;  // this rank and its neighbours
  HYDROSPH_HD double operator()(uint32_t i) const {
    const uint32_t c = float_as_uint(poscell[i].w);
    if (c == dead_key || halo[i]) return 0.0;
    return (reachable >> unsigned(cell_owner[c])) & 1u ? 0.0 : 1.0;
  }
};

// out[slot[i]] = i where flag[i] (a stream compaction after the prefix sum).
struct CompactIndices {
  const uint32_t* flag;
  const uint32_t* slot;
  uint32_t* out;
  HYDROSPH_HD void operator()(uint32_t i) const {
    if (flag[i]) out[slot[i]] = i;
  }
};

struct PackRecords {
  const uint32_t* idx;
  const double3v* pos;
  const float4v* velrho;
  const float* mass;
  const int32_t* group;
  const int32_t* id;
  const uint8_t* kind;
  ParticleRecord* out;
  HYDROSPH_HD void operator()(uint32_t k) const {
    const uint32_t i = idx[k];
    out[k] = ParticleRecord{pos[i], velrho[i], mass[i], group[i], id[i], uint32_t(kind[i])};
  }
};

// Appends records at rows first.. (migrants: halo = 0; halo rows: halo = 1).
struct UnpackRecords {
  const ParticleRecord* in;
  double3v* pos;
  float4v* velrho;
  float4v* poscell;
  float* mass;
  int32_t* group;
  int32_t* id;
  uint8_t* kind;
  uint8_t* halo;
  uint32_t* error_flag;
  CellGrid grid;
  uint32_t first;
  uint8_t is_halo;
  HYDROSPH_HD void operator()(uint32_t k) const {
    const ParticleRecord r = in[k];
    const uint32_t j = first + k;
    double3v x = r.pos;
    bool outside;
    poscell[j] = grid.locate(x, outside);
    pos[j] = x;
    velrho[j] = r.velrho;
    mass[j] = r.mass;
    group[j] = r.group;
    id[j] = r.id;
    kind[j] = uint8_t(r.kind);
    halo[j] = is_halo;
    if (outside) raise_flag(error_flag, 1u);
  }
};

// A migrant or a stale halo row leaves: sort key = the dead key, compacted by the next sort.
struct MarkDead {
  const uint32_t* idx;  // null: every halo row
  const uint8_t* halo;
  float4v* poscell;
  uint32_t dead_key;
  HYDROSPH_HD void operator()(uint32_t k) const {
    if (idx) {
      poscell[idx[k]].w = uint_as_float(dead_key);
    } else if (halo[k]) {
      poscell[k].w = uint_as_float(dead_key);
    }
  }
};

struct InversePermutation {
  const uint32_t* perm;
  uint32_t* inv;
  HYDROSPH_HD void operator()(uint32_t i) const { inv[perm[i]] = i; }
};

// a[k] = inv[a[k]] (indices before the sort -> after it); for halo rows a[k] = inv[first + k].
struct MapThrough {
  uint32_t* a;
  const uint32_t* inv;
  uint32_t first;  // used when from_rows
  int from_rows;
  HYDROSPH_HD void operator()(uint32_t k) const { a[k] = inv[from_rows ? first + k : a[k]]; }
};

struct PackPredicted {
  const uint32_t* idx;
  const float4v* poscell;
  const float4v* velrho;
  PredictedRecord* out;
  HYDROSPH_HD void operator()(uint32_t k) const { out[k] = PredictedRecord{poscell[idx[k]], velrho[idx[k]]}; }
};

// The halo row takes its owner's predicted record (same cell: located from the same
// position with the same grid at the start of the step).
struct UnpackPredicted {
  const PredictedRecord* in;
  const uint32_t* slot;
  float4v* velrho;
  float4v* poscell;
  HYDROSPH_HD void operator()(uint32_t k) const {
    const uint32_t j = slot[k];
    velrho[j] = in[k].velrho;
    poscell[j] = in[k].poscell;
  }
};

// flag[i] = 1 for an owned row of a cell without the border bit `bit` (border_cells):
// its sum reads no halo row, so it can be evaluated before the halo rows' state arrives.
// Halo rows and border rows get 0.
struct InteriorRow {
  const float4v* poscell;
  const uint8_t* halo;
  const uint8_t* cell_border;
  uint32_t* flag;
  uint32_t ncells;
  uint8_t bit;
  HYDROSPH_HD void operator()(uint32_t i) const {
    const uint32_t c = float_as_uint(poscell[i].w);
    flag[i] = !halo[i] && c < ncells && !(cell_border[c] & bit) ? 1u : 0u;
  }
};

// A stable partition of the rows by flag after its exclusive prefix sum `slot`: the
// flagged rows first (out[slot[i]] = i), then the others (out[*first + i - slot[i]] = i),
// each part in row order, so a launch over a part reads memory in cell order. *first is
// the flagged count (the scan's total, a device word).
struct PartitionRows {
  const uint32_t* flag;
  const uint32_t* slot;
  const uint32_t* first;
  uint32_t* out;
  HYDROSPH_HD void operator()(uint32_t i) const { out[flag[i] ? slot[i] : *first + i - slot[i]] = i; }
};

// Launches a per-row functor over a list of rows: item k is row list[k]. Each row's
// computation is the functor's own, so a sum is the same whichever launch evaluates it.
template <class F>
struct OverRows {
  F f;
  const uint32_t* list;
  HYDROSPH_HD void operator()(uint32_t k) const { f(list[k]); }
};

// Excludes halo rows from a per-particle sum (their owners count them).
template <class F>
struct OwnedOnly {
  F f;
  const uint8_t* halo;
  HYDROSPH_HD double operator()(uint32_t i) const { return halo && halo[i] ? 0.0 : double(f(i)); }
};

}  // namespace hydrosph
