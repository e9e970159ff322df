#include "cli/frame_pattern.hpp"

#include <gtest/gtest.h>

namespace probedeform {
namespace {

TEST(FramePattern, HashesArePaddedToTheirCount) {
  EXPECT_EQ(FramePattern("out/cache.####.ply").path_for(7), "out/cache.0007.ply");
  EXPECT_EQ(FramePattern("c.#.ply").path_for(12), "c.12.ply");
  EXPECT_EQ(FramePattern("c.##.ply").path_for(123), "c.123.ply");  // wider numbers are not cut
}

TEST(FramePattern, HoudiniTokens) {
  EXPECT_EQ(FramePattern("cache.$F4.ply").path_for(48), "cache.0048.ply");
  EXPECT_EQ(FramePattern("cache.$F.ply").path_for(48), "cache.48.ply");
  EXPECT_EQ(FramePattern("cache.$F3.ply").path_for(-2), "cache.-002.ply");
}

TEST(FramePattern, PlainPathsAndFolders) {
  EXPECT_FALSE(FramePattern("scan.ply").is_sequence());
  EXPECT_EQ(FramePattern("scan.ply").path_for(3), "scan.ply");
  // A '#' in a folder name is not a frame token.
  EXPECT_FALSE(FramePattern("take#2/scan.ply").is_sequence());
}

TEST(ParseFrameRange, Forms) {
  const auto range = parse_frame_range("1-48");
  ASSERT_TRUE(range);
  EXPECT_EQ(range->first, 1);
  EXPECT_EQ(range->last, 48);
  EXPECT_EQ(parse_frame_range("5")->last, 5);
  EXPECT_EQ(parse_frame_range("-5--1")->first, -5);
  EXPECT_FALSE(parse_frame_range("48-1"));
  EXPECT_FALSE(parse_frame_range("1-"));
  EXPECT_FALSE(parse_frame_range("a-b"));
  EXPECT_FALSE(parse_frame_range("1-4x"));
}

}  // namespace
}  // namespace probedeform
