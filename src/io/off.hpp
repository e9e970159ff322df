#pragma once
// OFF (Geomview Object File Format, ASCII): a mesh as text, read by us and written back
// line by line.
//
//   COFF                   the keyword: OFF, COFF (vertex colours), NOFF (vertex normals)
//                          or CNOFF (both)
//   # a comment            '#' comments out the rest of any line, also right after a
//                          number ("0 0#red"); blank lines are skipped
//   4 2 0                  the counts: vertices faces edges (may follow the keyword on
//                          its line; the edge count is not used)
//   0 0 0 1 0 0 1          one vertex per line: x y z [nx ny nz] [r g b [a]]
//   ...
//   4 0 1 2 3 255 0 0      one face per line: corner count n, n vertex indices counted
//                          from 0, then optionally the face's colour (kept, not read)
//
// The attributes are x y z, nx ny nz (NOFF, CNOFF) and r g b, with a where the vertex
// lines have 4 colour numbers (COFF, CNOFF; every vertex line the same), all Float64.
// polygons() are the face lines in order. save() writes the text as read, except that a
// vertex line whose numbers changed has those tokens replaced by their shortest text
// (io/text_number.hpp), its other bytes kept: an untouched file saves byte for byte.
//
// Errors: IoError if the file cannot be read. InputError "<path>: line N: <what>" for a
// missing or unknown keyword (binary OFF and the ST, 4 and n variants are refused), a
// missing counts line, a token that is not a number, a vertex line with the wrong count
// of numbers, a face of fewer than 3 corners or with fewer indices than it says, a face
// index out of range, fewer vertex or face lines than the counts announce, lines after
// the last face, or a last line other than blanks or a comment without a line break (a
// last face cut short, "3 1 3 2" to "3 1 3", would still read).
#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/double_columns_file.hpp"
#include "io/point_file.hpp"
#include "io/polygons.hpp"
#include "io/text_lines.hpp"

namespace probedeform::io {

class OffFile final : public detail::DoubleColumnsFile {
 public:
  // Reads a file. Throws IoError or InputError "<path>: ...".
  static OffFile load(const std::filesystem::path& path);
  // Parses text held in memory; `source_name` starts every error message.
  static OffFile parse(std::string text, std::string_view source_name);

  // The file's text as save() writes it.
  std::string serialize() const;

  bool has_normals() const { return has_normals_; }
  // 0 (no colours), 3 (r g b) or 4 (r g b a).
  std::size_t colour_components() const { return colour_components_; }

  FileFormat format() const override { return FileFormat::Off; }
  void save(const std::filesystem::path& path) const override;
  Polygons polygons() const override { return polygons_; }
  // "off", or "off COFF" / "off NOFF" / "off CNOFF".
  std::string describe() const override;
  // The header's edge count, faces that carry a colour.
  std::vector<std::string> extra_content() const override;
  std::unique_ptr<PointFile> clone() const override;

 private:
  OffFile() = default;
  // The attributes' names in column order: x y z, then nx ny nz, then r g b [a].
  std::vector<std::string> names() const;

  std::string text_;
  bool has_normals_ = false;
  std::size_t colour_components_ = 0;
  std::size_t edge_count_ = 0;
  std::size_t coloured_faces_ = 0;
  // The columns (one per attribute, in names() order) as read; columns() are as now.
  std::vector<std::vector<double>> read_columns_;
  std::vector<detail::LineSpan> vertex_lines_;
  Polygons polygons_;
};

}  // namespace probedeform::io
