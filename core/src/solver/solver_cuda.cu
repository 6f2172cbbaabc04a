// The CUDA backend's instantiation of the step loop.
#include "backend/cuda_backend.cuh"
#include "solver/solver_impl.h"

namespace hydrosph {

bool cuda_available() {
  int n = 0;
  return cudaGetDeviceCount(&n) == cudaSuccess && n > 0;
}

std::unique_ptr<Solver> make_cuda_solver(const Case& c, const SolverOptions& o) {
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess || n == 0)
    throw ResourceError("no CUDA device is available (use --backend cpu)");
  if (o.device < 0 || o.device >= n)
    throw ResourceError("--device " + std::to_string(o.device) + ": only " + std::to_string(n) +
                        " CUDA device(s) present");
  cuda_check(cudaSetDevice(o.device), "cudaSetDevice");
  return std::make_unique<SolverImpl<CudaBackend>>(c, o);
}

}  // namespace hydrosph
