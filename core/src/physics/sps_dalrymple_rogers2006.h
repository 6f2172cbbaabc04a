// Sub-particle-scale (SPS) turbulence: the Smagorinsky eddy-viscosity closure of Dalrymple
// & Rogers 2006 (Coastal Eng. 53:141, eq. 10-13), added to the laminar term as in
// DualSPHysics's "Laminar+SPS" viscosity (Dominguez et al. 2022, Comput. Part. Mech. 9:867):
//   tau_ab / rho = 2 nu_t S_ab - (2/3) k delta_ab - (2/3) C_I dl^2 |S|^2 delta_ab
//   nu_t = (C_s dl)^2 |S|,  |S| = sqrt(2 S_ab S_ab),  dl = dp
//   dv_i/dt += sum_j m_j (tau_i / rho_i^2 + tau_j / rho_j^2) . grad_i W_ij
// with the SPS kinetic-energy term (2/3) k written, as DualSPHysics does, as
// (2/3) nu_t div(u). The strain rate comes from the SPH velocity gradient
//   (grad u)_ab at i = sum_j V_j (u_j - u_i)_a (grad_i W_ij)_b,  V_j = m_j / rho_j,
// over fluid and dynamic-boundary neighbours (the wall's zero velocity is the near-wall
// shear). Lennard-Jones particles are not SPH neighbours and take no part.
//
// SpsStress runs once per force evaluation, before ForcesEvaluator, and stores
// tau_i / rho_i^2 per particle (0 for boundary particles, which carry no SPS stress).
#pragma once

#include "hydrosph/case.h"
#include "neighbours/neighbour_loop.h"

namespace hydrosph {

// Symmetric 3x3 tensor, 24 bytes per particle (allocated only for laminar_sps).
struct SymTensor {
  float xx, xy, xz, yy, yz, zz;
};

// Constants of the closure in the form the pass uses: smag = (C_s dp)^2, blin = (2/3) C_I dp^2.
struct SpsParams {
  float smag = 0, blin = 0;
  SpsParams() = default;
  SpsParams(double cs, double ci, double dp)
      : smag(float(cs * cs * dp * dp)), blin(float(2.0 / 3.0 * ci * dp * dp)) {}
};

template <class Kernel>
struct SpsStress {
  const float4v* poscell;
  const float4v* velrho;
  const float* mass;
  const uint8_t* kind;
  const uint32_t* cell_start;
  SymTensor* tau;  // out: tau_i / rho_i^2
  CellGrid grid;
  Kernel kern;
  float support2;
  SpsParams sps;

  HYDROSPH_HD void operator()(uint32_t i) const {
    if (kind[i] != kFluid) {
      tau[i] = SymTensor{0.f, 0.f, 0.f, 0.f, 0.f, 0.f};
      return;
    }
    const float4v pi = poscell[i];
    const float4v vi = velrho[i];
    // g_ab = d u_a / d x_b
    float gxx = 0.f, gxy = 0.f, gxz = 0.f, gyx = 0.f, gyy = 0.f, gyz = 0.f, gzx = 0.f, gzy = 0.f,
          gzz = 0.f;
    for_each_neighbour(grid, cell_start, poscell, pi, [&](uint32_t j, float rx, float ry, float rz) {
      const float r2 = rx * rx + ry * ry + rz * rz;
      if (r2 >= support2 || r2 < 1e-18f || kind[j] == kLjBoundary) return;
      const float4v vj = load_ro(velrho + j);
      const float s = mass[j] / vj.w * kern.f(sqrtf(r2));  // V_j F, grad_i W = F r
      const float dvx = (vj.x - vi.x) * s, dvy = (vj.y - vi.y) * s, dvz = (vj.z - vi.z) * s;
      gxx += dvx * rx;
      gxy += dvx * ry;
      gxz += dvx * rz;
      gyx += dvy * rx;
      gyy += dvy * ry;
      gyz += dvy * rz;
      gzx += dvz * rx;
      gzy += dvz * ry;
      gzz += dvz * rz;
    });
    // 2 S_ab off the diagonal
    const float sxy = gxy + gyx, sxz = gxz + gzx, syz = gyz + gzy;
    const float s2 = 2.f * (gxx * gxx + gyy * gyy + gzz * gzz) + sxy * sxy + sxz * sxz + syz * syz;  // |S|^2
    const float nu_t = sps.smag * sqrtf(s2);
    const float iso = -(2.f / 3.f * nu_t * (gxx + gyy + gzz) + sps.blin * s2);
    const float inv_rho = 1.f / vi.w;  // tau/rho -> tau/rho^2
    tau[i] = SymTensor{inv_rho * (2.f * nu_t * gxx + iso), inv_rho * nu_t * sxy, inv_rho * nu_t * sxz,
                       inv_rho * (2.f * nu_t * gyy + iso), inv_rho * nu_t * syz,
                       inv_rho * (2.f * nu_t * gzz + iso)};
  }
};

// Divergence of the SPS stress (Dalrymple & Rogers 2006, eq. 13 form): acceleration of i from j by the SPS stresses (tsum = tau_i/rho_i^2 + tau_j/rho_j^2).
HYDROSPH_HD void sps_acceleration_dalrymple_rogers2006(const SymTensor& ti, const SymTensor& tj,
                                                       float mj, float f, float rx, float ry,
                                                       float rz, float& ax, float& ay, float& az) {
  const float s = mj * f;
  const float xx = ti.xx + tj.xx, xy = ti.xy + tj.xy, xz = ti.xz + tj.xz, yy = ti.yy + tj.yy,
              yz = ti.yz + tj.yz, zz = ti.zz + tj.zz;
  ax += s * (xx * rx + xy * ry + xz * rz);
  ay += s * (xy * rx + yy * ry + yz * rz);
  az += s * (xz * rx + yz * ry + zz * rz);
}

}  // namespace hydrosph
