#pragma once
// Pieces of error messages shared by the readers, and the InputError they throw:
// "<source>: <what>", or "<source>: line N: <what>" for the text formats.
#include <cstddef>
#include <string>
#include <string_view>

#include "io/text_number.hpp"
#include "util/error.hpp"

namespace probedeform::io::detail {

// Text from a file, quoted for a message: 'text', cut to 40 characters (then 'text...')
// so that the message stays one short line whatever the input holds.
inline std::string quote(std::string_view text) {
  constexpr std::size_t longest = 40;
  const bool cut = text.size() > longest;
  std::string out;
  out.reserve(longest + 5);
  out += '\'';
  out += text.substr(0, longest);
  if (cut) out += "...";
  out += '\'';
  return out;
}

// Throws InputError "<source>: <what>".
[[noreturn]] inline void fail(std::string_view source, const std::string& what) {
  throw InputError(std::string(source) + ": " + what);
}

// Throws InputError "<source>: line N: <what>" (lines counted from 1).
[[noreturn]] inline void fail_at_line(std::string_view source, std::size_t line, const std::string& what) {
  fail(source, "line " + std::to_string(line) + ": " + what);
}

// The whole of `token` as a double (io/text_number.hpp), or fail_at_line "'abc' is not a
// number" / "'1e999' is out of range for a double".
inline double parse_double(std::string_view token, std::string_view source, std::size_t line) {
  double value = 0;
  switch (parse_number(token, value)) {
    case ParseStatus::Ok:
      return value;
    case ParseStatus::NotANumber:
      fail_at_line(source, line, quote(token) + " is not a number");
    case ParseStatus::OutOfRange:
      break;
  }
  fail_at_line(source, line, quote(token) + " is out of range for a double");
}

}  // namespace probedeform::io::detail
