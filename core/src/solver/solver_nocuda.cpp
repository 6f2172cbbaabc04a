// Built when the CUDA backend is off: the factory says so instead of failing at link time.
#include "hydrosph/solver.h"

namespace hydrosph {

bool cuda_available() { return false; }

std::unique_ptr<Solver> make_cuda_solver(const Case&, const SolverOptions&) {
  throw ResourceError("this hydrosph-solve was built without the CUDA backend "
                      "(configure with -DHYDROSPH_CUDA=ON), use --backend cpu");
}

}  // namespace hydrosph
