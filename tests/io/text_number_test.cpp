#include "io/text_number.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace probedeform::io::detail {
namespace {

TEST(TextNumber, ParsesWholeTokensOnly) {
  std::int32_t i = 7;
  EXPECT_EQ(parse_number("+12", i), ParseStatus::Ok);
  EXPECT_EQ(i, 12);
  EXPECT_EQ(parse_number("-2147483648", i), ParseStatus::Ok);
  EXPECT_EQ(parse_number("2147483648", i), ParseStatus::OutOfRange);
  for (const char* bad : {"", "+", "+-1", "++1", "1.0", "1e3", "12abc", "0x10", " 1"}) {
    EXPECT_EQ(parse_number(bad, i), ParseStatus::NotANumber) << bad;
  }
  EXPECT_EQ(i, -2147483648);  // untouched by failures

  double d = 0;
  for (const char* good : {"1", "-1.5", ".5", "1e3", "+2E-2", "inf", "-inf", "nan"}) {
    EXPECT_EQ(parse_number(good, d), ParseStatus::Ok) << good;
  }
  for (const char* bad : {"", "-", "1.5.2", "0x1p3", "1e", "--1", "+-1"}) {
    EXPECT_EQ(parse_number(bad, d), ParseStatus::NotANumber) << bad;
  }
  EXPECT_EQ(parse_number("1e309", d), ParseStatus::OutOfRange);
  EXPECT_EQ(parse_number("-1e-400", d), ParseStatus::Ok);  // underflow: the nearest, -0
  EXPECT_TRUE(d == 0.0 && std::signbit(d));
}

TEST(TextNumber, FormatsShortestRoundTrip) {
  char buffer[max_number_chars];
  const auto text = [&](auto value) { return std::string(buffer, format_number(value, buffer)); };
  EXPECT_EQ(text(0.1f), "0.1");
  EXPECT_EQ(text(0.1), "0.1");
  EXPECT_EQ(text(-0.0f), "-0");
  EXPECT_EQ(text(std::numeric_limits<std::int8_t>::min()), "-128");
  EXPECT_EQ(text(std::numeric_limits<std::uint32_t>::max()), "4294967295");
  // The longest double fits the buffer with room to spare.
  EXPECT_LT(text(-std::numeric_limits<double>::denorm_min()).size(), max_number_chars);
  EXPECT_LT(text(-2.2250738585072014e-308).size(), max_number_chars);
}

}  // namespace
}  // namespace probedeform::io::detail
