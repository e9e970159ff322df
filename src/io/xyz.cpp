#include "io/xyz.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "io/index_range.hpp"
#include "io/mapped_file.hpp"
#include "io/message.hpp"
#include "io/text_number.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace probedeform::io {

namespace {

using detail::quote;
[[noreturn]] void fail_at_line(std::string_view source, std::size_t line, const std::string& what) {
  throw InputError(std::string(source) + ": line " + std::to_string(line) + ": " + what);
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

}  // namespace

XyzFile::XyzFile(std::span<const double> positions, std::span<const double> normals) {
  if (positions.size() % 3 != 0 || (!normals.empty() && normals.size() != positions.size())) {
    throw std::invalid_argument("XyzFile: " + std::to_string(positions.size()) + " positions and " +
                                std::to_string(normals.size()) + " normal values");
  }
  has_normals_ = !normals.empty();
  const std::size_t count = positions.size() / 3;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    columns_[axis].resize(count);
    if (has_normals_) columns_[3 + axis].resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      columns_[axis][i] = positions[3 * i + axis];
      if (has_normals_) columns_[3 + axis][i] = normals[3 * i + axis];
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
  file.source_name_ = std::string(source_name);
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
      switch (detail::parse_number(token, values[found])) {
        case detail::ParseStatus::Ok:
          break;
        case detail::ParseStatus::NotANumber:
          fail_at_line(source_name, line_number, quote(token) + " is not a number");
        case detail::ParseStatus::OutOfRange:
          fail_at_line(source_name, line_number, quote(token) + " is out of range for a double");
      }
      ++found;
    }
    if (arity == 0) {
      if (found != 3 && found != 6) {
        fail_at_line(source_name, line_number,
                     std::to_string(found) + " numbers (expected x y z or x y z nx ny nz)");
      }
      arity = found;
      first_point_line = line_number;
      file.has_normals_ = arity == 6;
    } else if (found != arity) {
      fail_at_line(source_name, line_number,
                   std::to_string(found) + " numbers, but line " + std::to_string(first_point_line) +
                       " has " + std::to_string(arity));
    }
    for (std::size_t i = 0; i < arity; ++i) file.columns_[i].push_back(values[i]);
  }
  return file;
}

std::string XyzFile::serialize() const {
  std::string out;
  const std::size_t width = has_normals_ ? 6 : 3;
  char buffer[detail::max_number_chars];
  for (std::size_t i = 0; i < point_count(); ++i) {
    for (std::size_t k = 0; k < width; ++k) {
      if (k > 0) out.push_back(' ');
      out.append(buffer, detail::format_number(columns_[k][i], buffer));
    }
    out.push_back('\n');
  }
  return out;
}

std::vector<AttributeInfo> XyzFile::attributes() const {
  std::vector<AttributeInfo> out;
  for (std::size_t k = 0; k < (has_normals_ ? 6 : 3); ++k) {
    out.push_back({std::string(names_[k]), ScalarType::Float64, false});
  }
  return out;
}

std::size_t XyzFile::column_index(std::string_view name) const {
  for (std::size_t k = 0; k < (has_normals_ ? 6 : 3); ++k) {
    if (names_[k] == name) return k;
  }
  throw InputError(source_name_ + ": no attribute " + quote(name) +
                   (has_normals_ ? " (an XYZ file has x y z nx ny nz)" : " (this XYZ file has x y z)"));
}

std::vector<double> XyzFile::read_scalar(std::string_view name) const {
  return columns_[column_index(name)];
}

void XyzFile::write_scalar(std::string_view name, std::span<const double> values) {
  auto& column = columns_[column_index(name)];
  if (values.size() != column.size()) {
    throw std::invalid_argument(source_name_ + ": write_scalar '" + std::string(name) + "': " +
                                std::to_string(values.size()) + " values for " +
                                std::to_string(column.size()) + " points");
  }
  column.assign(values.begin(), values.end());
}

void XyzFile::read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const {
  const auto& column = columns_[column_index(name)];
  check_index_range(begin, out.size(), column.size(), source_name_ + ": points");
  std::copy_n(column.begin() + static_cast<std::ptrdiff_t>(begin), out.size(), out.begin());
}

void XyzFile::write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values) {
  auto& column = columns_[column_index(name)];
  check_index_range(begin, values.size(), column.size(), source_name_ + ": points");
  std::copy(values.begin(), values.end(), column.begin() + static_cast<std::ptrdiff_t>(begin));
}

void XyzFile::save(const std::filesystem::path& path) const {
  const std::string text = serialize();
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  });
}

std::string XyzFile::describe() const { return has_normals_ ? "xyz with normals" : "xyz"; }

std::unique_ptr<PointFile> XyzFile::clone() const { return std::make_unique<XyzFile>(*this); }

}  // namespace probedeform::io
