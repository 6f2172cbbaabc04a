// Equation of state of the weakly-compressible fluid.
#pragma once

#include "hydrosph/hd.h"

namespace hydrosph {

// Tait equation (Batchelor 1967; Monaghan 1994, J. Comput. Phys. 110:399, eq. 3.3; report
// section 2.2):  P = B ((rho/rho0)^gamma - 1),  B = c0^2 rho0 / gamma.
// gamma = 7 (the default) is evaluated by multiplication: powf would dominate the pair loop.
struct TaitEos {
  float rho0 = 1000.f, inv_rho0 = 1e-3f, b = 0.f, gamma = 7.f, c0 = 0.f;
  bool gamma7 = true;
  TaitEos() = default;
  TaitEos(double rho0_, double c0_, double gamma_)
      : rho0(float(rho0_)),
        inv_rho0(float(1.0 / rho0_)),
        b(float(c0_ * c0_ * rho0_ / gamma_)),
        gamma(float(gamma_)),
        c0(float(c0_)),
        gamma7(gamma_ == 7.0) {}

  // (rho/rho0)^gamma
  HYDROSPH_HD float ratio_pow(float rho) const {
    const float x = rho * inv_rho0;
    if (gamma7) {
      const float x2 = x * x;
      return x2 * x2 * x2 * x;
    }
    return powf(x, gamma);
  }
  HYDROSPH_HD float pressure(float rho) const { return b * (ratio_pow(rho) - 1.f); }
  // Speed of sound c = sqrt(dP/drho) = c0 (rho/rho0)^((gamma-1)/2).
  HYDROSPH_HD float sound_speed(float rho) const {
    const float x = rho * inv_rho0;
    if (gamma7) return c0 * x * x * x;
    return c0 * powf(x, 0.5f * (gamma - 1.f));
  }
};

}  // namespace hydrosph
