#include "io/text_lines.hpp"

#include <cassert>
#include <ostream>

#include "io/mapped_file.hpp"
#include "io/message.hpp"
#include "io/text_number.hpp"
#include "util/atomic_file.hpp"

namespace probedeform::io::detail {

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t'; }

}  // namespace

std::string read_text_file(const std::filesystem::path& path) {
  const MappedFile file(path);
  const auto bytes = file.bytes();
  return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

void write_text_file(const std::filesystem::path& path, std::string_view text) {
  write_file_atomically(path,
                        [&](std::ostream& out) { out.write(text.data(), static_cast<std::streamsize>(text.size())); });
}

void require_final_line_break(std::string_view text, std::string_view line_breaks, std::string_view source,
                              std::size_t last_line) {
  if (text.empty() || line_breaks.find(text.back()) != std::string_view::npos) return;
  const std::size_t last_break = text.find_last_of(line_breaks);
  std::string_view line = text.substr(last_break == std::string_view::npos ? 0 : last_break + 1);
  const std::size_t first = line.find_first_not_of(" \t\r\v\f");
  if (first == std::string_view::npos || line[first] == '#') return;
  fail_at_line(source, last_line,
               "the last line does not end with a line break: the file may have been cut short "
               "(a complete file ends with one)");
}

void split_tokens(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t cursor = 0;
  while (true) {
    while (cursor < line.size() && is_blank(line[cursor])) ++cursor;
    if (cursor == line.size() || line[cursor] == '#') return;
    const std::size_t start = cursor;
    while (cursor < line.size() && !is_blank(line[cursor])) ++cursor;
    tokens.push_back(line.substr(start, cursor - start));
  }
}

void append_updated_line(std::string_view line, std::span<const std::string_view> tokens, std::size_t first,
                         std::span<const double> before, std::span<const double> after, std::string& out) {
  assert(first + before.size() <= tokens.size() && before.size() <= after.size());
  char buffer[max_number_chars];
  std::size_t copied = 0;  // line[0, copied) is in `out`
  for (std::size_t k = 0; k < before.size(); ++k) {
    if (same_bits(before[k], after[k])) continue;
    const std::string_view token = tokens[first + k];
    const auto start = static_cast<std::size_t>(token.data() - line.data());
    out.append(line.substr(copied, start - copied));
    out.append(buffer, format_number(after[k], buffer));
    copied = start + token.size();
  }
  if (after.size() > before.size()) {
    // New values go right after the last token, before any trailing space or comment.
    const std::string_view last = tokens.back();
    const auto end = static_cast<std::size_t>(last.data() - line.data()) + last.size();
    out.append(line.substr(copied, end - copied));
    copied = end;
    for (std::size_t k = before.size(); k < after.size(); ++k) {
      out.push_back(' ');
      out.append(buffer, format_number(after[k], buffer));
    }
  }
  out.append(line.substr(copied));
}

}  // namespace probedeform::io::detail
