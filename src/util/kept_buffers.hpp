#pragma once
// Buffers kept from one call of a deformer to the next (a grid order and its staged arrays,
// deform/grid_order.hpp, grid_staging.hpp): a frame sequence fills as many bytes every
// frame, and the kernel zeroes each fresh page on its first touch. At 1M points
// (bench_simd_deform reach/grid_order, one thread, before the sort had two passes) the sort
// took 9.6-9.8 ms into fresh buffers, 8.4 ms into reused ones; perf of a whole simd call at
// 10,000 probes had 12% in clear_page_erms under point_grid_order, none after. The price:
// the last call's buffers stay allocated between calls.
//
// Thread-safe: a call that finds the buffers taken by another works with fresh ones (a
// default-constructed Buffers). A copy starts empty.
#include <mutex>
#include <utility>

namespace probedeform {

template <class Buffers>
class KeptBuffers {
 public:
  KeptBuffers() = default;
  KeptBuffers(const KeptBuffers&) {}
  KeptBuffers& operator=(const KeptBuffers&) { return *this; }

  // The buffers given back last (default-constructed if none, or if another call has them).
  Buffers take() {
    const std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return {};
    return std::exchange(kept_, Buffers{});
  }
  // Keeps `buffers` for the next take().
  void give_back(Buffers&& buffers) {
    const std::lock_guard lock(mutex_);
    kept_ = std::move(buffers);
  }

 private:
  std::mutex mutex_;
  Buffers kept_;
};

}  // namespace probedeform
