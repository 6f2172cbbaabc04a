// Adaptive time step (report section 2.3: CFL, force and viscous limits; Monaghan & Kos
// 1999 for the viscous signal speed in the CFL part):
//   dt = min( cfl h / max_i(c_i + max_j h|v.r|/(r^2+eta^2)),
//             dt_force_factor sqrt(h / max_i |a_i|),
//             dt_viscous_factor h^2 / nu   (laminar and laminar_sps only) ).
// Inputs are the maxima over particles of the ForcesEvaluator's dt terms. NaN in, NaN out.
#pragma once

#include <cmath>

#include "hydrosph/case.h"
#include "hydrosph/hd.h"

namespace hydrosph {

HYDROSPH_HD double adaptive_time_step(const CaseConfig& c, float max_accel, float max_signal) {
  if (!(max_accel == max_accel) || !(max_signal == max_signal)) return NAN;
  double dt = c.cfl * c.h / double(max_signal);
  if (max_accel > 0) dt = fmin(dt, c.dt_force_factor * sqrt(c.h / double(max_accel)));
  if (c.viscosity != ViscosityType::artificial && c.nu > 0)
    dt = fmin(dt, c.dt_viscous_factor * c.h * c.h / c.nu);
  return dt;
}

}  // namespace hydrosph
