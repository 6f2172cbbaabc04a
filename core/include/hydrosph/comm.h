// The ranks of a run: one per GPU (or CPU process) under Open MPI, or one alone. The
// solver talks to its neighbours and reduces through this interface only, so the step
// loop does not depend on MPI; a build without MPI has the serial communicator.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace hydrosph {

// An exchange in flight (Comm::exchange_start): it owns the buffers that MPI reads and
// writes until Comm::exchange_finish hands the received bytes back.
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
  // Sends out[k] to ranks[k] and receives what ranks[k] sends back, for every k at once
  // (result k from ranks[k]). The neighbour relation must be symmetric: every rank lists
  // the ranks that list it. Sizes go first; all sends and receives are nonblocking, so
  // no order of neighbours can deadlock.
  virtual std::vector<std::vector<char>> exchange(const std::vector<int>& ranks,
                                                  std::vector<std::vector<char>> out) = 0;
  // exchange() in two halves, so that work can run while the messages travel: posts the
  // receive of in_bytes[k] bytes from ranks[k] and the send of out[k] to ranks[k] for
  // every k, nonblocking, and returns at once. The sizes are known to both sides
  // beforehand (no size round, so every receive is posted before any wait). Same
  // symmetry rule as exchange(); one exchange in flight at a time.
  virtual std::unique_ptr<PendingExchange> exchange_start(const std::vector<int>& ranks,
                                                          std::vector<std::vector<char>> out,
                                                          const std::vector<size_t>& in_bytes) = 0;
  // Waits for every send and receive of p; result k is what ranks[k] sent (a sender that
  // sent fewer bytes than announced gives a shorter result, one that sent more an error).
  virtual std::vector<std::vector<char>> exchange_finish(std::unique_ptr<PendingExchange> p) = 0;
  // Concatenates every rank's bytes on rank 0 in rank order (others get nothing).
  virtual std::vector<char> gather(const void* data, size_t bytes) = 0;
  // Ends every rank of the job with this exit code (a failure seen by one rank only).
  [[noreturn]] virtual void abort(int code) = 0;
  // How halo data travel ("host-staged"; CUDA-aware MPI is detected and reported).
  virtual std::string transport() const = 0;
};

std::unique_ptr<Comm> make_serial_comm();
// Whether the step overlaps halo transfers with the force evaluation: on unless the
// environment variable HYDROSPH_MPI_OVERLAP is "0" (the benchmark measures both; the
// results are bit-identical either way).
bool overlap_transfers();
// MPI_COMM_WORLD; initialises MPI (and finalises it when destroyed). Null in a build
// without MPI.
std::unique_ptr<Comm> make_mpi_comm(int* argc, char*** argv);
bool mpi_built();

}  // namespace hydrosph
