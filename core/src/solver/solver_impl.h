// The step loop, written once over a backend B (CpuBackend or CudaBackend). Host glue only:
// every per-particle formula lives in the HYDROSPH_HD functors of physics/ and neighbours/.
//
// The local particles are one subdomain: a cell grid over the domain box, particles sorted
// by cell once per step (the second force evaluation reuses that order; a particle drifts
// a fraction of a percent of h in half a step, so no pair within the support is missed).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "hydrosph/solver.h"
#include "physics/forces.h"
#include "physics/integrators.h"
#include "physics/no_slip_adami2012.h"
#include "physics/probes.h"
#include "physics/time_step.h"
#include "solver/device_array.h"
#include "solver/grid_setup.h"
#include "solver/model_dispatch.h"

namespace hydrosph {

template <class T>
struct Gather {
  T* out;
  const T* in;
  const uint32_t* perm;
  HYDROSPH_HD void operator()(uint32_t i) const { out[i] = in[perm[i]]; }
};

struct ExtractKeys {
  const float4v* poscell;
  uint32_t* keys;
  uint32_t* perm;
  HYDROSPH_HD void operator()(uint32_t i) const {
    keys[i] = float_as_uint(poscell[i].w);
    perm[i] = i;
  }
};

struct Rebin {
  double3v* pos;
  float4v* poscell;
  uint32_t* error_flag;
  CellGrid grid;
  HYDROSPH_HD void operator()(uint32_t i) const {
    double3v x = pos[i];
    bool outside;
    poscell[i] = grid.locate(x, outside);
    pos[i] = x;
    if (outside) raise_flag(error_flag, kErrOutside);
  }
};

template <class B>
class SolverImpl final : public Solver {
 public:
  SolverImpl(const Case& c, const SolverOptions&)
      : cfg_(c.config),
        probes_(c.probes),
        no_slip_(c.config.viscosity != ViscosityType::artificial &&
                 c.config.wall_velocity == WallVelocity::adami2012),
        sps_(c.config.viscosity == ViscosityType::laminar_sps) {
    grid_ = make_cell_grid(cfg_);
    phys_ = PhysicsParams::from(cfg_);
    n_ = uint32_t(c.particles.size());
    const size_t need = estimate_device_bytes(c);
    size_t avail = B::free_memory();
    // HYDROSPH_MEMORY_LIMIT_MB caps what the solver may take (a GPU shared with others, and
    // the tests of this check).
    if (const char* lim = std::getenv("HYDROSPH_MEMORY_LIMIT_MB"))
      avail = std::min(avail, size_t(std::strtod(lim, nullptr) * 1024.0 * 1024.0));
    if (need > avail) {
      std::ostringstream m;
      m << "the case needs about " << need / (1024.0 * 1024.0) << " MiB of " << B::name
        << " memory (" << n_ << " particles, " << grid_.ncells << " cells) but only "
        << avail / (1024.0 * 1024.0) << " MiB are free";
      throw ResourceError(m.str());
    }
    allocate();
    if (c.planes.size() > 0) upload_planes(c.planes);
    HostState s;
    const auto& p = c.particles;
    s.position = p.position;
    s.velocity.assign(p.velocity.begin(), p.velocity.end());
    s.density.assign(p.density.begin(), p.density.end());
    s.mass.assign(p.mass.begin(), p.mass.end());
    s.kind = p.kind;
    s.group = p.group;
    s.id.resize(n_);
    for (uint32_t i = 0; i < n_; ++i) s.id[i] = int32_t(i);
    restore(s, SolverClock{});
  }

  void restore(const HostState& s, const SolverClock& clock) override {
    if (s.size() != n_) throw InputError("checkpoint: particle count differs from the case");
    std::vector<double3v> pos(n_);
    std::vector<float4v> vr(n_);
    for (uint32_t i = 0; i < n_; ++i) {
      pos[i] = double3v{s.position[3 * i], s.position[3 * i + 1], s.position[3 * i + 2]};
      vr[i] = float4v{s.velocity[3 * i], s.velocity[3 * i + 1], s.velocity[3 * i + 2], s.density[i]};
    }
    pos_a_.upload(pos.data(), n_);
    velrho_a_.upload(vr.data(), n_);
    mass_.upload(s.mass.data(), n_);
    kind_.upload(s.kind.data(), n_);
    group_.upload(s.group.data(), n_);
    id_.upload(s.id.data(), n_);
    B::fill_zero(flag_.data(), sizeof(uint32_t));
    B::for_each(n_, Rebin{pos_a_.data(), poscell_.data(), flag_.data(), grid_});
    clock_ = clock;
    B::synchronize();
  }

  void step(ProbeSample* sample) override {
    sort_by_cell();
    forces(velrho_a_);
    const double dt_star = time_step();
    if (sample) *sample = sample_probes();
    double dt;
    if (cfg_.dt_fixed > 0)
      dt = cfg_.dt_fixed;
    else if (cfg_.integrator == IntegratorType::predictor_corrector && clock_.dt_next > 0)
      dt = clock_.dt_next;  // report section 2.3: dt_n chosen at the end of step n-1
    else
      dt = dt_star;
    const double remaining = cfg_.t_end - clock_.time;
    if (remaining > 0 && dt >= remaining) dt = remaining;  // land on t_end exactly
    last_dt_ = dt;
    if (sample) sample->dt = dt;
    StageArgs sa{pos_a_.data(), velrho_a_.data(), pos_b_.data(), velrho_b_.data(),
                 poscell_.data(), ace_.data(), kind_.data(), flag_.data(), dt,
                 float(cfg_.rho0)};
    B::for_each(n_, Predictor{sa, grid_, cfg_.integrator == IntegratorType::predictor_corrector});
    forces(velrho_b_);
    const double dt_2star = cfg_.integrator == IntegratorType::predictor_corrector ? time_step() : 0;
    if (cfg_.integrator == IntegratorType::predictor_corrector)
      B::for_each(n_, CorrectorPC{sa, grid_});
    else
      B::for_each(n_, CorrectorSymplectic{sa, grid_});
    clock_.time += dt;
    clock_.step += 1;
    if (cfg_.integrator == IntegratorType::predictor_corrector)
      clock_.dt_next = std::min(dt_star, dt_2star);
    B::synchronize();
  }

  ProbeSample sample_now() override {
    sort_by_cell();
    forces(velrho_a_);
    const double dt = time_step();
    ProbeSample s = sample_probes();
    s.dt = dt;
    return s;
  }

  void download(HostState& s) override {
    std::vector<double3v> pos(n_);
    std::vector<float4v> vr(n_);
    pos_a_.download(pos.data(), n_);
    velrho_a_.download(vr.data(), n_);
    s.position.resize(3 * size_t(n_));
    s.velocity.resize(3 * size_t(n_));
    s.density.resize(n_);
    s.mass.resize(n_);
    s.kind.resize(n_);
    s.group.resize(n_);
    s.id.resize(n_);
    for (uint32_t i = 0; i < n_; ++i) {
      s.position[3 * i] = pos[i].x;
      s.position[3 * i + 1] = pos[i].y;
      s.position[3 * i + 2] = pos[i].z;
      s.velocity[3 * i] = vr[i].x;
      s.velocity[3 * i + 1] = vr[i].y;
      s.velocity[3 * i + 2] = vr[i].z;
      s.density[i] = vr[i].w;
    }
    mass_.download(s.mass.data(), n_);
    kind_.download(s.kind.data(), n_);
    group_.download(s.group.data(), n_);
    id_.download(s.id.data(), n_);
  }

  SolverClock clock() const override { return clock_; }
  unsigned error_flags() override {
    uint32_t f = 0;
    flag_.download(&f, 1);
    return f;
  }
  double last_dt() const override { return last_dt_; }
  long long force_evaluations() const override { return force_evals_; }
  size_t peak_bytes() const override { return tally_.peak; }
  size_t bytes_per_particle() const override { return per_particle_bytes(); }
  std::string backend() const override { return B::name; }
  std::string device() const override { return B::device_name(); }

 private:
  static size_t per_particle_bytes() { return kDeviceBytesPerParticle; }

  void allocate() {
    pos_a_.allocate(n_, tally_);
    pos_b_.allocate(n_, tally_);
    pos_spare_.allocate(n_, tally_);
    velrho_a_.allocate(n_, tally_);
    velrho_b_.allocate(n_, tally_);
    f4_spare_.allocate(n_, tally_);
    poscell_.allocate(n_, tally_);
    ace_.allocate(n_, tally_);
    dtterm_.allocate(n_, tally_);
    mass_.allocate(n_, tally_);
    mass_spare_.allocate(n_, tally_);
    kind_.allocate(n_, tally_);
    kind_spare_.allocate(n_, tally_);
    group_.allocate(n_, tally_);
    id_.allocate(n_, tally_);
    i32_spare_.allocate(n_, tally_);
    keys_.allocate(n_, tally_);
    keys_alt_.allocate(n_, tally_);
    perm_.allocate(n_, tally_);
    perm_alt_.allocate(n_, tally_);
    cell_start_.allocate(size_t(grid_.ncells) + 1, tally_);
    flag_.allocate(1, tally_);
    if (no_slip_) ghost_.allocate(n_, tally_);
    if (sps_) tau_.allocate(n_, tally_);
    // Probe sample points: gauges are sampled every dp/2 along their vertical line.
    std::vector<double3v> gpts;
    gauge_offsets_.assign(1, 0);
    for (size_t g = 0; g < probes_.gauges(); ++g) {
      const double x = probes_.gauge_position[3 * g], y = probes_.gauge_position[3 * g + 1];
      const double z0 = probes_.gauge_position[3 * g + 2], z1 = probes_.gauge_z_max[g];
      const double dz = 0.5 * cfg_.dp;
      const int k = std::max(1, int(std::floor((z1 - z0) / dz)) + 1);
      for (int s = 0; s < k; ++s) gpts.push_back(double3v{x, cfg_.dimension == 2 ? 0.0 : y, z0 + s * dz});
      gauge_offsets_.push_back(gauge_offsets_.back() + k);
    }
    gauge_points_.allocate(std::max<size_t>(gpts.size(), 1), tally_);
    gauge_frac_.allocate(std::max<size_t>(gpts.size(), 1), tally_);
    if (!gpts.empty()) gauge_points_.upload(gpts.data(), gpts.size());
    std::vector<double3v> ppts;
    for (size_t q = 0; q < probes_.points(); ++q)
      ppts.push_back(double3v{probes_.point_position[3 * q],
                              cfg_.dimension == 2 ? 0.0 : probes_.point_position[3 * q + 1],
                              probes_.point_position[3 * q + 2]});
    point_pos_.allocate(std::max<size_t>(ppts.size(), 1), tally_);
    point_out_.allocate(std::max<size_t>(ppts.size(), 1), tally_);
    if (!ppts.empty()) point_pos_.upload(ppts.data(), ppts.size());
  }

  // Planes as (n, n . point) in double (physics/lennard_jones_monaghan1994.h).
  void upload_planes(const CasePlanes& pl) {
    std::vector<LjPlane> v(pl.size());
    for (size_t k = 0; k < pl.size(); ++k) {
      const double* n = &pl.normal[3 * k];
      const double* x = &pl.point[3 * k];
      v[k] = LjPlane{n[0], n[1], n[2], n[0] * x[0] + n[1] * x[1] + n[2] * x[2]};
    }
    planes_.allocate(v.size(), tally_);
    planes_.upload(v.data(), v.size());
    nplanes_ = uint32_t(v.size());
  }

  void sort_by_cell() {
    B::for_each(n_, ExtractKeys{poscell_.data(), keys_.data(), perm_.data()});
    B::sort_pairs(keys_.ptr(), perm_.ptr(), keys_alt_.ptr(), perm_alt_.ptr(), n_, grid_.ncells, ws_);
    const uint32_t* perm = perm_.data();
    B::for_each(n_, Gather<double3v>{pos_spare_.data(), pos_a_.data(), perm});
    pos_a_.swap(pos_spare_);
    B::for_each(n_, Gather<float4v>{f4_spare_.data(), velrho_a_.data(), perm});
    velrho_a_.swap(f4_spare_);
    B::for_each(n_, Gather<float4v>{f4_spare_.data(), poscell_.data(), perm});
    poscell_.swap(f4_spare_);
    B::for_each(n_, Gather<float>{mass_spare_.data(), mass_.data(), perm});
    mass_.swap(mass_spare_);
    B::for_each(n_, Gather<uint8_t>{kind_spare_.data(), kind_.data(), perm});
    kind_.swap(kind_spare_);
    B::for_each(n_, Gather<int32_t>{i32_spare_.data(), group_.data(), perm});
    group_.swap(i32_spare_);
    B::for_each(n_, Gather<int32_t>{i32_spare_.data(), id_.data(), perm});
    id_.swap(i32_spare_);
    if (n_ == 0) {
      B::fill_zero(cell_start_.data(), (size_t(grid_.ncells) + 1) * sizeof(uint32_t));
    } else {
      B::for_each(n_, CellStartFill{keys_.data(), cell_start_.data(), n_, grid_.ncells});
    }
  }

  void forces(DeviceArray<B, float4v>& velrho) {
    if (no_slip_) {
      dispatch_kernel_only(cfg_, [&](auto kern) {
        B::for_each(n_, NoSlipGhostVelocity<decltype(kern)>{poscell_.data(), velrho.data(), kind_.data(),
                                                            cell_start_.data(), ghost_.data(), grid_,
                                                            kern, phys_.support2});
      });
    }
    if (sps_) {
      // SPS stresses of this state, before the forces that take their divergence
      dispatch_kernel_only(cfg_, [&](auto kern) {
        B::for_each(n_, SpsStress<decltype(kern)>{poscell_.data(), velrho.data(), mass_.data(), kind_.data(),
                                                  cell_start_.data(), tau_.data(), grid_, kern,
                                                  phys_.support2, phys_.sps});
      });
    }
    ForcesArgs fa{poscell_.data(), velrho.data(), mass_.data(), kind_.data(), cell_start_.data(),
                  ace_.data(), dtterm_.data(), no_slip_ ? ghost_.data() : nullptr,
                  sps_ ? tau_.data() : nullptr, nplanes_ ? planes_.data() : nullptr, nplanes_, n_,
                  probes_.forces() > 0};
    dispatch_models(cfg_, [&](auto m) {
      using M = decltype(m);
      using K = typename M::Kernel;
      B::for_each(n_, ForcesEvaluator<M::D, K, M::Visc, M::Diff>{fa, grid_, phys_, K(cfg_.h)});
    });
    ++force_evals_;
  }

  double time_step() {
    const float2v m = B::max2(dtterm_.data(), n_, ws_);
    return adaptive_time_step(cfg_, m.x, m.y);
  }

  ProbeSample sample_probes() {
    ProbeSample s;
    s.time = clock_.time;
    s.step = clock_.step;
    s.dt = clock_.dt_next;
    s.n_particles = n_;
    const float4v* vr = velrho_a_.data();
    const float* m = mass_.data();
    const uint8_t* k = kind_.data();
    s.kinetic_energy = B::sum(n_, FluidKineticEnergy{vr, m, k});
    s.total_mass = B::sum(n_, FluidMass{m, k});
    s.max_density_error = B::max(n_, FluidDensityError{vr, k, float(1.0 / cfg_.rho0)});
    s.max_speed = B::max(n_, FluidSpeed{vr, k});
    InterpArgs ia{poscell_.data(), vr, m, k, cell_start_.data()};
    const size_t ng = gauge_offsets_.back();
    if (ng) {
      dispatch_kernel_only(cfg_, [&](auto kern) {
        B::for_each(uint32_t(ng), FluidFraction<decltype(kern)>{ia, grid_, kern, phys_.support2,
                                                               gauge_points_.data(),
                                                               gauge_frac_.data()});
      });
      std::vector<float> frac(ng);
      gauge_frac_.download(frac.data(), ng);
      s.gauge_level.resize(probes_.gauges());
      for (size_t g = 0; g < probes_.gauges(); ++g) {
        const double z0 = probes_.gauge_position[3 * g + 2];
        s.gauge_level[g] = gauge_level_from_fraction(frac.data() + gauge_offsets_[g],
                                                     gauge_offsets_[g + 1] - gauge_offsets_[g],
                                                     z0, 0.5 * cfg_.dp);
      }
    }
    const size_t np = probes_.points();
    if (np) {
      dispatch_kernel_only(cfg_, [&](auto kern) {
        B::for_each(uint32_t(np), PointInterpolation<decltype(kern)>{ia, grid_, kern, phys_,
                                                                    point_pos_.data(),
                                                                    point_out_.data()});
      });
      std::vector<float4v> out(np);
      point_out_.download(out.data(), np);
      for (size_t q = 0; q < np; ++q) {
        s.point_velocity.insert(s.point_velocity.end(), {out[q].x, out[q].y, out[q].z});
        s.point_pressure.push_back(out[q].w);
      }
    }
    for (size_t f = 0; f < probes_.forces(); ++f) {
      const double3v c{probes_.force_center[3 * f], probes_.force_center[3 * f + 1],
                       probes_.force_center[3 * f + 2]};
      for (int comp = 0; comp < 6; ++comp) {
        const double v = B::sum(n_, GroupForceComponent{pos_a_.data(), ace_.data(), m, k,
                                                        group_.data(), probes_.force_group[f],
                                                        comp, c});
        (comp < 3 ? s.force : s.torque).push_back(v);
      }
    }
    return s;
  }

  CaseConfig cfg_;
  CaseProbes probes_;
  CellGrid grid_;
  PhysicsParams phys_;
  uint32_t n_ = 0;
  SolverClock clock_;
  double last_dt_ = 0;
  long long force_evals_ = 0;
  MemoryTally tally_;
  typename B::Workspace ws_;
  DeviceArray<B, double3v> pos_a_, pos_b_, pos_spare_;
  bool no_slip_ = false, sps_ = false;
  DeviceArray<B, SymTensor> tau_;   // laminar_sps only
  DeviceArray<B, LjPlane> planes_;  // only when the case has /planes
  uint32_t nplanes_ = 0;
  DeviceArray<B, float4v> velrho_a_, velrho_b_, f4_spare_, poscell_, ace_, ghost_;
  DeviceArray<B, float2v> dtterm_;
  DeviceArray<B, float> mass_, mass_spare_;
  DeviceArray<B, uint8_t> kind_, kind_spare_;
  DeviceArray<B, int32_t> group_, id_, i32_spare_;
  DeviceArray<B, uint32_t> keys_, keys_alt_, perm_, perm_alt_, cell_start_, flag_;
  std::vector<size_t> gauge_offsets_;
  DeviceArray<B, double3v> gauge_points_, point_pos_;
  DeviceArray<B, float> gauge_frac_;
  DeviceArray<B, float4v> point_out_;
};

}  // namespace hydrosph
