#pragma once
// Pieces of error messages shared by the readers.
#include <cstddef>
#include <string>
#include <string_view>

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

}  // namespace probedeform::io::detail
