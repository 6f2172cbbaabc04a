// Flow-rate section: the volume of fluid crossing a rectangle during a step, the particle
// counterpart of a flux integral (GPUSPH's IOflux, DualSPHysics's FlowTool). A particle
// whose straight path x_n -> x_{n+1} pierces the rectangle carries its volume m/rho across,
// signed by the rectangle's normal; summed over the fluid and over steps this is the
// volume that passed, and over a time interval the discharge.
#pragma once

#include "neighbours/cell_grid.h"
#include "physics/integrators.h"

namespace hydrosph {

struct SectionRect {
  double o[3];      // a corner
  double eu[3];     // edge u (in 2D the segment)
  double ev[3];     // edge v (unused in 2D)
  double n[3];      // unit normal, the positive direction
  double inv_uu, inv_vv;  // 1 / |eu|^2, 1 / |ev|^2
  int two_d;
};

struct SectionCrossing {
  const double3v* pos_old;
  const double3v* pos;
  const float4v* velrho;
  const float* mass;
  const uint8_t* kind;
  SectionRect r;
  double period[3];  // > 0 along a periodic axis: a wrap is undone before the test
  const uint8_t* halo;  // neighbour ranks' particles (or null): counted by their owners
  HYDROSPH_HD double operator()(uint32_t i) const {
    if (kind[i] != kFluid || (halo && halo[i])) return 0.0;
    const double3v a = pos_old[i];
    double b[3] = {pos[i].x, pos[i].y, pos[i].z};
    const double av[3] = {a.x, a.y, a.z};
    for (int c = 0; c < 3; ++c)
      if (period[c] > 0) {
        if (b[c] - av[c] > 0.5 * period[c]) b[c] -= period[c];
        if (b[c] - av[c] < -0.5 * period[c]) b[c] += period[c];
      }
    double d0 = 0, d1 = 0;
    for (int c = 0; c < 3; ++c) {
      d0 += (av[c] - r.o[c]) * r.n[c];
      d1 += (b[c] - r.o[c]) * r.n[c];
    }
    const bool up = d0 < 0 && d1 >= 0, down = d0 >= 0 && d1 < 0;
    if (!up && !down) return 0.0;
    const double f = d0 / (d0 - d1);
    double su = 0, sv = 0;
    for (int c = 0; c < 3; ++c) {
      const double q = av[c] + f * (b[c] - av[c]) - r.o[c];
      su += q * r.eu[c];
      sv += q * r.ev[c];
    }
    su *= r.inv_uu;
    sv *= r.inv_vv;
    if (su < 0 || su > 1) return 0.0;
    if (!r.two_d && (sv < 0 || sv > 1)) return 0.0;
    const double vol = double(mass[i]) / double(velrho[i].w);
    return up ? vol : -vol;
  }
};

}  // namespace hydrosph
