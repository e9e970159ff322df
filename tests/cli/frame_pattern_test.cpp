#include "pipeline/frame_pattern.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "util/error.hpp"

namespace probedeform {
namespace {

// The InputError `work` throws, or "" when it throws none.
template <typename Work>
std::string error_of(Work&& work) {
  try {
    work();
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

std::string pattern_error(const std::string& path) {
  return error_of([&] { (void)FramePattern(path); });
}

std::string range_error(const std::string& text) {
  return error_of([&] { (void)parse_frame_range(text); });
}

TEST(FramePattern, HashesArePaddedToTheirCount) {
  EXPECT_EQ(FramePattern("out/cache.####.ply").path_for(7), "out/cache.0007.ply");
  EXPECT_EQ(FramePattern("c.#.ply").path_for(12), "c.12.ply");
  EXPECT_EQ(FramePattern("c.##.ply").path_for(123), "c.123.ply");  // wider numbers are not cut
}

TEST(FramePattern, HoudiniTokens) {
  EXPECT_EQ(FramePattern("cache.$F4.ply").path_for(48), "cache.0048.ply");
  EXPECT_EQ(FramePattern("cache.$F.ply").path_for(48), "cache.48.ply");
  EXPECT_EQ(FramePattern("cache.$F3.ply").path_for(-2), "cache.-002.ply");
  // Braces end the name where a letter, digit or '_' follows.
  EXPECT_EQ(FramePattern("cache_${F4}_v2.ply").path_for(7), "cache_0007_v2.ply");
  EXPECT_EQ(FramePattern("cache${F}1.ply").path_for(7), "cache71.ply");
}

TEST(FramePattern, FloatFrameIsTheFrameAsANumber) {
  // $FF once wrote "ff.1F.ply": $F replaced and the second F left behind.
  const FramePattern pattern("ff.$FF.ply");
  EXPECT_TRUE(pattern.is_sequence());
  EXPECT_FALSE(pattern.needs_whole_frames());  // a fractional --frame may name its file
  EXPECT_EQ(pattern.path_for(1), "ff.1.ply");
  EXPECT_EQ(pattern.path_for(1.5), "ff.1.5.ply");
  EXPECT_EQ(pattern.path_for(-0.25), "ff.-0.25.ply");
  EXPECT_EQ(FramePattern("ff.${FF}.ply").path_for(2.5), "ff.2.5.ply");
  EXPECT_TRUE(FramePattern("c.$FF.$F.ply").needs_whole_frames());
}

TEST(FramePattern, EveryTokenIsReplaced) {
  // The second token once stayed in the name as it was.
  EXPECT_EQ(FramePattern("shot_$F/cache.$F4.ply").path_for(12), "shot_12/cache.0012.ply");
  EXPECT_EQ(FramePattern("c.##.$F3.#.ply").path_for(5), "c.05.005.5.ply");
  EXPECT_EQ(FramePattern("a.$F2.${F2}.ply").path_for(-3), "a.-03.-03.ply");
}

TEST(FramePattern, PlainPathsAndFolders) {
  EXPECT_FALSE(FramePattern("scan.ply").is_sequence());
  EXPECT_EQ(FramePattern("scan.ply").path_for(3), "scan.ply");
  // A '#' in a folder name is not a frame token; $F in a folder is.
  EXPECT_FALSE(FramePattern("take#2/scan.ply").is_sequence());
  EXPECT_EQ(FramePattern("take#2/scan.#.ply").path_for(3), "take#2/scan.3.ply");
  // A '$' before anything but a name or '{' is part of the name.
  EXPECT_FALSE(FramePattern("price$5/a$.ply").is_sequence());
  EXPECT_EQ(FramePattern("price$5/a$.ply").path_for(9), "price$5/a$.ply");
}

TEST(FramePattern, MalformedTokensNameThePathAndTheToken) {
  EXPECT_EQ(pattern_error("out/c.${F.ply").rfind("out/c.${F.ply: '${F' has no closing '}'", 0), 0u)
      << pattern_error("out/c.${F.ply");
  EXPECT_EQ(pattern_error("c.$F0.ply").rfind("c.$F0.ply: '$F0' is not a padding width", 0), 0u);
  EXPECT_EQ(pattern_error("c.$F04.ply").rfind("c.$F04.ply: '$F04' is not a padding width", 0), 0u);
  EXPECT_EQ(pattern_error("c.$F99.ply").rfind("c.$F99.ply: '$F99' is not a padding width", 0), 0u);
  EXPECT_EQ(pattern_error("c.${G4}.ply").rfind("c.${G4}.ply: '${G4}' is not a frame token", 0), 0u);
  EXPECT_EQ(pattern_error("$HIP/c.$F.ply").rfind("$HIP/c.$F.ply: '$HIP' is not a frame token", 0), 0u);
  // Without braces the name runs on: $F4_v2 is a variable of its own, not $F4 then "_v2".
  EXPECT_EQ(pattern_error("c.$F4_v2.ply").rfind("c.$F4_v2.ply: '$F4_v2' is not a frame token", 0), 0u);
  EXPECT_EQ(pattern_error("c.${}.ply").rfind("c.${}.ply: '${}' is not a frame token", 0), 0u);
  EXPECT_EQ(pattern_error("c.$F4.ply"), "");
}

TEST(ParseFrameRange, Forms) {
  const FrameRange range = parse_frame_range("1-48");
  EXPECT_EQ(range.first, 1);
  EXPECT_EQ(range.last, 48);
  EXPECT_EQ(range.step, 1);
  EXPECT_EQ(range.frames().size(), 48u);
  EXPECT_EQ(parse_frame_range("5").frames(), std::vector<int>{5});
  EXPECT_EQ(parse_frame_range("-5--1").frames(), (std::vector<int>{-5, -4, -3, -2, -1}));
}

TEST(ParseFrameRange, StepsStopAtOrBeforeTheLastFrame) {
  EXPECT_EQ(parse_frame_range("1-10:3").frames(), (std::vector<int>{1, 4, 7, 10}));
  EXPECT_EQ(parse_frame_range("1-9:4").frames(), (std::vector<int>{1, 5, 9}));
  EXPECT_EQ(parse_frame_range("1-8:4").frames(), (std::vector<int>{1, 5}));
  EXPECT_EQ(parse_frame_range("-6--1:2").frames(), (std::vector<int>{-6, -4, -2}));
  EXPECT_EQ(parse_frame_range("3-3:5").frames(), std::vector<int>{3});
  // The last whole numbers do not overflow into a loop.
  EXPECT_EQ(parse_frame_range("2147483646-2147483647:1").frames().size(), 2u);
}

TEST(ParseFrameRange, ErrorsNameTheOption) {
  for (const char* text : {"1-", "a-b", "1-4x", "1-4:", "1-4:x", "1-4:2:3", "5:2", "", "1-4:+2", " 1-4"}) {
    EXPECT_EQ(range_error(text).rfind("--frames: expected A, A-B or A-B:STEP", 0), 0u)
        << text << ": " << range_error(text);
  }
  EXPECT_EQ(range_error("48-1"), "--frames: 48-1: the first frame is after the last");
  EXPECT_EQ(range_error("1-48:0"), "--frames: 1-48:0: STEP must be 1 or more");
  EXPECT_EQ(range_error("1-48:-2"), "--frames: 1-48:-2: STEP must be 1 or more");
  EXPECT_EQ(range_error("0-2000000000").rfind("--frames: 0-2000000000 holds 2000000001 frames; at most", 0), 0u);
  EXPECT_EQ(range_error("0-2000000000:4000"), "");  // a step brings it under the limit
}

}  // namespace
}  // namespace probedeform
