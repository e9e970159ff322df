#include "io/text_lines.hpp"

#include <gtest/gtest.h>

#include <string>
#include <string_view>
#include <vector>

namespace probedeform::io::detail {
namespace {

struct Line {
  std::size_t number;
  std::string text;
  std::size_t begin;
  bool operator==(const Line&) const = default;
};

std::vector<Line> lines_of(std::string_view text) {
  std::vector<Line> out;
  for_each_line(text, [&](std::size_t number, std::string_view line, std::size_t begin) {
    out.push_back({number, std::string(line), begin});
  });
  return out;
}

// \n, \r\n and a lone \r each end one line (tinyobjloader's rule); "\n\r" is two breaks.
TEST(TextLines, EveryLineBreak) {
  EXPECT_EQ(lines_of("a\nb\r\nc\rd"), (std::vector<Line>{{1, "a", 0}, {2, "b", 2}, {3, "c", 5}, {4, "d", 7}}));
  EXPECT_EQ(lines_of("a\n\rb\n"), (std::vector<Line>{{1, "a", 0}, {2, "", 2}, {3, "b", 3}}));
  EXPECT_EQ(lines_of("\n\n"), (std::vector<Line>{{1, "", 0}, {2, "", 1}}));
  EXPECT_TRUE(lines_of("").empty());
}

TEST(TextLines, TokensStopAtAComment) {
  std::vector<std::string_view> tokens{"stale"};
  split_tokens(" v\t1  2 3 # four\t", tokens);
  EXPECT_EQ(tokens, (std::vector<std::string_view>{"v", "1", "2", "3"}));
  // '#' inside a token is text.
  split_tokens("g a#b", tokens);
  EXPECT_EQ(tokens, (std::vector<std::string_view>{"g", "a#b"}));
  split_tokens("   ", tokens);
  EXPECT_TRUE(tokens.empty());
}

std::string updated(std::string_view line, std::size_t first, std::vector<double> before, std::vector<double> after) {
  std::vector<std::string_view> tokens;
  split_tokens(line, tokens);
  std::string out = "<";
  append_updated_line(line, tokens, first, before, after, out);
  return out;
}

TEST(TextLines, OnlyChangedNumbersAreRewritten) {
  // The same bits keep their spelling; other bits get the shortest text.
  EXPECT_EQ(updated("v 1.0\t+2 3e0  # c", 1, {1, 2, 3}, {1, 2, 3}), "<v 1.0\t+2 3e0  # c");
  EXPECT_EQ(updated("v 1.0\t+2 3e0  # c", 1, {1, 2, 3}, {1, 0.5, -0.0}), "<v 1.0\t0.5 -0  # c");
  // Values past the tokens are appended after the last token, before the comment.
  EXPECT_EQ(updated("v 0 0 0 # c", 1, {0, 0, 0}, {0, 0, 0, 1, 0.25, 1}), "<v 0 0 0 1 0.25 1 # c");
  EXPECT_EQ(updated("0 0 7", 0, {0, 0, 7}, {4, 0, 7}), "<4 0 7");
}

}  // namespace
}  // namespace probedeform::io::detail
