// The same small dam break on the CPU backend twice (bit-identical), and on CUDA where a
// device is present (agreement within float tolerance), HOOMD-blue style.
#include <gtest/gtest.h>

#include <cmath>

#include "hydrosph/solver.h"

using namespace hydrosph;

namespace {

Case small_dam_break(int dim) {
  Case c;
  CaseConfig& k = c.config;
  k.dimension = dim;
  k.dp = 0.01;
  k.h = 1.3 * k.dp;
  k.c0 = 20;
  k.alpha = 0.05;
  k.diffusion = DiffusionType::fourtakas2019;
  k.delta = 0.1;
  k.t_end = 1;
  k.probe_interval = 0.01;
  const double L = 0.3, H = 0.2, W = dim == 3 ? 0.05 : 0;
  for (int a = 0; a < 3; ++a) k.domain_min[a] = -0.05;
  k.domain_max[0] = L + 0.05;
  k.domain_max[1] = W + 0.05;
  k.domain_max[2] = H + 0.1;
  if (dim == 2) k.domain_min[1] = k.domain_max[1] = 0;
  k.rho_bounds[0] = 500;
  k.rho_bounds[1] = 2000;
  k.max_speed = 20;
  auto add = [&](double x, double y, double z, uint8_t kind) {
    c.particles.position.insert(c.particles.position.end(), {x, y, z});
    c.particles.velocity.insert(c.particles.velocity.end(), {0, 0, 0});
    c.particles.density.push_back(1000);
    c.particles.mass.push_back(1000 * std::pow(k.dp, dim));
    c.particles.kind.push_back(kind);
    c.particles.group.push_back(0);
  };
  const double dp = k.dp;
  const int ny = dim == 3 ? int(W / dp) : 1;
  for (int i = -3; i < int(L / dp) + 3; ++i)
    for (int j = dim == 3 ? -3 : 0; j < (dim == 3 ? ny + 3 : 1); ++j)
      for (int m = -3; m < int(H / dp); ++m) {
        const double x = (i + 0.5) * dp, y = dim == 3 ? (j + 0.5) * dp : 0, z = (m + 0.5) * dp;
        const bool in_x = i >= 0 && i < int(L / dp), in_y = dim == 2 || (j >= 0 && j < ny),
                   in_z = m >= 0;
        if (in_x && in_y && in_z) {
          if (x < 0.1) add(x, y, z, kFluid);
        } else {
          add(x, y, z, kBoundary);
        }
      }
  validate_case(c, "test");
  return c;
}

HostState run(const Case& c, const std::string& backend, int steps) {
  auto s = make_solver(c, backend, SolverOptions{});
  for (int i = 0; i < steps; ++i) s->step(nullptr);
  HostState st;
  s->download(st);
  EXPECT_EQ(s->error_flags(), 0u);
  return st;
}

// Positions by particle id.
std::vector<double> by_id(const HostState& s) {
  std::vector<double> x(s.position.size());
  for (size_t i = 0; i < s.size(); ++i)
    for (int a = 0; a < 3; ++a) x[3 * size_t(s.id[i]) + a] = s.position[3 * i + a];
  return x;
}

}  // namespace

TEST(SolverBackends, CpuIsDeterministic) {
  const Case c = small_dam_break(2);
  const auto a = by_id(run(c, "cpu", 200));
  const auto b = by_id(run(c, "cpu", 200));
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "at " << i;
}

TEST(SolverBackends, CpuAndCudaAgree) {
  if (!cuda_available()) GTEST_SKIP() << "no CUDA device (this is checked on the GPU machine)";
  for (int dim : {2, 3}) {
    const Case c = small_dam_break(dim);
    const auto a = by_id(run(c, "cpu", 200));
    const auto b = by_id(run(c, "cuda", 200));
    // 200 steps (about 0.03 s) of a collapsing column: float rounding differs between
    // the two compilers (FMA contraction), and the chaotic flow amplifies it only slowly
    // this early; 1e-4 m = dp/100 is far below any physical scale of the case.
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
    EXPECT_LT(worst, 1e-4) << "dimension " << dim;
  }
}
