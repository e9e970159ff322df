#include "io/xyz.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <utility>
#include <vector>

#include "io/mapped_file.hpp"
#include "io/message.hpp"
#include "io/text_lines.hpp"
#include "io/text_number.hpp"
#include "util/error.hpp"

namespace probedeform::io {

namespace {

using detail::fail_at_line;

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The tokens of `line` (cleared first), separated by is_blank; false for a line to skip: a
// blank one or one whose first token starts with '#'.
bool xyz_tokens(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t cursor = 0;
  while (true) {
    while (cursor < line.size() && is_blank(line[cursor])) ++cursor;
    if (cursor == line.size()) break;
    if (tokens.empty() && line[cursor] == '#') return false;
    const std::size_t start = cursor;
    while (cursor < line.size() && !is_blank(line[cursor])) ++cursor;
    tokens.push_back(line.substr(start, cursor - start));
  }
  return !tokens.empty();
}

}  // namespace

XyzFile::XyzFile(std::span<const double> positions, std::span<const double> normals) {
  if (positions.size() % 3 != 0 || (!normals.empty() && normals.size() != positions.size())) {
    throw std::invalid_argument("XyzFile: " + std::to_string(positions.size()) + " positions and " +
                                std::to_string(normals.size()) + " normal values");
  }
  has_normals_ = !normals.empty();
  set_xyz_columns("(new xyz)");
  const std::size_t count = positions.size() / 3;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    column(axis).resize(count);
    if (has_normals_) column(3 + axis).resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      column(axis)[i] = positions[3 * i + axis];
      if (has_normals_) column(3 + axis)[i] = normals[3 * i + axis];
    }
  }
}

XyzFile XyzFile::load(const std::filesystem::path& path) {
  const detail::MappedFile file(path);
  return parse(file.bytes(), path.string());
}

XyzFile XyzFile::parse(std::span<const std::byte> bytes, std::string_view source_name) {
  XyzFile file;
  file.text_.assign(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const std::string_view text = file.text_;
  std::size_t arity = 0;  // fixed by the first point line
  std::size_t first_point_line = 0;
  std::size_t line_number = 0;
  std::size_t position = 0;
  std::vector<std::string_view> tokens;
  std::array<double, 6> values{};
  while (position < text.size()) {
    const std::size_t line_break = text.find('\n', position);
    const std::size_t end = line_break == std::string_view::npos ? text.size() : line_break;
    const std::string_view line = text.substr(position, end - position);
    const std::size_t begin = position;
    position = end + 1;
    ++line_number;

    if (!xyz_tokens(line, tokens)) continue;
    const std::size_t found = tokens.size();
    for (std::size_t i = 0; i < std::min<std::size_t>(found, 6); ++i) {
      values[i] = detail::parse_double(tokens[i], source_name, line_number);
    }
    if (found > 6) fail_at_line(source_name, line_number, "more than 6 numbers (expected x y z or x y z nx ny nz)");
    if (arity == 0) {
      if (found != 3 && found != 6) {
        fail_at_line(source_name, line_number, std::to_string(found) + " numbers (expected x y z or x y z nx ny nz)");
      }
      arity = found;
      first_point_line = line_number;
      file.has_normals_ = arity == 6;
      file.set_xyz_columns(source_name);
    } else if (found != arity) {
      fail_at_line(source_name, line_number,
                   std::to_string(found) + " numbers, but line " + std::to_string(first_point_line) + " has " +
                       std::to_string(arity));
    }
    for (std::size_t i = 0; i < arity; ++i) file.column(i).push_back(values[i]);
    file.point_lines_.push_back({begin, end});
  }
  detail::require_final_line_break(text, "\n", source_name, line_number);
  // No count says how many points there should be: a file without any is more likely a
  // failed write or a cut than a cloud of none.
  if (arity == 0) detail::fail(source_name, "no points: an XYZ file holds a line x y z [nx ny nz] per point");
  file.read_columns_ = file.columns();
  return file;
}

void XyzFile::set_xyz_columns(std::string_view source) {
  std::vector<std::string> names{"x", "y", "z"};
  if (has_normals_) names.insert(names.end(), {"nx", "ny", "nz"});
  // Without normals the message says what this file has; with them, what any XYZ file can.
  set_columns(std::move(names), std::string(source), has_normals_ ? "an XYZ file" : "this XYZ file");
}

std::string XyzFile::serialize() const {
  std::string out;
  const std::size_t width = columns().size();
  if (point_lines_.empty()) {
    // Built from values, not read: one line per point.
    char buffer[detail::max_number_chars];
    for (std::size_t i = 0; i < point_count(); ++i) {
      for (std::size_t k = 0; k < width; ++k) {
        if (k > 0) out.push_back(' ');
        out.append(buffer, detail::format_number(columns()[k][i], buffer));
      }
      out.push_back('\n');
    }
    return out;
  }
  // Read from text: the text as read, with only the numbers whose bits changed rewritten.
  out.reserve(text_.size());
  const std::string_view text = text_;
  std::size_t copied = 0;  // text[0, copied) is in `out`
  std::vector<std::string_view> tokens;
  std::vector<double> before(width);
  std::vector<double> after(width);
  for (std::size_t i = 0; i < point_lines_.size(); ++i) {
    bool changed = false;
    for (std::size_t k = 0; k < width; ++k) {
      before[k] = read_columns_[k][i];
      after[k] = columns()[k][i];
      changed = changed || !detail::same_bits(before[k], after[k]);
    }
    if (!changed) continue;
    const detail::LineSpan span = point_lines_[i];
    const std::string_view line = text.substr(span.begin, span.end - span.begin);
    xyz_tokens(line, tokens);
    out.append(text.substr(copied, span.begin - copied));
    detail::append_updated_line(line, tokens, 0, before, after, out);
    copied = span.end;
  }
  out.append(text.substr(copied));
  return out;
}

void XyzFile::save(const std::filesystem::path& path) const { detail::write_text_file(path, serialize()); }

std::string XyzFile::describe() const { return has_normals_ ? "xyz with normals" : "xyz"; }

std::unique_ptr<PointFile> XyzFile::clone() const { return std::make_unique<XyzFile>(*this); }

}  // namespace probedeform::io
