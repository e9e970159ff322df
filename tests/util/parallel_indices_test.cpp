#include "util/parallel_indices.hpp"

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace probedeform {
namespace {

TEST(ParallelIndices, VisitsEveryIndexOnce) {
  const std::size_t n = 10'007;
  std::vector<std::atomic<int>> visits(n);
  parallel_indices(n, [&](std::size_t i) { ++visits[i]; });
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(visits[i].load(), 1) << i;
  parallel_indices(0, [](std::size_t) { FAIL() << "no index to visit"; });
}

// Whatever the threads' timing, the error is the serial loop's: the lowest index's.
TEST(ParallelIndices, RethrowsTheLowestIndexsError) {
  for (int trial = 0; trial < 20; ++trial) {
    try {
      parallel_indices(5'000, [](std::size_t i) {
        if (i == 4'321 || i == 1'234 || i == 2'999) throw std::runtime_error("probe " + std::to_string(i));
      });
      FAIL() << "no error";
    } catch (const std::runtime_error& error) {
      ASSERT_EQ(std::string(error.what()), "probe 1234");
    }
  }
}

}  // namespace
}  // namespace probedeform
