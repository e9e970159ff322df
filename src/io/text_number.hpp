#pragma once
// Numbers as text, for ASCII PLY and XYZ: parsing that is strict (the whole token, nothing
// else) and formatting that round-trips exactly (std::to_chars' shortest form, a float32
// printed as a float so that it reads back to the same float).
#include <cstddef>
#include <string_view>

namespace probedeform::io::detail {

enum class ParseStatus { Ok, NotANumber, OutOfRange };

// Parses the whole of `token` as a T (one of the eight scalar types). Accepts an optional
// leading '+'; integers in decimal only; floating point in fixed or scientific notation,
// "inf", "nan". A floating-point value too small for T becomes the nearest value (0 or a
// denormal); one too large is OutOfRange. `out` is untouched unless Ok.
template <class T>
ParseStatus parse_number(std::string_view token, T& out);

// The longest text format_number writes, with room to spare.
inline constexpr std::size_t max_number_chars = 32;

// Writes the shortest text that parse_number reads back to exactly `value` (NaN payloads
// aside) into `buffer`, which holds max_number_chars; returns the length.
template <class T>
std::size_t format_number(T value, char* buffer);

}  // namespace probedeform::io::detail
