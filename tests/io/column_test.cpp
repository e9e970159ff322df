#include "io/column.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace probedeform::io {
namespace {

TEST(Column, KnowsItsTypeAndSize) {
  const Column column(std::vector<std::uint16_t>{1, 2, 3});
  EXPECT_EQ(column.type(), ScalarType::UInt16);
  EXPECT_EQ(column.size(), 3u);
  EXPECT_EQ(column.bytes().size(), 6u);
  EXPECT_EQ(column.values<std::uint16_t>()[2], 3);
  EXPECT_THROW((void)column.values<float>(), std::bad_variant_access);
  EXPECT_EQ(Column(ScalarType::Float64, 4).to_doubles(), std::vector<double>(4, 0.0));
  EXPECT_EQ(Column().type(), ScalarType::Float32);
}

TEST(Column, FloatsRoundToNearest) {
  const double max = std::numeric_limits<float>::max();
  // 2^128 - 2^103 is the midpoint between FLT_MAX and 2^128: from there up, infinity.
  const double midpoint = 0x1.ffffffp+127;
  const auto column = Column::from_doubles(
      ScalarType::Float32,
      std::vector<double>{0.1, max, std::nextafter(midpoint, 0.0), midpoint, -midpoint, 1e-50, -1e-50});
  const auto values = column.values<float>();
  EXPECT_EQ(values[0], 0.1f);
  EXPECT_EQ(values[1], std::numeric_limits<float>::max());
  EXPECT_EQ(values[2], std::numeric_limits<float>::max());
  EXPECT_EQ(values[3], std::numeric_limits<float>::infinity());
  EXPECT_EQ(values[4], -std::numeric_limits<float>::infinity());
  EXPECT_EQ(values[5], 0.0f);
  EXPECT_TRUE(std::signbit(values[6]));  // -1e-50 rounds to -0
  EXPECT_TRUE(
      std::isnan(Column::from_doubles(ScalarType::Float32, std::vector<double>{std::nan("")}).values<float>()[0]));
}

TEST(Column, IntegersRoundAndClamp) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> in{2.5, -2.5, 2.49, 1e12, -1e12, inf, -inf, std::nan("")};
  EXPECT_EQ(Column::from_doubles(ScalarType::Int32, in).to_doubles(),
            (std::vector<double>{3, -3, 2, 2147483647.0, -2147483648.0, 2147483647.0, -2147483648.0, 0}));
  EXPECT_EQ(Column::from_doubles(ScalarType::UInt32, in).to_doubles(),
            (std::vector<double>{3, 0, 2, 4294967295.0, 0, 4294967295.0, 0, 0}));
  EXPECT_EQ(Column::from_doubles(ScalarType::Int8, in).to_doubles(),
            (std::vector<double>{3, -3, 2, 127, -128, 127, -128, 0}));
  // Just inside the range stays exact.
  EXPECT_EQ(Column::from_doubles(ScalarType::UInt16, std::vector<double>{65534.6, 65535.4}).to_doubles(),
            (std::vector<double>{65535, 65535}));
}

TEST(Column, AssignDoublesKeepsTheSize) {
  Column column(ScalarType::Int16, 2);
  EXPECT_THROW(column.assign_doubles(std::vector<double>(3)), std::invalid_argument);
  column.assign_doubles(std::vector<double>{1.0, -1.0});
  EXPECT_EQ(column.value(1), -1.0);
}

}  // namespace
}  // namespace probedeform::io
