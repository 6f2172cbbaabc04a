// Probes sampled on the device: SPH interpolation at fixed points.
#pragma once

#include "neighbours/neighbour_loop.h"
#include "physics/physics_params.h"

namespace hydrosph {

struct InterpArgs {
  const float4v* poscell;
  const float4v* velrho;
  const float* mass;
  const uint8_t* kind;
  const uint32_t* cell_start;
};

// Fluid fraction sum_j (m_j / rho_j) W(x - x_j) over fluid particles at sample points,
// for the water-level gauges (docs/formats.md: the level is the highest sample >= 0.5).
template <class Kernel>
struct FluidFraction {
  InterpArgs a;
  CellGrid grid;
  Kernel kern;
  float support2;
  const double3v* points;
  float* out;
  HYDROSPH_HD void operator()(uint32_t s) const {
    double3v x = points[s];
    bool outside;
    const float4v p = grid.locate(x, outside);
    float sum = 0.f;
    if (!outside) {
      for_each_neighbour(grid, a.cell_start, a.poscell, p, [&](uint32_t j, float rx, float ry, float rz) {
        const float r2 = rx * rx + ry * ry + rz * rz;
        if (r2 >= support2 || a.kind[j] != kFluid) return;
        const float4v vj = a.velrho[j];
        sum += a.mass[j] / vj.w * kern.w(sqrtf(r2));
      });
    }
    out[s] = sum;
  }
};

// Shepard-normalised interpolation (Monaghan 1992, eq. 2.4, divided by sum V_j W_j) of
// velocity and pressure over fluid particles: out = (u, v, w, p) or NaN with no fluid in
// the support.
template <class Kernel>
struct PointInterpolation {
  InterpArgs a;
  CellGrid grid;
  Kernel kern;
  PhysicsParams p;
  const double3v* points;
  float4v* out;
  HYDROSPH_HD void operator()(uint32_t s) const {
    double3v x = points[s];
    bool outside;
    const float4v q = grid.locate(x, outside);
    float w = 0.f, u = 0.f, v = 0.f, z = 0.f, pr = 0.f;
    if (!outside) {
      for_each_neighbour(grid, a.cell_start, a.poscell, q, [&](uint32_t j, float rx, float ry, float rz) {
        const float r2 = rx * rx + ry * ry + rz * rz;
        if (r2 >= p.support2 || a.kind[j] != kFluid) return;
        const float4v vj = a.velrho[j];
        const float wj = a.mass[j] / vj.w * kern.w(sqrtf(r2));
        w += wj;
        u += wj * vj.x;
        v += wj * vj.y;
        z += wj * vj.z;
        pr += wj * p.eos.pressure(vj.w);
      });
    }
    const float nan = uint_as_float(0x7fc00000u);
    out[s] = w > 0.f ? float4v{u / w, v / w, z / w, pr / w} : float4v{nan, nan, nan, nan};
  }
};

// Per-particle quantities summed for diagnostics and force probes (reduced in double).
struct FluidKineticEnergy {
  const float4v* velrho;
  const float* mass;
  const uint8_t* kind;
  HYDROSPH_HD double operator()(uint32_t i) const {
    if (kind[i] != kFluid) return 0.0;
    const float4v v = velrho[i];
    return 0.5 * double(mass[i]) * (double(v.x) * v.x + double(v.y) * v.y + double(v.z) * v.z);
  }
};
struct FluidMass {
  const float* mass;
  const uint8_t* kind;
  HYDROSPH_HD double operator()(uint32_t i) const { return kind[i] == kFluid ? double(mass[i]) : 0.0; }
};
struct FluidDensityError {
  const float4v* velrho;
  const uint8_t* kind;
  float inv_rho0;
  HYDROSPH_HD float operator()(uint32_t i) const {
    return kind[i] == kFluid ? fabsf(velrho[i].w * inv_rho0 - 1.f) : 0.f;
  }
};
struct FluidSpeed {
  const float4v* velrho;
  const uint8_t* kind;
  HYDROSPH_HD float operator()(uint32_t i) const {
    if (kind[i] != kFluid) return 0.f;
    const float4v v = velrho[i];
    return sqrtf(v.x * v.x + v.y * v.y + v.z * v.z);
  }
};

// Force (component c < 3) or torque (c >= 3) about `center` exerted by the fluid on the
// boundary particles of one group: m_i a_i with a_i the fluid part of their acceleration.
struct GroupForceComponent {
  const double3v* pos;
  const float4v* ace;
  const float* mass;
  const uint8_t* kind;
  const int32_t* group;
  int32_t which_group;
  int component;
  double3v center;
  HYDROSPH_HD double operator()(uint32_t i) const {
    if (kind[i] == kFluid || group[i] != which_group) return 0.0;
    const float4v a = ace[i];
    const double m = mass[i];
    const double f[3] = {m * a.x, m * a.y, m * a.z};
    if (component < 3) return f[component];
    const double3v x = pos[i];
    const double r[3] = {x.x - center.x, x.y - center.y, x.z - center.z};
    const int c = component - 3;
    const int c1 = (c + 1) % 3, c2 = (c + 2) % 3;
    return r[c1] * f[c2] - r[c2] * f[c1];
  }
};

}  // namespace hydrosph

namespace hydrosph {

// Water level from the fluid fraction sampled at z0, z0 + dz, ...: where the fraction
// falls through 0.5 above the highest sample that reaches it (DualSPHysics GaugeSwl
// criterion), interpolated linearly to the next sample so that the level is not
// quantised at dz; z0 if no sample reaches 0.5.
HYDROSPH_HD double gauge_level_from_fraction(const float* frac, size_t k, double z0, double dz) {
  for (size_t s = k; s-- > 0;) {
    if (frac[s] < 0.5f) continue;
    double z = z0 + double(s) * dz;
    if (s + 1 < k && frac[s] > frac[s + 1])
      z += dz * (double(frac[s]) - 0.5) / (double(frac[s]) - double(frac[s + 1]));
    return z;
  }
  return z0;
}

}  // namespace hydrosph
