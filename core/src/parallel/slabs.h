// Domain decomposition by slabs of cell layers along one axis (the report's multi-GPU
// split: planes along the longest axis), balanced by particle count, and the device
// records and functors that move particles between neighbouring slabs.
//
// Every rank keeps the whole cell grid (its table is small next to the particles) but
// holds only its own particles and, as ghosts, copies of the neighbours' particles in the
// `halo` cell layers beside its slab: enough for every pair of an owned particle (halo =
// the stencil reach; twice that when the SPS stress or the no-slip wall velocity of a
// ghost is itself a neighbour sum). Ghosts are neighbours only: they are not integrated
// and are rebuilt every step.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "hydrosph/case.h"
#include "neighbours/cell_grid.h"

namespace hydrosph {

struct Slabs {
  int axis = 0;                // decomposed axis
  int halo = 1;                // ghost cell layers on each side
  std::vector<int> first;      // first cell layer of each rank; first[ranks] = n[axis]
  int lo(int r) const { return first[size_t(r)]; }
  int hi(int r) const { return first[size_t(r) + 1]; }
  int owner(int layer) const {
    const auto it = std::upper_bound(first.begin(), first.end(), layer);
    const int r = int(it - first.begin()) - 1;
    return std::max(0, std::min(r, int(first.size()) - 2));
  }
};

// The cell layer along `axis` of a coordinate (clamped to the grid, as locate() clamps).
inline int layer_of(const CellGrid& g, int axis, double coord) {
  const int l = int(std::floor((coord - g.origin[axis]) / double(g.cs[axis])));
  return std::max(0, std::min(g.n[axis] - 1, l));
}

// Particles of the case in each cell layer along `axis`.
inline std::vector<size_t> case_layer_counts(const Case& c, const CellGrid& g, int axis) {
  std::vector<size_t> count(size_t(g.n[axis]), 0);
  for (size_t i = 0; i < c.particles.size(); ++i)
    ++count[size_t(layer_of(g, axis, c.particles.position[3 * i + size_t(axis)]))];
  return count;
}

// The longest non-periodic active axis; its layers cut so that each rank holds about the
// same number of particles of the case. Throws InputError when a slab would be narrower
// than its halo (ghosts would then come from beyond the neighbouring rank).
inline Slabs make_slabs(const Case& c, const CellGrid& g, int ranks, int halo) {
  Slabs s;
  s.halo = halo;
  double best = -1;
  for (int a = 0; a < 3; ++a)
    if (g.active[a] && !g.periodic[a] && g.length[a] > best) {
      best = g.length[a];
      s.axis = a;
    }
  if (best < 0) throw InputError("mpi: every axis is periodic; the slab decomposition needs a non-periodic one");
  const int n = g.n[s.axis];
  const std::vector<size_t> count = case_layer_counts(c, g, s.axis);
  const double total = double(c.particles.size());
  s.first.assign(size_t(ranks) + 1, n);
  s.first[0] = 0;
  double run = 0;
  int r = 1;
  for (int l = 0; l < n && r < ranks; ++l) {
    run += count[size_t(l)];
    // cut after layer l once this rank has its share, leaving >= halo layers per rank
    while (r < ranks && run >= total * r / ranks && l + 1 - s.first[size_t(r) - 1] >= halo) {
      s.first[size_t(r)] = l + 1;
      ++r;
    }
  }
  for (int q = 0; q < ranks; ++q)
    if (s.hi(q) - s.lo(q) < halo)
      throw InputError("mpi: " + std::to_string(ranks) + " ranks cut the " + std::to_string(n) +
                       " cell layers along axis " + std::to_string(s.axis) + " into slabs narrower than the " +
                       std::to_string(halo) + " halo layers a slab needs; use fewer ranks");
  return s;
}

// What crosses between ranks: a particle's full state (migration, ghosts of state n) and
// the predicted state of a ghost (the second force evaluation of a step).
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

HYDROSPH_HD int cell_layer(const CellGrid& g, const float4v& pc, int axis) {
  int c[3];
  g.coords(float_as_uint(pc.w), c[0], c[1], c[2]);
  return c[axis];
}

// flag[i] = 1 for a live owned particle whose cell layer lies in [lo, hi), else 0.
struct SelectLayers {
  const float4v* poscell;
  const uint8_t* halo;
  uint32_t* flag;
  CellGrid grid;
  uint32_t dead_key;
  int axis, lo, hi;
  HYDROSPH_HD void operator()(uint32_t i) const {
    const float4v pc = poscell[i];
    uint32_t f = 0;
    if (float_as_uint(pc.w) != dead_key && !halo[i]) {
      const int l = cell_layer(grid, pc, axis);
      f = l >= lo && l < hi ? 1u : 0u;
    }
    flag[i] = f;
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

// Appends records at rows first.. (migrants: halo = 0; ghosts: halo = 1).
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

// A migrant or a stale ghost leaves: sort key = the dead key, compacted by the next sort.
struct MarkDead {
  const uint32_t* idx;  // null: every ghost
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

// a[k] = inv[a[k]] (indices before the sort -> after it); for ghosts a[k] = inv[first + k].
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

// Excludes ghosts from a per-particle sum (their owners count them).
template <class F>
struct OwnedOnly {
  F f;
  const uint8_t* halo;
  HYDROSPH_HD double operator()(uint32_t i) const { return halo && halo[i] ? 0.0 : double(f(i)); }
};

}  // namespace hydrosph
