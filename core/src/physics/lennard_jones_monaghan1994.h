// Lennard-Jones repulsive boundary force (Monaghan 1994, J. Comput. Phys. 110:399, eq. 4.7):
// a wall point at distance r from a fluid particle pushes it, per unit mass, with
//   f(r) = D [ (r0/r)^p1 - (r0/r)^p2 ] r_vec / r^2   for r < r0,  0 otherwise,
// r_vec = x_fluid - x_wall, p1 > p2 (Monaghan: p1 = 12, p2 = 4) and D of the size of the
// square of the largest speed, D = k g H. It acts on fluid only; the wall needs no density
// and takes no part in continuity or the pressure gradient.
//
// Two wall forms use it: infinite frictionless planes (/planes, the force along the normal
// by the particle's distance to the plane, r_vec = d n) and fixed "lj boundary" particles
// (kind 2), summed over those within r0 like a neighbour.
#pragma once

#include "hydrosph/hd.h"

namespace hydrosph {

struct LennardJonesMonaghan1994 {
  float d = 0, r0 = 0, r0sq = 0, p1 = 12, p2 = 4;
  // Below this distance the force of r_min is used: eq. 4.7 is singular at r = 0 and a
  // particle at or behind a plane must still be pushed back into the fluid, not lost.
  float r_min = 0;

  LennardJonesMonaghan1994() = default;
  LennardJonesMonaghan1994(double d_, double r0_, double p1_, double p2_)
      : d(float(d_)), r0(float(r0_)), r0sq(float(r0_ * r0_)), p1(float(p1_)), p2(float(p2_)),
        r_min(float(0.25 * r0_)) {}

  // f(r)/|r_vec| = D [(r0/r)^p1 - (r0/r)^p2] / r^2: multiplies r_vec. 0 for r >= r0.
  HYDROSPH_HD float scale(float r) const {
    if (!(r < r0)) return 0.f;
    const float rr = fmax_hd(r, r_min);
    const float q = r0 / rr;
    return d * (powf(q, p1) - powf(q, p2)) / (rr * rr);
  }
};

// One infinite plane: unit normal n into the fluid and offset c = n . x_point, in double so
// that a plane far from the origin keeps the distance precise.
struct LjPlane {
  double nx, ny, nz, c;
};

// Acceleration of a fluid particle at x from all planes (Monaghan 1994 eq. 4.7 with
// r_vec = d n, d = n . x - c its signed distance; d <= 0 gets the force of r_min).
HYDROSPH_HD void lj_planes_acceleration(const LennardJonesMonaghan1994& lj, const LjPlane* planes,
                                        uint32_t nplanes, const double3v& x, float& ax, float& ay,
                                        float& az) {
  for (uint32_t k = 0; k < nplanes; ++k) {
    const LjPlane pl = planes[k];
    const float dist = float(pl.nx * x.x + pl.ny * x.y + pl.nz * x.z - pl.c);
    if (dist >= lj.r0) continue;
    // |r_vec| = max(d, r_min) along n: f = scale(|r|) |r| n
    const float r = fmax_hd(dist, lj.r_min);
    const float s = lj.scale(r) * r;
    ax += s * float(pl.nx);
    ay += s * float(pl.ny);
    az += s * float(pl.nz);
  }
}

}  // namespace hydrosph
