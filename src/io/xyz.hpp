#pragma once
// XYZ: points as text, one per line.
//
//   # comment lines and blank lines are skipped
//   0.5 1 -2                 x y z
//   0.5 1 -2 0 0 1           or x y z nx ny nz; every line of a file has the same arity
//
// Numbers are separated by spaces or tabs; lines end in \n or \r\n. The attributes are x,
// y, z and, where the file has them, nx, ny, nz, all Float64. save() of a file that was
// read writes its text as read (comments, spacing, line breaks), except that a number
// whose value changed, bit for bit (-0 against 0 counts), is replaced by its shortest text
// (io/text_number.hpp): an untouched file saves byte for byte. A file built from values
// is written one line per point, each number in its shortest form.
//
// Errors: InputError "<source>: line N: <what>" for a token that is not a number (or out
// of double's range), for a line of the wrong arity and for a last line of numbers without
// a line break (a number cut short still reads, so a complete file ends with one);
// "<source>: no points" for a file without a point line (an empty file is more likely a
// failed write than an empty cloud). A cut between lines reads as the points before it.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/double_columns_file.hpp"
#include "io/point_file.hpp"
#include "io/text_lines.hpp"

namespace probedeform::io {

class XyzFile final : public detail::DoubleColumnsFile {
 public:
  // Points from interleaved positions (3N) and optionally interleaved normals (3N, or
  // empty for none). Throws std::invalid_argument on sizes that do not fit.
  explicit XyzFile(std::span<const double> positions, std::span<const double> normals = {});

  // Reads a file (memory-mapped). Throws IoError or InputError "<path>: ...".
  static XyzFile load(const std::filesystem::path& path);
  // Parses text held in memory; `source_name` starts every error message.
  static XyzFile parse(std::span<const std::byte> bytes, std::string_view source_name);

  // The file's text as save() writes it.
  std::string serialize() const;

  bool has_normals() const { return has_normals_; }

  FileFormat format() const override { return FileFormat::Xyz; }
  void save(const std::filesystem::path& path) const override;
  std::string describe() const override;
  std::vector<std::string> extra_content() const override { return {}; }
  std::unique_ptr<PointFile> clone() const override;

 private:
  XyzFile() = default;
  // Empty columns x y z, then nx ny nz if has_normals_; `source` starts their messages.
  void set_xyz_columns(std::string_view source);

  bool has_normals_ = false;
  // The text as read (empty for a file built from values), where its point lines lie, and
  // the columns as read; columns() are as now.
  std::string text_;
  std::vector<detail::LineSpan> point_lines_;
  std::vector<std::vector<double>> read_columns_;
};

}  // namespace probedeform::io
