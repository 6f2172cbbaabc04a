// The CPU backend's instantiation of the step loop (OpenMP).
#include <omp.h>

#include "backend/cpu_backend.h"
#include "solver/solver_impl.h"

namespace hydrosph {

std::unique_ptr<Solver> make_cpu_solver(const Case& c, const SolverOptions& o) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  return std::make_unique<SolverImpl<CpuBackend>>(c, o);
}

}  // namespace hydrosph
