#include "io/scalar_type.hpp"

#include <gtest/gtest.h>

namespace probedeform::io {
namespace {

TEST(ScalarType, ParsesBothSpellings) {
  // The short PLY names and the sized aliases name the same eight types.
  const std::pair<const char*, const char*> pairs[] = {{"char", "int8"},     {"uchar", "uint8"},   {"short", "int16"},
                                                       {"ushort", "uint16"}, {"int", "int32"},     {"uint", "uint32"},
                                                       {"float", "float32"}, {"double", "float64"}};
  for (const auto& [short_name, sized_name] : pairs) {
    const auto type = parse_scalar_type(short_name);
    ASSERT_TRUE(type.has_value()) << short_name;
    EXPECT_EQ(parse_scalar_type(sized_name), type) << sized_name;
    EXPECT_EQ(scalar_type_name(*type), short_name);
  }
  EXPECT_FALSE(parse_scalar_type("flaot").has_value());
  EXPECT_FALSE(parse_scalar_type("Float").has_value());
  EXPECT_FALSE(parse_scalar_type("").has_value());
}

TEST(ScalarType, SizesAndKinds) {
  EXPECT_EQ(scalar_size(ScalarType::UInt8), 1u);
  EXPECT_EQ(scalar_size(ScalarType::Int16), 2u);
  EXPECT_EQ(scalar_size(ScalarType::UInt32), 4u);
  EXPECT_EQ(scalar_size(ScalarType::Float32), 4u);
  EXPECT_EQ(scalar_size(ScalarType::Float64), 8u);
  EXPECT_TRUE(is_floating(ScalarType::Float32));
  EXPECT_FALSE(is_floating(ScalarType::Int32));
}

}  // namespace
}  // namespace probedeform::io
