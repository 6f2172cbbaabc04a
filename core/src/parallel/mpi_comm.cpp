// MPI_COMM_WORLD behind the Comm interface (Open MPI). Halo data are staged through host
// buffers; whether the library is CUDA-aware is detected (MPIX_Query_cuda_support) and
// reported, for the device-buffer path of a later version.
#include <mpi.h>
#if __has_include(<mpi-ext.h>)
#include <mpi-ext.h>
#endif

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <utility>

#include "hydrosph/comm.h"

namespace hydrosph {

namespace {

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI error in ") + what);
}

// Requests and buffers of an exchange in flight.
struct Pending final : PendingExchange {
  std::vector<std::vector<char>> out, in;
  std::vector<MPI_Request> req;  // the receives first, then the sends
  std::vector<size_t> recv_of;   // per receive request: its neighbour
  size_t receives = 0;
  ~Pending() override {
    // Never finished: an exception is unwinding the step and the job is ending (every
    // rank exits or MPI_Abort ends it). MPI may still read and write these buffers, so
    // they are left to it instead of being freed under it.
    if (!req.empty()) {
      (void)new std::vector<std::vector<char>>(std::move(out));
      (void)new std::vector<std::vector<char>>(std::move(in));
    }
  }
};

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
  std::vector<std::vector<char>> exchange(const std::vector<int>& ranks, std::vector<std::vector<char>> out) override {
    const size_t k = ranks.size();
    std::vector<uint64_t> size_out(k), size_in(k, 0);
    std::vector<MPI_Request> req;
    for (size_t q = 0; q < k; ++q) {
      size_out[q] = out[q].size();
      req.emplace_back();
      check(MPI_Irecv(&size_in[q], 1, MPI_UINT64_T, ranks[q], 4, MPI_COMM_WORLD, &req.back()), "size exchange");
      req.emplace_back();
      check(MPI_Isend(&size_out[q], 1, MPI_UINT64_T, ranks[q], 4, MPI_COMM_WORLD, &req.back()), "size exchange");
    }
    if (!req.empty()) check(MPI_Waitall(int(req.size()), req.data(), MPI_STATUSES_IGNORE), "size exchange");
    return exchange_finish(exchange_start(ranks, std::move(out), std::vector<size_t>(size_in.begin(), size_in.end())));
  }
  std::unique_ptr<PendingExchange> exchange_start(const std::vector<int>& ranks, std::vector<std::vector<char>> out,
                                                  const std::vector<size_t>& in_bytes) override {
    const size_t k = ranks.size();
    auto p = std::make_unique<Pending>();
    p->out = std::move(out);
    p->in.resize(k);
    // MPI counts are int: large halos go in chunks of 1 GiB (messages of one pair and tag
    // arrive in the order they were posted, and both sides cut the same sizes alike)
    const size_t chunk = size_t(1) << 30;
    for (size_t q = 0; q < k; ++q) {
      p->in[q].resize(in_bytes[q]);
      for (size_t off = 0; off < p->in[q].size(); off += chunk) {
        p->req.emplace_back();
        p->recv_of.push_back(q);
        check(MPI_Irecv(p->in[q].data() + off, int(std::min(chunk, p->in[q].size() - off)), MPI_BYTE, ranks[q], 5,
                        MPI_COMM_WORLD, &p->req.back()),
              "halo exchange");
      }
    }
    p->receives = p->req.size();
    for (size_t q = 0; q < k; ++q)
      for (size_t off = 0; off < p->out[q].size(); off += chunk) {
        p->req.emplace_back();
        check(MPI_Isend(p->out[q].data() + off, int(std::min(chunk, p->out[q].size() - off)), MPI_BYTE, ranks[q], 5,
                        MPI_COMM_WORLD, &p->req.back()),
              "halo exchange");
      }
    return p;
  }
  std::vector<std::vector<char>> exchange_finish(std::unique_ptr<PendingExchange> pe) override {
    Pending& p = static_cast<Pending&>(*pe);
    std::vector<MPI_Status> st(p.req.size());
    if (!p.req.empty()) check(MPI_Waitall(int(p.req.size()), p.req.data(), st.data()), "halo exchange");
    p.req.clear();
    // what actually arrived (a sender short of the announced size leaves the tail unused)
    std::vector<size_t> got(p.in.size(), 0);
    for (size_t r = 0; r < p.receives; ++r) {
      int n = 0;
      check(MPI_Get_count(&st[r], MPI_BYTE, &n), "halo exchange count");
      got[p.recv_of[r]] += size_t(n);
    }
    for (size_t q = 0; q < p.in.size(); ++q) p.in[q].resize(got[q]);
    return std::move(p.in);
  }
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
#if defined(MPIX_CUDA_AWARE_SUPPORT)
    if (MPIX_Query_cuda_support()) return "host-staged (the MPI library is CUDA-aware; device buffers not used yet)";
#endif
    return "host-staged (the MPI library is not CUDA-aware)";
  }

 private:
  int rank_ = 0, size_ = 1;
  bool owner_ = false;
};

}  // namespace

std::unique_ptr<Comm> make_mpi_comm(int* argc, char*** argv) { return std::make_unique<MpiComm>(argc, argv); }
bool mpi_built() { return true; }

}  // namespace hydrosph
