// MPI_COMM_WORLD behind the Comm interface (Open MPI). The exchanges take the buffers
// they are given; whether they may be CUDA device memory is asked of the library at run
// time (MPIX_Query_cuda_support, Open MPI's extension: mpi-ext.h).
#include <mpi.h>
#if __has_include(<mpi-ext.h>)
#include <mpi-ext.h>
#endif

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <utility>

#include "hydrosph/comm.h"

namespace hydrosph {

namespace {

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI error in ") + what);
}

// Requests of an exchange in flight. Should it never be finished (an exception unwinding
// the step, the job ending: every rank exits or MPI_Abort ends it), the buffers it was
// given belong to the solver, whose state is abandoned with it.
struct Pending final : PendingExchange {
  std::vector<MPI_Request> req;  // the receives first, then the sends
  std::vector<size_t> recv_of;   // per receive request: its neighbour
  size_t receives = 0, neighbours = 0;
};

// MPI counts are int: large messages go in chunks of 1 GiB (messages of one pair and tag
// arrive in the order they were posted, and both sides cut the same sizes alike).
constexpr size_t kChunk = size_t(1) << 30;

class MpiComm final : public Comm {
 public:
  MpiComm(int* argc, char*** argv) {
    int init = 0;
    MPI_Initialized(&init);
    if (!init) {
      check(MPI_Init(argc, argv), "MPI_Init");
      owner_ = true;
    }
    // errors return codes (checked) instead of aborting silently
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
#if defined(MPIX_CUDA_AWARE_SUPPORT) && MPIX_CUDA_AWARE_SUPPORT
    // built with CUDA support (Open MPI 4.1 answers how it was built; the solver decides
    // over all ranks together)
    cuda_aware_ = MPIX_Query_cuda_support() == 1;
#endif
  }
  ~MpiComm() override {
    if (owner_) MPI_Finalize();
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void max(float* v, int n) override {
    check(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_FLOAT, MPI_MAX, MPI_COMM_WORLD), "max");
  }
  void max(double* v, int n) override {
    check(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD), "max");
  }
  void sum(double* v, int n) override {
    check(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD), "sum");
  }
  void sum(long long* v, int n) override {
    check(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD), "sum");
  }
  unsigned bit_or(unsigned v) override {
    check(MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_UNSIGNED, MPI_BOR, MPI_COMM_WORLD), "or");
    return v;
  }
  long long exclusive_sum(long long v) override {
    long long r = 0;
    check(MPI_Exscan(&v, &r, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD), "exscan");
    return rank_ == 0 ? 0 : r;
  }
  int broadcast(int v) override {
    check(MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD), "broadcast");
    return v;
  }
  std::vector<size_t> exchange_sizes(const std::vector<int>& ranks, const std::vector<size_t>& out_bytes) override {
    const size_t k = ranks.size();
    std::vector<uint64_t> size_out(out_bytes.begin(), out_bytes.end()), size_in(k, 0);
    std::vector<MPI_Request> req;
    for (size_t q = 0; q < k; ++q) {
      req.emplace_back();
      check(MPI_Irecv(&size_in[q], 1, MPI_UINT64_T, ranks[q], 4, MPI_COMM_WORLD, &req.back()), "size exchange");
      req.emplace_back();
      check(MPI_Isend(&size_out[q], 1, MPI_UINT64_T, ranks[q], 4, MPI_COMM_WORLD, &req.back()), "size exchange");
    }
    if (!req.empty()) check(MPI_Waitall(int(req.size()), req.data(), MPI_STATUSES_IGNORE), "size exchange");
    return std::vector<size_t>(size_in.begin(), size_in.end());
  }
  std::unique_ptr<PendingExchange> exchange_start(const std::vector<int>& ranks, const std::vector<ConstBytes>& out,
                                                  const std::vector<Bytes>& in) override {
    const size_t k = ranks.size();
    auto p = std::make_unique<Pending>();
    p->neighbours = k;
    for (size_t q = 0; q < k; ++q)
      for (size_t off = 0; off < in[q].bytes; off += kChunk) {
        p->req.emplace_back();
        p->recv_of.push_back(q);
        check(MPI_Irecv(static_cast<char*>(in[q].data) + off, int(std::min(kChunk, in[q].bytes - off)), MPI_BYTE,
                        ranks[q], 5, MPI_COMM_WORLD, &p->req.back()),
              "halo exchange");
      }
    p->receives = p->req.size();
    for (size_t q = 0; q < k; ++q)
      for (size_t off = 0; off < out[q].bytes; off += kChunk) {
        p->req.emplace_back();
        check(MPI_Isend(static_cast<const char*>(out[q].data) + off, int(std::min(kChunk, out[q].bytes - off)),
                        MPI_BYTE, ranks[q], 5, MPI_COMM_WORLD, &p->req.back()),
              "halo exchange");
      }
    return p;
  }
  std::vector<size_t> exchange_finish(std::unique_ptr<PendingExchange> pe) override {
    Pending& p = static_cast<Pending&>(*pe);
    std::vector<MPI_Status> st(p.req.size());
    if (!p.req.empty()) check(MPI_Waitall(int(p.req.size()), p.req.data(), st.data()), "halo exchange");
    p.req.clear();
    // what actually arrived (a sender short of the announced size leaves the tail unused)
    std::vector<size_t> got(p.neighbours, 0);
    for (size_t r = 0; r < p.receives; ++r) {
      int n = 0;
      check(MPI_Get_count(&st[r], MPI_BYTE, &n), "halo exchange count");
      got[p.recv_of[r]] += size_t(n);
    }
    return got;
  }
  bool device_memory() const override { return cuda_aware_; }
  std::vector<char> gather(const void* data, size_t bytes) override {
    long long n = (long long)bytes;
    std::vector<long long> sizes(rank_ == 0 ? size_ : 0);
    check(MPI_Gather(&n, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD), "gather sizes");
    std::vector<char> all;
    if (rank_ == 0) {
      size_t total = 0;
      for (long long s : sizes) total += size_t(s);
      all.resize(total);
      size_t off = 0;
      for (int r = 0; r < size_; ++r) {
        if (r == 0) {
          std::copy(static_cast<const char*>(data), static_cast<const char*>(data) + bytes, all.data());
        } else if (sizes[r]) {
          check(MPI_Recv(all.data() + off, int(sizes[r]), MPI_BYTE, r, 3, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
                "gather");
        }
        off += size_t(sizes[r]);
      }
    } else if (bytes) {
      check(MPI_Send(data, int(bytes), MPI_BYTE, 0, 3, MPI_COMM_WORLD), "gather");
    }
    return all;
  }
  [[noreturn]] void abort(int code) override {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::exit(code);
  }
  std::string transport() const override {
    return cuda_aware_ ? "the MPI library is CUDA-aware" : "the MPI library is not CUDA-aware";
  }

 private:
  int rank_ = 0, size_ = 1;
  bool owner_ = false;
  bool cuda_aware_ = false;  // MPIX_Query_cuda_support() after MPI_Init
};

}  // namespace

std::unique_ptr<Comm> make_mpi_comm(int* argc, char*** argv) { return std::make_unique<MpiComm>(argc, argv); }
bool mpi_built() { return true; }

}  // namespace hydrosph
