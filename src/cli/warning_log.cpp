#include "cli/warning_log.hpp"

#include <string_view>

namespace probedeform {

namespace {

constexpr std::string_view kWarning = "probedeform: warning: ";

}  // namespace

WarningLog::WarningLog(std::ostream& target) : std::ostream(nullptr) {
  buffer_.target = target.rdbuf();
  rdbuf(&buffer_);
}

WarningLog::Buffer::int_type WarningLog::Buffer::overflow(int_type c) {
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  if (target && traits_type::eq_int_type(target->sputc(traits_type::to_char_type(c)), traits_type::eof())) {
    return traits_type::eof();
  }
  const char ch = traits_type::to_char_type(c);
  if (ch == '\n') {
    if (line.rfind(kWarning, 0) == 0) warnings.push_back(line.substr(kWarning.size()));
    line.clear();
  } else if (ch == '\r') {
    line.clear();  // a progress bar redrawn in place
  } else if (ch == '\033') {
    in_escape = true;  // a terminal control sequence ("\033[K" clears the bar) is no text
  } else if (in_escape) {
    in_escape = ch == '[' || !(ch >= '@' && ch <= '~');
  } else {
    line += ch;
  }
  return c;
}

int WarningLog::Buffer::sync() { return target ? target->pubsync() : 0; }

}  // namespace probedeform
