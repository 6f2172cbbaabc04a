// The ranks of a run: one per GPU (or CPU process) under Open MPI, or one alone. The
// solver talks to its neighbours and reduces through this interface only, so the step
// loop does not depend on MPI; a build without MPI has the serial communicator.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace hydrosph {

// A buffer of an exchange: `bytes` bytes at `data`.
struct Bytes {
  void* data;
  size_t bytes;
};
struct ConstBytes {
  const void* data;
  size_t bytes;
};

// An exchange in flight (Comm::exchange_start), until Comm::exchange_finish.
class PendingExchange {
 public:
  virtual ~PendingExchange() = default;
};

class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Reductions over all ranks, in place (every rank gets the result).
  virtual void max(float* v, int n) = 0;
  virtual void max(double* v, int n) = 0;
  virtual void sum(double* v, int n) = 0;
  virtual void sum(long long* v, int n) = 0;
  virtual unsigned bit_or(unsigned v) = 0;
  virtual long long exclusive_sum(long long v) = 0;  // sum over lower ranks
  virtual int broadcast(int v) = 0;                  // rank 0's value
  // The halo exchanges: out[k] goes to ranks[k] and what ranks[k] sends lands in in[k],
  // for every k at once. The neighbour relation must be symmetric: every rank lists the
  // ranks that list it. The buffers are host memory, or device memory where
  // device_memory() says that MPI reads and writes it (a CUDA-aware library); the solver
  // stages through host buffers otherwise.
  //
  // exchange_sizes: out_bytes[k] to ranks[k], the sizes ranks[k] will send back (for the
  // exchanges whose sizes the receiver cannot know; all nonblocking, so no order of
  // neighbours can deadlock).
  virtual std::vector<size_t> exchange_sizes(const std::vector<int>& ranks, const std::vector<size_t>& out_bytes) = 0;
  // Posts every receive (in[k].bytes, the announced size) and then every send,
  // nonblocking, and returns at once, so that work can run while the messages travel; the
  // buffers must stay untouched until exchange_finish. One exchange in flight at a time.
  virtual std::unique_ptr<PendingExchange> exchange_start(const std::vector<int>& ranks,
                                                          const std::vector<ConstBytes>& out,
                                                          const std::vector<Bytes>& in) = 0;
  // Waits for every send and receive of p; result k is the number of bytes ranks[k] sent
  // (fewer than announced is possible, more is an error).
  virtual std::vector<size_t> exchange_finish(std::unique_ptr<PendingExchange> p) = 0;
  // Whether exchange_start may be given CUDA device memory: the library says it is
  // CUDA-aware (Open MPI's MPIX_Query_cuda_support; in Open MPI 4.1 this is how it was
  // built, whether or not the CUDA driver can be loaded).
  virtual bool device_memory() const = 0;
  // Concatenates every rank's bytes on rank 0 in rank order (others get nothing).
  virtual std::vector<char> gather(const void* data, size_t bytes) = 0;
  // Ends every rank of the job with this exit code (a failure seen by one rank only).
  [[noreturn]] virtual void abort(int code) = 0;
  // What the library can take, for the log's halo transport line: whether it is
  // CUDA-aware (the solver names the path it chose, Solver::halo_transport).
  virtual std::string transport() const = 0;
};

std::unique_ptr<Comm> make_serial_comm();
// Whether the step overlaps halo transfers with the force evaluation: on unless the
// environment variable HYDROSPH_MPI_OVERLAP is "0" (the benchmark measures both; the
// results are bit-identical either way).
bool overlap_transfers();
// Whether halo buffers are staged through host copies even where MPI could take the
// backend's own (the CPU backend's memory, a CUDA-aware library): HYDROSPH_MPI_STAGING=1
// (the tests compare both ways; the results are bit-identical).
bool staging_forced();
// MPI_COMM_WORLD; initialises MPI (and finalises it when destroyed). Null in a build
// without MPI.
std::unique_ptr<Comm> make_mpi_comm(int* argc, char*** argv);
bool mpi_built();

}  // namespace hydrosph
