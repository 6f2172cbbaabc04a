// Kernel properties (SPlisHSPlasH-style): normalisation, positivity, compact support and
// the gradient, in 2D and 3D, for both kernels.
#include <gtest/gtest.h>

#include <cmath>

#include "hydrosph/sph_kernels.h"

using namespace hydrosph;

namespace {

// Integral of W over its support by the midpoint rule in radius: 2 pi r dr (2D),
// 4 pi r^2 dr (3D). Exact to ~1e-6 with 20000 shells.
template <class K>
double radial_integral(const K& k, double h, int dim) {
  const int n = 20000;
  const double dr = 2 * h / n;
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * dr;
    s += k.w(float(r)) * (dim == 2 ? 2 * kPi * r : 4 * kPi * r * r) * dr;
  }
  return s;
}

// Lattice sums at spacing dp = h / 1.3 around a lattice point: sum_j V_j W_ij ~ 1,
// sum_j V_j grad W_ij = 0 (exact by symmetry) and the first moment
// -sum_j V_j (x_j - x_i)_a dW/dx_b = delta_ab (exact in the continuum).
template <class K>
void lattice_sums(const K& k, double h, int dim, double& sum_w, double grad[3], double& moment) {
  const double dp = h / 1.3;
  const int m = 4;
  sum_w = 0;
  moment = 0;
  grad[0] = grad[1] = grad[2] = 0;
  const double v = std::pow(dp, dim);
  for (int a = -m; a <= m; ++a)
    for (int b = (dim == 3 ? -m : 0); b <= (dim == 3 ? m : 0); ++b)
      for (int c = -m; c <= m; ++c) {
        const double x = a * dp, y = b * dp, z = c * dp;  // x = x_i - x_j
        const double r = std::sqrt(x * x + y * y + z * z);
        if (r >= 2 * h) continue;
        sum_w += v * k.w(float(r));
        if (r == 0) continue;
        const double f = k.f(float(r));
        grad[0] += v * f * x;
        grad[1] += v * f * y;
        grad[2] += v * f * z;
        moment -= v * f * x * x;  // (x_j - x_i)_x dW/dx_i = -x * (f x)
      }
}

template <class K>
void check_kernel(int dim) {
  const double h = 0.013;
  const K k(h);
  // Normalisation to 1e-4: float evaluation and the 20000-shell rule are far below that.
  EXPECT_NEAR(radial_integral(k, h, dim), 1.0, 1e-4);
  // Positivity and compact support.
  for (int i = 0; i <= 400; ++i) {
    const float r = float(i * 2.5 * h / 400);
    EXPECT_GE(k.w(r), 0.f);
    if (r >= 2 * h) EXPECT_EQ(k.w(r), 0.f);
  }
  // F = (1/r) dW/dr against a central difference of W, to 1e-3 relative: the step
  // 1e-4 h keeps float cancellation below that.
  for (double q : {0.3, 0.7, 1.2, 1.6, 1.9}) {
    const double r = q * h, e = 1e-4 * h;
    const double dwdr = (double(K(h).w(float(r + e))) - double(K(h).w(float(r - e)))) / (2 * e);
    EXPECT_NEAR(k.f(float(r)) * r, dwdr, 1e-3 * std::abs(dwdr) + 1e-3 / std::pow(h, dim + 1));
    EXPECT_LT(k.f(float(r)), 0.f);
  }
  // Lattice sums at h = 1.3 dp. The sums are a quadrature of the continuum integrals on
  // a lattice as coarse as the kernel, whose error at h/dp = 1.3 is a few percent
  // (Quinlan, Basa & Lastiwka 2006, IJNME 66:2064): Shepard sum and first moment within
  // 5 % of 1; the gradient sum vanishes by symmetry (to float rounding).
  double s, g[3], mom;
  lattice_sums(k, h, dim, s, g, mom);
  EXPECT_NEAR(s, 1.0, 0.05);
  EXPECT_NEAR(mom, 1.0, 0.05);
  for (int a = 0; a < 3; ++a) EXPECT_LT(std::abs(g[a]) * h, 1e-5);
}

}  // namespace

TEST(SphKernels, WendlandC2_2D) { check_kernel<WendlandC2<2>>(2); }
TEST(SphKernels, WendlandC2_3D) { check_kernel<WendlandC2<3>>(3); }
TEST(SphKernels, CubicSpline_2D) { check_kernel<CubicSpline<2>>(2); }
TEST(SphKernels, CubicSpline_3D) { check_kernel<CubicSpline<3>>(3); }
