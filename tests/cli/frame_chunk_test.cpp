#include "cli/frame_chunk.hpp"

#include <gtest/gtest.h>

#include <string>

#include "util/error.hpp"

namespace probedeform {
namespace {

// The N chunks of I/N cover every frame once, in order, and differ in length by one at most,
// for lists shorter than, equal to and longer than N.
TEST(FrameChunk, ChunksPartitionTheFrames) {
  for (std::size_t frames : {0u, 1u, 3u, 24u, 25u, 47u}) {
    for (std::size_t n : {1u, 2u, 4u, 7u, 48u}) {
      std::size_t next = 0, shortest = frames, longest = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const ChunkBounds b = chunk_bounds(frames, ChunkRequest{i, n}, std::nullopt);
        EXPECT_EQ(b.begin, next) << frames << " frames, chunk " << i << "/" << n;
        EXPECT_LE(b.begin, b.end);
        next = b.end;
        shortest = std::min(shortest, b.end - b.begin);
        longest = std::max(longest, b.end - b.begin);
      }
      EXPECT_EQ(next, frames);
      EXPECT_LE(longest - std::min(shortest, longest), 1u) << frames << " frames in " << n;
    }
  }
  // 24 frames in 4: six each, the first chunk the first six.
  EXPECT_EQ(chunk_bounds(24, {0, 4}, std::nullopt).end, 6u);
  EXPECT_EQ(chunk_bounds(24, {3, 4}, std::nullopt).begin, 18u);
}

TEST(FrameChunk, ChunkSize) {
  EXPECT_EQ(chunk_bounds(10, {0, std::nullopt}, 4).begin, 0u);
  EXPECT_EQ(chunk_bounds(10, {0, std::nullopt}, 4).end, 4u);
  EXPECT_EQ(chunk_bounds(10, {2, std::nullopt}, 4).begin, 8u);
  EXPECT_EQ(chunk_bounds(10, {2, std::nullopt}, 4).end, 10u);  // the last chunk is short
  const ChunkBounds past = chunk_bounds(10, {3, std::nullopt}, 4);
  EXPECT_EQ(past.begin, past.end);  // past the end: nothing to do
  EXPECT_THROW((void)chunk_bounds(10, {0, std::nullopt}, 0), InputError);
  EXPECT_THROW((void)chunk_bounds(10, {0, std::nullopt}, std::nullopt), InputError);
  EXPECT_THROW((void)chunk_bounds(10, {0, 2}, 4), InputError);  // I/N and K together
}

TEST(FrameChunk, ParseIsZeroBased) {
  EXPECT_EQ(parse_chunk_option("0/4").index, 0u);
  EXPECT_EQ(parse_chunk_option("3/4").index, 3u);
  EXPECT_EQ(parse_chunk_option("3/4").count, 4u);
  EXPECT_FALSE(parse_chunk_option("5").count.has_value());
  // N itself is the first index past the end: a 1-based id is refused, not folded in.
  try {
    (void)parse_chunk_option("4/4");
    ADD_FAILURE() << "4/4 accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("counts from 0"), std::string::npos) << error.what();
  }
  for (const char* bad : {"", "/4", "1/", "1/0", "-1/4", "a/4", "1/4x", "1//4"}) {
    EXPECT_THROW((void)parse_chunk_option(bad), InputError) << bad;
  }
}

}  // namespace
}  // namespace probedeform
