#include "io/text_number.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <system_error>
#include <type_traits>

namespace probedeform::io::detail {

namespace {

// from_chars reports out_of_range both for overflow and for underflow (1e-50 as a float),
// and then leaves the value unset. strtof/strtod give the correctly rounded value in both
// cases (0 or a denormal for underflow) and +-HUGE_VAL only for overflow. They read the C
// locale's decimal point, which is '.' unless the program calls setlocale; this path only
// runs for such rare tokens.
template <class T>
ParseStatus parse_out_of_range_float(std::string_view token, T& out) {
  const std::string text(token);
  errno = 0;
  char* end = nullptr;
  T value{};
  if constexpr (std::is_same_v<T, float>) {
    value = std::strtof(text.c_str(), &end);
  } else {
    value = std::strtod(text.c_str(), &end);
  }
  if (end != text.c_str() + text.size()) return ParseStatus::NotANumber;
  if (std::isinf(value)) return ParseStatus::OutOfRange;
  out = value;
  return ParseStatus::Ok;
}

}  // namespace

template <class T>
ParseStatus parse_number(std::string_view token, T& out) {
  if (token.size() > 1 && token.front() == '+' && token[1] != '-' && token[1] != '+') {
    token.remove_prefix(1);
  }
  const char* first = token.data();
  const char* last = token.data() + token.size();
  T value{};
  std::from_chars_result result{};
  if constexpr (std::is_floating_point_v<T>) {
    result = std::from_chars(first, last, value, std::chars_format::general);
  } else {
    result = std::from_chars(first, last, value, 10);
  }
  if (result.ec == std::errc::invalid_argument || result.ptr != last) {
    return ParseStatus::NotANumber;
  }
  if (result.ec == std::errc::result_out_of_range) {
    if constexpr (std::is_floating_point_v<T>) {
      return parse_out_of_range_float(token, out);
    } else {
      return ParseStatus::OutOfRange;
    }
  }
  out = value;
  return ParseStatus::Ok;
}

template <class T>
std::size_t format_number(T value, char* buffer) {
  const auto result = std::to_chars(buffer, buffer + max_number_chars, value);
  return static_cast<std::size_t>(result.ptr - buffer);
}

template ParseStatus parse_number<std::int8_t>(std::string_view, std::int8_t&);
template ParseStatus parse_number<std::uint8_t>(std::string_view, std::uint8_t&);
template ParseStatus parse_number<std::int16_t>(std::string_view, std::int16_t&);
template ParseStatus parse_number<std::uint16_t>(std::string_view, std::uint16_t&);
template ParseStatus parse_number<std::int32_t>(std::string_view, std::int32_t&);
template ParseStatus parse_number<std::uint32_t>(std::string_view, std::uint32_t&);
template ParseStatus parse_number<float>(std::string_view, float&);
template ParseStatus parse_number<double>(std::string_view, double&);
template ParseStatus parse_number<std::uint64_t>(std::string_view, std::uint64_t&);
template std::size_t format_number<std::int8_t>(std::int8_t, char*);
template std::size_t format_number<std::uint8_t>(std::uint8_t, char*);
template std::size_t format_number<std::int16_t>(std::int16_t, char*);
template std::size_t format_number<std::uint16_t>(std::uint16_t, char*);
template std::size_t format_number<std::int32_t>(std::int32_t, char*);
template std::size_t format_number<std::uint32_t>(std::uint32_t, char*);
template std::size_t format_number<float>(float, char*);
template std::size_t format_number<double>(double, char*);
template std::size_t format_number<std::uint64_t>(std::uint64_t, char*);

}  // namespace probedeform::io::detail
