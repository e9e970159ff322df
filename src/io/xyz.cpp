#include "io/xyz.hpp"

#include <array>
#include <stdexcept>
#include <utility>

#include "io/mapped_file.hpp"
#include "io/message.hpp"
#include "io/text_lines.hpp"
#include "io/text_number.hpp"
#include "util/error.hpp"

namespace probedeform::io {

namespace {

using detail::fail_at_line;

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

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
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  XyzFile file;
  std::size_t arity = 0;  // fixed by the first point line
  std::size_t first_point_line = 0;
  std::size_t line_number = 0;
  std::size_t position = 0;
  std::array<double, 6> values{};
  while (position < text.size()) {
    const std::size_t line_break = text.find('\n', position);
    const std::size_t end = line_break == std::string_view::npos ? text.size() : line_break;
    const std::string_view line = text.substr(position, end - position);
    position = end + 1;
    ++line_number;

    std::size_t cursor = 0;
    while (cursor < line.size() && is_blank(line[cursor])) ++cursor;
    if (cursor == line.size() || line[cursor] == '#') continue;

    std::size_t found = 0;
    while (cursor < line.size()) {
      const std::size_t start = cursor;
      while (cursor < line.size() && !is_blank(line[cursor])) ++cursor;
      const std::string_view token = line.substr(start, cursor - start);
      while (cursor < line.size() && is_blank(line[cursor])) ++cursor;
      if (found == 6) {
        fail_at_line(source_name, line_number, "more than 6 numbers (expected x y z or x y z nx ny nz)");
      }
      values[found++] = detail::parse_double(token, source_name, line_number);
    }
    if (arity == 0) {
      if (found != 3 && found != 6) {
        fail_at_line(source_name, line_number,
                     std::to_string(found) + " numbers (expected x y z or x y z nx ny nz)");
      }
      arity = found;
      first_point_line = line_number;
      file.has_normals_ = arity == 6;
      file.set_xyz_columns(source_name);
    } else if (found != arity) {
      fail_at_line(source_name, line_number,
                   std::to_string(found) + " numbers, but line " + std::to_string(first_point_line) +
                       " has " + std::to_string(arity));
    }
    for (std::size_t i = 0; i < arity; ++i) file.column(i).push_back(values[i]);
  }
  if (arity == 0) file.set_xyz_columns(source_name);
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

void XyzFile::save(const std::filesystem::path& path) const {
  detail::write_text_file(path, serialize());
}

std::string XyzFile::describe() const { return has_normals_ ? "xyz with normals" : "xyz"; }

std::unique_ptr<PointFile> XyzFile::clone() const { return std::make_unique<XyzFile>(*this); }

}  // namespace probedeform::io
