// Resolved physical constants in the form the pair loop uses them (all float).
#pragma once

#include "hydrosph/case.h"
#include "hydrosph/eos.h"
#include "physics/lennard_jones_monaghan1994.h"
#include "physics/sps_dalrymple_rogers2006.h"

namespace hydrosph {

struct PhysicsParams {
  TaitEos eos;
  float h = 0, support2 = 0, eta2 = 0;  // support2 = (2h)^2; eta2 = 0.01 h^2
  float g[3] = {0, 0, 0};
  float alpha = 0;      // artificial viscosity (Monaghan 1992)
  float nu4 = 0;        // 4 nu, laminar viscosity (Lo & Shao 2002)
  float delta_hc0 = 0;  // delta h c0 of the delta-SPH term
  float rho0_over_b = 0, inv_gamma = 0;  // for the hydrostatic density of Fourtakas 2019
  BoundaryFriction friction = BoundaryFriction::full;
  LennardJonesMonaghan1994 lj;  // planes and kind-2 particles
  SpsParams sps;                // laminar_sps only

  static PhysicsParams from(const CaseConfig& c) {
    PhysicsParams p;
    p.eos = TaitEos(c.rho0, c.c0, c.gamma);
    p.h = float(c.h);
    p.support2 = float(4.0 * c.h * c.h);
    // eta^2 = 0.01 h^2 keeps the 1/(r^2 + eta^2) terms finite (Monaghan 1992, eq. 4.2).
    p.eta2 = float(0.01 * c.h * c.h);
    for (int a = 0; a < 3; ++a) p.g[a] = float(c.gravity[a]);
    p.alpha = float(c.alpha);
    p.nu4 = float(4.0 * c.nu);
    p.delta_hc0 = float(c.delta * c.h * c.c0);
    const double b = c.c0 * c.c0 * c.rho0 / c.gamma;
    p.rho0_over_b = float(c.rho0 / b);
    p.inv_gamma = float(1.0 / c.gamma);
    p.friction = c.friction;
    p.lj = LennardJonesMonaghan1994(c.lj_strength, c.lj_r0 > 0 ? c.lj_r0 : c.dp, c.lj_p1, c.lj_p2);
    p.sps = SpsParams(c.sps_smagorinsky, c.sps_blin, c.dp);
    return p;
  }
};

}  // namespace hydrosph
