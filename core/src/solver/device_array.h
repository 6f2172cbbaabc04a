// An owning array in the backend's memory, with the byte count kept for the summary.
#pragma once

#include <cstddef>
#include <utility>

namespace hydrosph {

struct MemoryTally {
  size_t current = 0, peak = 0;
  void add(size_t b) {
    current += b;
    if (current > peak) peak = current;
  }
  void sub(size_t b) { current -= b; }
};

template <class B, class T>
class DeviceArray {
 public:
  DeviceArray() = default;
  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;
  ~DeviceArray() { reset(); }

  void allocate(size_t n, MemoryTally& tally) {
    reset();
    tally_ = &tally;
    n_ = n;
    p_ = static_cast<T*>(B::allocate(n * sizeof(T)));
    tally.add(n * sizeof(T));
  }
  void reset() {
    if (p_) {
      B::release(p_);
      if (tally_) tally_->sub(n_ * sizeof(T));
    }
    p_ = nullptr;
    n_ = 0;
  }
  void upload(const T* host, size_t n) { B::to_device(p_, host, n * sizeof(T)); }
  void download(T* host, size_t n) const { B::to_host(host, p_, n * sizeof(T)); }
  void swap(DeviceArray& o) noexcept {
    std::swap(p_, o.p_);
    std::swap(n_, o.n_);
    std::swap(tally_, o.tally_);
  }
  T* data() { return p_; }
  const T* data() const { return p_; }
  T*& ptr() { return p_; }
  size_t size() const { return n_; }

 private:
  T* p_ = nullptr;
  size_t n_ = 0;
  MemoryTally* tally_ = nullptr;
};

}  // namespace hydrosph
