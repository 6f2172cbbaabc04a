// delta-SPH density diffusion terms added to the continuity equation of fluid particle i
// for a fluid neighbour j: D_i += delta h c0 psi_ij . grad_i W_ij V_j, V_j = m_j / rho_j.
//
// With r = x_i - x_j and grad_i W = F r, (x_j - x_i) . grad_i W = -F r^2, so both terms below
// are  delta h c0 * 2 (rho_j - rho_i [- hydrostatic part]) (-F r^2) / (r^2 + eta^2) * V_j.
// The pair loop passes inv_r2e = 1 / (r^2 + eta^2) and V_j = m_j / rho_j, which other terms
// of the pair share (one reciprocal each per pair).
// Applied to fluid-fluid pairs only, as Fourtakas et al. 2019 and DualSPHysics do for
// dynamic boundaries (the boundary density is not a fluid density to diffuse).
#pragma once

#include "physics/physics_params.h"

namespace hydrosph {

// Molteni & Colagrossi 2009 (Comput. Phys. Commun. 180:861, eq. 14):
//   psi_ij = 2 (rho_j - rho_i) (x_j - x_i) / |x_j - x_i|^2.
HYDROSPH_HD float density_diffusion_molteni_colagrossi2009(const PhysicsParams& p, float rhoi,
                                                           float rhoj, float vj, float r2,
                                                           float f, float inv_r2e) {
  return p.delta_hc0 * 2.f * (rhoj - rhoi) * (-f * r2) * inv_r2e * vj;
}

// Fourtakas et al. 2019 (Comput. Fluids 190:346, eq. 10-12): the same term with the
// hydrostatic density difference removed, so that a still tank stays still:
//   psi_ij = 2 (rho_ji^T - rho_ji^H) (x_j - x_i) / |x_j - x_i|^2,
//   rho_ji^H = rho0 ((1 + rho0 g.(x_j - x_i) / B)^(1/gamma) - 1)   (Tait inverted at the
//   hydrostatic pressure difference P_j - P_i = rho0 g.(x_j - x_i)).
HYDROSPH_HD float density_diffusion_fourtakas2019(const PhysicsParams& p, float rhoi, float rhoj,
                                                  float vj, float r2, float f, float inv_r2e,
                                                  float rx, float ry, float rz) {
  const float gdx = -(p.g[0] * rx + p.g[1] * ry + p.g[2] * rz);  // g . (x_j - x_i)
  const float x = p.rho0_over_b * gdx;  // (P_j - P_i) / B
  // Within a kernel support x = rho0 g 2h / B is ~1e-3; the second-order series of
  // (1 + x)^(1/gamma) - 1 is then exact to ~x^3 and avoids powf in the pair loop.
  const float k = p.inv_gamma;
  const float rho_h = fabsf(x) < 1e-2f ? p.eos.rho0 * x * k * (1.f + 0.5f * (k - 1.f) * x)
                      : (1.f + x > 0.f ? p.eos.rho0 * (powf(1.f + x, k) - 1.f) : -p.eos.rho0);
  return p.delta_hc0 * 2.f * ((rhoj - rhoi) - rho_h) * (-f * r2) * inv_r2e * vj;
}

}  // namespace hydrosph
