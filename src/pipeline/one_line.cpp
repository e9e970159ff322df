#include "pipeline/one_line.hpp"

#include <cctype>
#include <cstdio>

namespace probedeform {

std::string one_line(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte != 0x7f) {
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else {
      char escape[5];
      std::snprintf(escape, sizeof escape, "\\x%02x", byte);
      out += escape;
    }
  }
  return out;
}

std::string foreign_message(const std::exception& error) {
  std::string_view what = error.what();
  // nlohmann's what() begins "[json.exception.type_error.316] ".
  if (what.substr(0, 16) == "[json.exception.") {
    if (const auto close = what.find("] "); close != std::string_view::npos) what.remove_prefix(close + 2);
  }
  // OpenVDB's what() is "<Class>: <message>", the class one word ending in "Error".
  const auto colon = what.find(": ");
  if (colon != std::string_view::npos && colon >= 5 && what.substr(colon - 5, 5) == "Error" &&
      what.substr(0, colon).find(' ') == std::string_view::npos) {
    what.remove_prefix(colon + 2);
  }
  return one_line(what);
}

}  // namespace probedeform
