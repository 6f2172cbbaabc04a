// Backend choice, memory estimate and the rules of a valid case (docs/formats.md).
#include <cmath>
#include <set>
#include <sstream>

#include "hydrosph/solver.h"
#include "solver/grid_setup.h"

namespace hydrosph {

std::unique_ptr<Solver> make_solver(const Case& c, const std::string& backend,
                                    const SolverOptions& o) {
  if (backend == "cpu") return make_cpu_solver(c, o);
  if (backend == "cuda") return make_cuda_solver(c, o);
  if (backend == "auto") return cuda_available() ? make_cuda_solver(c, o) : make_cpu_solver(c, o);
  throw InputError("--backend: expected auto, cpu or cuda, got '" + backend + "'");
}

size_t estimate_device_bytes(const Case& c) {
  const CellGrid g = make_cell_grid(c.config);
  size_t samples = c.probes.points();
  for (size_t k = 0; k < c.probes.gauges(); ++k)
    samples += size_t((c.probes.gauge_z_max[k] - c.probes.gauge_position[3 * k + 2]) /
                      (0.5 * c.config.dp)) + 1;
  return estimate_bytes(c.particles.size(), g.ncells, samples);
}

const char* to_string(KernelType k) {
  return k == KernelType::wendland_c2 ? "wendland_c2" : "cubic_spline";
}
const char* to_string(ViscosityType v) {
  return v == ViscosityType::artificial ? "artificial" : "laminar";
}
const char* to_string(DiffusionType d) {
  switch (d) {
    case DiffusionType::none: return "none";
    case DiffusionType::molteni_colagrossi2009: return "molteni_colagrossi2009";
    case DiffusionType::fourtakas2019: return "fourtakas2019";
  }
  return "?";
}
const char* to_string(BoundaryFriction f) {
  switch (f) {
    case BoundaryFriction::full: return "full";
    case BoundaryFriction::no_tangential: return "no_tangential";
    case BoundaryFriction::no_viscous: return "no_viscous";
  }
  return "?";
}
const char* to_string(IntegratorType i) {
  return i == IntegratorType::predictor_corrector ? "predictor_corrector" : "symplectic";
}

const char* to_string(WallVelocity v) { return v == WallVelocity::zero ? "zero" : "adami2012"; }

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& field, const std::string& what) {
  throw InputError(where + ": " + field + ": " + what);
}

void positive(const std::string& w, const char* f, double v) {
  if (!(v > 0) || !std::isfinite(v)) {
    std::ostringstream m;
    m << "expected a positive finite number, got " << v;
    fail(w, std::string("/config attribute '") + f + "'", m.str());
  }
}
void non_negative(const std::string& w, const char* f, double v) {
  if (!(v >= 0) || !std::isfinite(v)) {
    std::ostringstream m;
    m << "expected a finite number >= 0, got " << v;
    fail(w, std::string("/config attribute '") + f + "'", m.str());
  }
}

}  // namespace

void validate_case(const Case& c, const std::string& w) {
  const CaseConfig& k = c.config;
  if (k.dimension != 2 && k.dimension != 3)
    fail(w, "/config attribute 'dimension'", "expected 2 or 3, got " + std::to_string(k.dimension));
  positive(w, "dp", k.dp);
  positive(w, "h", k.h);
  positive(w, "rho0", k.rho0);
  positive(w, "c0", k.c0);
  positive(w, "gamma", k.gamma);
  positive(w, "cfl", k.cfl);
  positive(w, "dt_force_factor", k.dt_force_factor);
  positive(w, "dt_viscous_factor", k.dt_viscous_factor);
  non_negative(w, "dt_fixed", k.dt_fixed);
  positive(w, "t_end", k.t_end);
  non_negative(w, "output_interval", k.output_interval);
  positive(w, "probe_interval", k.probe_interval);
  non_negative(w, "checkpoint_interval", k.checkpoint_interval);
  positive(w, "max_speed", k.max_speed);
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(k.gravity[a])) fail(w, "/config attribute 'gravity'", "expected finite values");
  if (k.viscosity == ViscosityType::artificial) non_negative(w, "alpha", k.alpha);
  if (k.viscosity == ViscosityType::laminar) positive(w, "nu", k.nu);
  if (k.diffusion != DiffusionType::none) non_negative(w, "delta", k.delta);
  if (k.wall_velocity == WallVelocity::adami2012 && k.viscosity != ViscosityType::laminar)
    fail(w, "/config attribute 'wall_velocity'",
         "'adami2012' acts on the laminar viscous term: it needs viscosity = 'laminar' (artificial "
         "viscosity has no wall shear to correct)");
  if (!(k.rho_bounds[0] > 0 && k.rho_bounds[1] > k.rho_bounds[0]))
    fail(w, "/config attribute 'rho_bounds'", "expected 0 < min < max");
  if (k.dimension == 2) {
    if (k.gravity[1] != 0)
      fail(w, "/config attribute 'gravity'", "a 2D case lies in the x-z plane: gravity[1] must be 0");
    if (k.periodic[1])
      fail(w, "/config attribute 'periodic'", "a 2D case cannot be periodic along y");
  }
  for (int a = 0; a < 3; ++a) {
    if (k.dimension == 2 && a == 1) continue;
    if (!(k.domain_max[a] > k.domain_min[a]))
      fail(w, "/config attributes 'domain_min'/'domain_max'",
           "expected domain_max > domain_min along axis " + std::to_string(a));
    if (k.periodic[a] != 0 && k.periodic[a] != 1)
      fail(w, "/config attribute 'periodic'", "expected 0 or 1 per axis");
    if (k.periodic[a] && (k.domain_max[a] - k.domain_min[a]) < 3 * 2 * k.h)
      fail(w, "/config attribute 'periodic'",
           "a periodic axis needs a domain at least 3 cells of 2h long (axis " + std::to_string(a) + ")");
  }
  const CaseParticles& p = c.particles;
  const size_t n = p.size();
  if (n == 0) fail(w, "/particles", "expected at least one particle");
  if (n >= 0x7fffffffu) fail(w, "/particles", "more than 2^31 particles are not supported");
  auto bad = [&](const char* ds, size_t i, const std::string& what) {
    fail(w, std::string("/particles/") + ds, "row " + std::to_string(i) + ": " + what);
  };
  size_t fluid = 0;
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const double x = p.position[3 * i + a];
      if (!std::isfinite(x)) bad("position", i, "not finite");
      if (!std::isfinite(p.velocity[3 * i + a])) bad("velocity", i, "not finite");
      if (k.dimension == 2 && a == 1) {
        if (x != 0) bad("position", i, "a 2D case lies in the plane y = 0, got y = " + std::to_string(x));
        if (p.velocity[3 * i + 1] != 0) bad("velocity", i, "a 2D case needs velocity y = 0");
        continue;
      }
      if (x < k.domain_min[a] || x > k.domain_max[a]) {
        std::ostringstream m;
        m << "position (" << p.position[3 * i] << ", " << p.position[3 * i + 1] << ", "
          << p.position[3 * i + 2] << ") lies outside the domain along axis " << a << " ["
          << k.domain_min[a] << ", " << k.domain_max[a] << "]";
        bad("position", i, m.str());
      }
    }
    if (!(p.density[i] > 0) || !std::isfinite(p.density[i])) bad("density", i, "expected > 0");
    if (!(p.mass[i] > 0) || !std::isfinite(p.mass[i])) bad("mass", i, "expected > 0");
    if (p.kind[i] != kFluid && p.kind[i] != kBoundary)
      bad("kind", i, "expected 0 (fluid) or 1 (fixed boundary), got " + std::to_string(int(p.kind[i])) +
                         " (moving and floating bodies are not supported in this version)");
    if (p.group[i] < 0) bad("group", i, "expected >= 0");
    fluid += p.kind[i] == kFluid;
  }
  if (fluid == 0) fail(w, "/particles/kind", "expected at least one fluid particle (kind 0)");
  const CaseProbes& q = c.probes;
  std::set<std::string> names;
  auto unique = [&](const std::vector<std::string>& v, const char* ds) {
    for (const auto& s : v) {
      if (s.empty()) fail(w, std::string("/probes/") + ds, "empty probe name");
      if (!names.insert(s).second) fail(w, std::string("/probes/") + ds, "duplicate probe name '" + s + "'");
    }
  };
  unique(q.gauge_names, "gauges/name");
  unique(q.point_names, "points/name");
  unique(q.force_names, "forces/name");
  for (size_t g = 0; g < q.gauges(); ++g)
    if (!(q.gauge_z_max[g] > q.gauge_position[3 * g + 2]))
      fail(w, "/probes/gauges/z_max", "gauge '" + q.gauge_names[g] + "': expected z_max > position z");
}

}  // namespace hydrosph
