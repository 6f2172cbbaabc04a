// One rank alone: every reduction is the identity, nothing is ever exchanged.
#include <cstdlib>
#include <cstring>

#include "hydrosph/comm.h"

namespace hydrosph {

namespace {

struct SerialPending final : PendingExchange {
  size_t k = 0;
};

class SerialComm final : public Comm {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void max(float*, int) override {}
  void max(double*, int) override {}
  void sum(double*, int) override {}
  void sum(long long*, int) override {}
  unsigned bit_or(unsigned v) override { return v; }
  long long exclusive_sum(long long) override { return 0; }
  int broadcast(int v) override { return v; }
  // a lone rank has no neighbours: nothing is sent, nothing arrives
  std::vector<size_t> exchange_sizes(const std::vector<int>& ranks, const std::vector<size_t>&) override {
    return std::vector<size_t>(ranks.size(), 0);
  }
  std::unique_ptr<PendingExchange> exchange_start(const std::vector<int>& ranks, const std::vector<ConstBytes>&,
                                                  const std::vector<Bytes>&) override {
    auto p = std::make_unique<SerialPending>();
    p->k = ranks.size();
    return p;
  }
  std::vector<size_t> exchange_finish(std::unique_ptr<PendingExchange> p) override {
    return std::vector<size_t>(static_cast<SerialPending&>(*p).k, 0);
  }
  bool device_memory() const override { return false; }
  std::vector<char> gather(const void* data, size_t bytes) override {
    std::vector<char> v(bytes);
    if (bytes) std::memcpy(v.data(), data, bytes);
    return v;
  }
  [[noreturn]] void abort(int code) override { std::exit(code); }
  std::string transport() const override { return "none (one rank)"; }
};

}  // namespace

std::unique_ptr<Comm> make_serial_comm() { return std::make_unique<SerialComm>(); }

bool overlap_transfers() {
  const char* v = std::getenv("HYDROSPH_MPI_OVERLAP");
  return !(v && std::strcmp(v, "0") == 0);
}

bool staging_forced() {
  const char* v = std::getenv("HYDROSPH_MPI_STAGING");
  return v && std::strcmp(v, "1") == 0;
}

}  // namespace hydrosph
