// The CUDA backend's instantiation of the step loop.
#include <cstdlib>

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
  int dev = o.device;
  if (dev < 0) {
    // one GPU per rank of a node (Open MPI's node-local rank); several ranks may share one
    const char* lr = std::getenv("OMPI_COMM_WORLD_LOCAL_RANK");
    dev = lr ? std::atoi(lr) % n : 0;
  }
  if (dev >= n)
    throw ResourceError("--device " + std::to_string(dev) + ": only " + std::to_string(n) +
                        " CUDA device(s) present");
  cuda_check(cudaSetDevice(dev), "cudaSetDevice");
  return std::make_unique<SolverImpl<CudaBackend>>(c, o);
}

}  // namespace hydrosph
