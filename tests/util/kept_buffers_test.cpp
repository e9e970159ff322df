// KeptBuffers (util/kept_buffers.hpp): the buffers given back are the ones the next take()
// gets, in the same memory; a second taker and a copy get fresh ones.
#include <gtest/gtest.h>

#include <vector>

#include "util/kept_buffers.hpp"

namespace probedeform {
namespace {

TEST(KeptBuffers, GivesBackTheBuffersItWasGiven) {
  KeptBuffers<std::vector<int>> kept;
  std::vector<int> buffers = kept.take();
  EXPECT_TRUE(buffers.empty());
  buffers.assign(1000, 7);
  const int* memory = buffers.data();
  kept.give_back(std::move(buffers));

  KeptBuffers<std::vector<int>> copy = kept;  // a copy starts empty
  EXPECT_TRUE(copy.take().empty());

  const std::vector<int> again = kept.take();
  EXPECT_EQ(again.data(), memory);
  EXPECT_EQ(again, std::vector<int>(1000, 7));
  EXPECT_TRUE(kept.take().empty());  // taken: the next caller gets fresh buffers
}

}  // namespace
}  // namespace probedeform
