// Viscous pair terms of the momentum equation. r = x_i - x_j, v = v_i - v_j,
// gradw = grad_i W_ij = F r, inv_r2e = 1 / (r^2 + eta^2) (shared with the other terms of the
// pair). Each adds the acceleration of i due to j.
#pragma once

#include "physics/physics_params.h"

namespace hydrosph {

// Monaghan artificial viscosity (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543,
// eq. 4.1-4.2):  Pi_ij = -alpha cbar mu_ij / rhobar  for v.r < 0, else 0;
// mu_ij = h v.r / (r^2 + eta^2);  a_i += -m_j Pi_ij grad_i W_ij.
HYDROSPH_HD void artificial_viscosity_monaghan1992(const PhysicsParams& p, float mj, float rhoi,
                                                   float rhoj, float ci, float cj, float vr,
                                                   float inv_r2e, float f, float rx, float ry,
                                                   float rz, float& ax, float& ay, float& az) {
  if (vr >= 0.f) return;
  const float mu = p.h * vr * inv_r2e;
  const float pi_ij = -p.alpha * 0.5f * (ci + cj) * mu / (0.5f * (rhoi + rhoj));
  const float s = -mj * pi_ij * f;
  ax += s * rx;
  ay += s * ry;
  az += s * rz;
}

// Laminar viscosity (Lo & Shao 2002, Appl. Ocean Res. 24:275, eq. 9; Morris et al. 1997):
//   a_i += m_j 4 nu (r . grad_i W_ij) / ((rho_i + rho_j)(r^2 + eta^2)) v_ij.
// r . grad_i W = F r^2 < 0, so the term relaxes v_i towards v_j. The eta^2 there keeps a
// generic grad W / r finite as r -> 0; the kernels here give F = (1/r) dW/dr itself, finite
// at r = 0 (sph_kernels.h), so the term is taken at eta -> 0:  m_j 4 nu F v_ij / (rho_i + rho_j).
// The regularised form lowers the effective viscosity by the mean of r^2/(r^2 + eta^2):
// 1.2 % of the steady Poiseuille velocity at h = 1.5 dp (test_physics_poiseuille.py).
HYDROSPH_HD void laminar_viscosity_lo_shao2002(const PhysicsParams& p, float mj, float rhoi,
                                               float rhoj, float f, float vx, float vy, float vz,
                                               float& ax, float& ay, float& az) {
  const float s = mj * p.nu4 * f / (rhoi + rhoj);
  ax += s * vx;
  ay += s * vy;
  az += s * vz;
}

}  // namespace hydrosph
