#pragma once
// The scalar types a point attribute can have on disk (PLY's eight).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace probedeform::io {

enum class ScalarType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::size_t scalar_size(ScalarType type);
bool is_floating(ScalarType type);
// PLY spellings: char uchar short ushort int uint float double, and the sized aliases
// int8 uint8 int16 uint16 int32 uint32 float32 float64.
std::optional<ScalarType> parse_scalar_type(std::string_view ply_name);
// The short PLY name ("float", "uchar", ...).
std::string_view scalar_type_name(ScalarType type);

}  // namespace probedeform::io
