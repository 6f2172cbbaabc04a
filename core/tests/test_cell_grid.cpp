// Neighbour search against brute force, with and without periodic axes, and the trimmed
// stencil against the whole one.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <vector>

#include "backend/cpu_backend.h"
#include "neighbours/neighbour_loop.h"
#include "solver/grid_setup.h"

using namespace hydrosph;

namespace {

// A 0.2 x 0.11 x 0.13 m box (x-z in 2D), h = 13 mm.
CaseConfig box(int dim, bool periodic_x) {
  CaseConfig c;
  c.dimension = dim;
  c.h = 0.013;
  c.domain_min[0] = c.domain_min[1] = c.domain_min[2] = 0;
  c.domain_max[0] = 0.2;
  c.domain_max[1] = dim == 3 ? 0.11 : 0;
  c.domain_max[2] = 0.13;
  c.periodic[0] = periodic_x;
  return c;
}

// n random points of the box sorted by cell as the solver keeps them, with the cell table.
struct SortedPoints {
  std::vector<double3v> x;   // positions, in sorted order
  std::vector<float4v> pc;   // cell-relative records, in sorted order
  std::vector<int> order;    // sorted index -> drawn index
  std::vector<uint32_t> start;
};
SortedPoints sorted_points(const CellGrid& g, int dim, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double3v> x(n);
  for (auto& p : x) p = double3v{u(rng) * 0.2, dim == 3 ? u(rng) * 0.11 : 0, u(rng) * 0.13};
  std::vector<float4v> pc(n);
  for (int i = 0; i < n; ++i) {
    bool out;
    double3v y = x[i];
    pc[i] = g.locate(y, out);
    EXPECT_FALSE(out);
  }
  SortedPoints s;
  s.order.resize(n);
  for (int i = 0; i < n; ++i) s.order[i] = i;
  std::stable_sort(s.order.begin(), s.order.end(),
                   [&](int a, int b) { return float_as_uint(pc[a].w) < float_as_uint(pc[b].w); });
  std::vector<uint32_t> keys(n);
  for (int i = 0; i < n; ++i) {
    s.pc.push_back(pc[s.order[i]]);
    s.x.push_back(x[s.order[i]]);
    keys[i] = float_as_uint(s.pc[i].w);
  }
  s.start.resize(g.ncells + 1);
  CpuBackend::for_each(g.ncells + 1, CellStartSearch{keys.data(), uint32_t(n), s.start.data()});
  return s;
}

void check(int dim, bool periodic_x, int reach, int reach_yz = 0) {
  const CaseConfig c = box(dim, periodic_x);
  const CellGrid g = make_cell_grid(c, reach, reach_yz ? reach_yz : reach);
  EXPECT_GE(g.cs[0] * reach, 2 * c.h * (1 - 1e-6));
  EXPECT_GE(g.cs[2] * g.reach_yz, 2 * c.h * (1 - 1e-6));
  const int n = 600;
  const SortedPoints sp = sorted_points(g, dim, n, 7);
  const std::vector<float4v>& spc = sp.pc;
  const std::vector<double3v>& sx = sp.x;
  const std::vector<uint32_t>& start = sp.start;
  const double s2 = 4 * c.h * c.h;
  CellGrid untrimmed = g;
  untrimmed.support = 1e18f;
  size_t visited = 0, stencil = 0;
  for (int i = 0; i < n; ++i) {
    std::set<int> found;
    for_each_neighbour(g, start.data(), spc.data(), spc[i], [&](uint32_t j, float rx, float ry, float rz) {
      const double r2 = double(rx) * rx + double(ry) * ry + double(rz) * rz;
      if (r2 < s2 && int(j) != i) {
        found.insert(int(j));
        // the separation from cell-relative coordinates equals the true one to float
        double dx = sx[i].x - sx[j].x;
        if (periodic_x) dx -= 0.2 * std::round(dx / 0.2);
        EXPECT_NEAR(rx, dx, 1e-6);
        EXPECT_NEAR(rz, sx[i].z - sx[j].z, 1e-6);
      }
    });
    std::set<int> brute;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      double dx = sx[i].x - sx[j].x, dy = sx[i].y - sx[j].y, dz = sx[i].z - sx[j].z;
      if (periodic_x) dx -= 0.2 * std::round(dx / 0.2);
      if (dx * dx + dy * dy + dz * dz < s2 * (1 - 1e-6)) brute.insert(j);
    }
    for (int j : brute) EXPECT_TRUE(found.count(j)) << "missed neighbour " << j << " of " << i;
    // the trimmed stencil leaves out only candidates of the whole stencil that lie outside
    // the support
    std::set<int> trimmed, whole;
    for_each_neighbour(g, start.data(), spc.data(), spc[i], [&](uint32_t j, float, float, float) {
      trimmed.insert(int(j));
    });
    for_each_neighbour(untrimmed, start.data(), spc.data(), spc[i], [&](uint32_t j, float, float, float) {
      whole.insert(int(j));
    });
    for (int j : trimmed) EXPECT_TRUE(whole.count(j)) << j << " visited outside the stencil of " << i;
    for (int j : whole) {
      if (trimmed.count(j)) continue;
      double dx = sx[i].x - sx[j].x, dy = sx[i].y - sx[j].y, dz = sx[i].z - sx[j].z;
      if (periodic_x) dx -= 0.2 * std::round(dx / 0.2);
      EXPECT_GE(dx * dx + dy * dy + dz * dz, s2) << "trimmed away neighbour " << j << " of " << i;
    }
    visited += trimmed.size();
    stencil += whole.size();
  }
  // the trimming leaves out a part of the stencil (a quarter in 3D with cells of 2h)
  EXPECT_LT(visited, stencil);
}

}  // namespace

// cells of 2h (reach 1) and of h (reach 2)
TEST(CellGrid, Neighbours2D) { for (int r : {1, 2}) check(2, false, r); }
TEST(CellGrid, Neighbours3D) { for (int r : {1, 2}) check(3, false, r); }
TEST(CellGrid, NeighboursPeriodic2D) { for (int r : {1, 2}) check(2, true, r); }
TEST(CellGrid, NeighboursPeriodic3D) { for (int r : {1, 2}) check(3, true, r); }
// cells of h along x, 2h across (the x rows are one range: finer x cells cut candidates)
TEST(CellGrid, NeighboursFineAlongX) {
  for (int dim : {2, 3})
    for (bool per : {false, true}) check(dim, per, 2, 1);
}

// any_cell_flagged (the dry-wall test of the force loop): where it says no cell of the
// stencil is flagged, the neighbour loop visits no particle of a flagged cell.
TEST(CellGrid, NoFlaggedCellMeansNoSuchNeighbour) {
  for (int dim : {2, 3})
    for (bool per : {false, true}) {
      const CellGrid g = make_cell_grid(box(dim, per), 1);
      const int n = 400;
      const SortedPoints sp = sorted_points(g, dim, n, 11);
      const std::vector<float4v>& spc = sp.pc;
      const std::vector<uint32_t>& start = sp.start;
      // "fluid" (kind 0) only in the lower left corner, so most points see none
      std::vector<uint8_t> skind(n);
      for (int i = 0; i < n; ++i) skind[i] = sp.x[i].x < 0.05 && sp.x[i].z < 0.05 ? 0 : 1;
      std::vector<uint8_t> flags(g.ncells);
      CpuBackend::for_each(g.ncells, CellsHoldingKind{start.data(), skind.data(), 0, flags.data()});
      for (uint32_t cell = 0; cell < g.ncells; ++cell) {
        bool any = false;
        for (uint32_t j = start[cell]; j < start[cell + 1]; ++j) any = any || skind[j] == 0;
        ASSERT_EQ(flags[cell], any ? 1 : 0) << "cell " << cell;
      }
      int dry = 0;
      for (int i = 0; i < n; ++i) {
        if (any_cell_flagged(g, flags.data(), spc[i])) continue;
        ++dry;
        for_each_neighbour(g, start.data(), spc.data(), spc[i], [&](uint32_t j, float, float, float) {
          EXPECT_NE(skind[j], 0) << "point " << i << " has a flagged neighbour " << j;
        });
      }
      EXPECT_GT(dry, n / 4);  // the test sees points without flagged cells around
      EXPECT_LT(dry, n);
    }
}

// The cell table against a count: empty cells at the start, inside and in a long run at
// the end (as above the water of a tank), and no particles at all.
TEST(CellGrid, CellStartIsTheExclusivePrefixOfOccupancy) {
  std::mt19937 rng(3);
  const uint32_t ncells = 5000;
  for (uint32_t n : {0u, 1u, 700u}) {
    std::vector<uint32_t> keys(n);
    for (auto& k : keys) k = 40 + rng() % 3000;  // cells 0-39 and 3040-4999 empty
    std::sort(keys.begin(), keys.end());
    std::vector<uint32_t> start(ncells + 1, 0xffffffffu);
    CpuBackend::for_each(ncells + 1, CellStartSearch{keys.data(), n, start.data()});
    std::vector<uint32_t> count(ncells, 0);
    for (uint32_t k : keys) ++count[k];
    uint32_t prefix = 0;
    for (uint32_t c = 0; c <= ncells; ++c) {
      ASSERT_EQ(start[c], prefix) << "cell " << c << " of " << n << " particles";
      if (c < ncells) prefix += count[c];
    }
  }
}

// The overlapped sort of an MPI step (solver_impl.h, exchange_and_sort): owned rows sorted,
// halo rows sorted apart, the two runs merged. That must be the permutation of one stable
// sort of all rows, ties included (bit-identical results with the overlap on and off).
TEST(CellGrid, SortedRunsMergedEqualOneStableSort) {
  std::mt19937 rng(5);
  for (uint32_t owned : {0u, 1u, 900u})
    for (uint32_t halo : {0u, 1u, 130u}) {
      const uint32_t n = owned + halo, ncells = 60;  // few cells: many equal keys
      std::vector<uint32_t> key(n);
      for (auto& k : key) k = rng() % (ncells + 1);  // key ncells: deleted rows
      std::vector<uint32_t> k1(key.begin(), key.begin() + owned), v1(owned), k2(key.begin() + owned, key.end()),
          v2(halo), spare_k(n), spare_v(n);
      for (uint32_t i = 0; i < owned; ++i) v1[i] = i;
      for (uint32_t i = 0; i < halo; ++i) v2[i] = owned + i;
      CpuBackend::Workspace ws;
      uint32_t *a = k1.data(), *b = v1.data(), *c = spare_k.data(), *d = spare_v.data();
      CpuBackend::sort_pairs(a, b, c, d, owned, ncells + 1, ws);
      std::vector<uint32_t> k1s(a, a + owned), v1s(b, b + owned);
      a = k2.data(), b = v2.data(), c = spare_k.data(), d = spare_v.data();
      CpuBackend::sort_pairs(a, b, c, d, halo, ncells + 1, ws);
      std::vector<uint32_t> k2s(a, a + halo), v2s(b, b + halo), ko(n), vo(n);
      CpuBackend::for_each(n, MergeSortedRuns{k1s.data(), v1s.data(), owned, k2s.data(), v2s.data(), halo, ko.data(),
                                              vo.data()});
      std::vector<uint32_t> expect(n);
      for (uint32_t i = 0; i < n; ++i) expect[i] = i;
      std::stable_sort(expect.begin(), expect.end(), [&](uint32_t x, uint32_t y) { return key[x] < key[y]; });
      for (uint32_t i = 0; i < n; ++i) {
        ASSERT_EQ(vo[i], expect[i]) << "row " << i << " of " << owned << " + " << halo;
        ASSERT_EQ(ko[i], key[expect[i]]);
      }
    }
}

TEST(CellGrid, PeriodicCellsDivideThePeriod) {
  CaseConfig c;
  c.dimension = 2;
  c.h = 0.013;
  c.domain_max[0] = 0.2;
  c.domain_max[2] = 0.1;
  c.periodic[0] = 1;
  const CellGrid g = make_cell_grid(c, 1);
  EXPECT_NEAR(g.cs[0] * g.n[0], 0.2, 1e-6);
  double3v x{0.2 + 0.01, 0, 0.05};
  bool out;
  g.locate(x, out);
  EXPECT_FALSE(out);
  EXPECT_NEAR(x.x, 0.01, 1e-12);  // wrapped into the period
}
