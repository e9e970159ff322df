#pragma once
// Line-based text formats that are written back as they were read (OBJ, OFF): the file as
// text, the lines of a text, the tokens of a line, and a line rewritten with some of its
// numbers changed and every other byte kept.
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace probedeform::io::detail {

// The whole file at `path` as text. Throws IoError "<path>: cannot open: <reason>".
std::string read_text_file(const std::filesystem::path& path);

// Writes `text` to `path`, atomically (util/atomic_file.hpp).
void write_text_file(const std::filesystem::path& path, std::string_view text);

// Where one line lies in its text, without its line break: [begin, end).
struct LineSpan {
  std::size_t begin = 0;
  std::size_t end = 0;
};

// Calls visit(number, line, begin) for each line of `text`, numbered from 1, where `line`
// is the line without its break and `begin` its offset in `text`. A line ends at \n, \r\n
// or a lone \r: the rule of tinyobjloader's reader, so that its line numbers and ours
// agree. A last line without a break counts; an empty text has no lines.
template <class Visit>
void for_each_line(std::string_view text, Visit&& visit) {
  std::size_t number = 0;
  std::size_t position = 0;
  while (position < text.size()) {
    const std::size_t end = std::min(text.find_first_of("\r\n", position), text.size());
    visit(++number, text.substr(position, end - position), position);
    position = end;
    if (position == text.size()) break;
    const bool crlf = text[position] == '\r' && position + 1 < text.size() && text[position + 1] == '\n';
    position += crlf ? 2 : 1;
  }
}

// A text format cannot tell a last line cut short from one that ends there ("1.25" cut
// to "1.2" still reads), so a text whose last line holds anything but white space or a
// '#' comment must end with one of `line_breaks`. Throws InputError "<source>: line N:
// ..." naming `last_line`, the number of that line.
void require_final_line_break(std::string_view text, std::string_view line_breaks, std::string_view source,
                              std::size_t last_line);

// The tokens of `line` into `tokens` (cleared first): runs of characters other than space
// and tab, up to a token that starts with '#', which comments out the rest of the line.
void split_tokens(std::string_view line, std::vector<std::string_view>& tokens);

// Bit for bit equality: a number "changed" only if its bits did, so -0.0 differs from 0.0
// and a NaN that was read is not rewritten.
inline bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// Appends `line` to `out` with its numbers brought up to date. `tokens` are split_tokens'
// tokens of `line`; tokens[first + k] holds the number before[k]. Where after[k] differs
// from before[k] (same_bits), that token is replaced by the shortest text of after[k];
// values past before.size() have no token yet and are appended after the last token,
// each after one space. Every other byte (spacing, other tokens, a comment) is kept.
// Requires first + before.size() <= tokens.size() and before.size() <= after.size().
void append_updated_line(std::string_view line, std::span<const std::string_view> tokens, std::size_t first,
                         std::span<const double> before, std::span<const double> after, std::string& out);

}  // namespace probedeform::io::detail
