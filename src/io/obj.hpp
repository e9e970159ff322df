#pragma once
// OBJ (Wavefront): a mesh as text. The faces are read with tinyobjloader; the text itself is
// kept, so that saving rewrites only the numbers that changed.
//
//   # a comment                 every line that is not v or vn is kept byte for byte
//   mtllib body.mtl             (the .mtl file is not read)
//   o body / g arm / s 1 / usemtl skin
//   v 0.5 1 -2                  a vertex: x y z, or x y z w, or x y z r g b
//   vt 0.25 0.5                 a texture coordinate
//   vn 0 0 1                    a normal, shared by index
//   f 1/1/1 2/2/1 3/3/1 4/4/1   a face: per corner v, v/vt, v//vn or v/vt/vn, counted from
//                               1; -1 is the last vertex (normal, ...) above the line
//   l 1 2 / p 3                 lines and points: kept, not faces
//
// The attributes are x y z and, when some v line carries colours, r g b; a v line without
// them reads 1 1 1, as tinyobjloader says. All Float64. A w is kept as text, not an
// attribute; a file whose v lines mix w and colours (4 and 6 numbers) is refused, since
// the two read alike ("v x y z w" is "v x y z r" to tinyobjloader). A v or vn line may
// end in a # comment. polygons() are the f lines in file order, each with all its
// corners (no triangulation); indexed_normals() are the vn lines in order, each hosted by
// the vertex of the first face corner, in file order, that names it.
//
// save() writes the text as read, except in the v and vn lines whose numbers changed,
// where only the tokens of the changed numbers are replaced by their shortest text
// (io/text_number.hpp): spacing, comments, trailing whitespace and line breaks (\n, \r\n)
// stay. An untouched file saves byte for byte. A vertex without colour tokens whose colour
// changed from 1 1 1 gets " r g b" after its z.
//
// Errors: IoError if the file cannot be read. InputError "<path>: line N: <what>" for a v
// or vn line that does not hold numbers (or holds too few or too many), a face of fewer
// than 3 corners, a face corner naming a vertex or normal that does not exist (its index
// read as a whole number of any size: tinyobjloader's atoi wrapped 4294967297 to 1) or
// not a whole number, a NUL byte, a last line other than blanks or a comment without a
// line break (a cut inside it would still read); "<path>: no vertices" for a file without
// a v line; tinyobjloader's own errors (e.g. an index of 0) as "<path>: <its message>".
#include <cstddef>
#include <cstdint>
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

class ObjFile final : public detail::DoubleColumnsFile {
 public:
  // Reads a file. Throws IoError or InputError "<path>: ...".
  static ObjFile load(const std::filesystem::path& path);
  // Parses text held in memory; `source_name` starts every error message.
  static ObjFile parse(std::string text, std::string_view source_name);

  // The file's text as save() writes it.
  std::string serialize() const;

  bool has_colours() const { return has_colours_; }

  FileFormat format() const override { return FileFormat::Obj; }
  void save(const std::filesystem::path& path) const override;
  Polygons polygons() const override { return polygons_; }
  IndexedNormals indexed_normals() const override;
  void write_indexed_normals(std::span<const double> xyz) override;
  std::string describe() const override { return "obj"; }
  // Texture coordinates, objects, groups, materials, lines and points, w (the faces and
  // normals are polygons() and indexed_normals()).
  std::vector<std::string> extra_content() const override;
  std::unique_ptr<PointFile> clone() const override;

 private:
  ObjFile() = default;

  // What extra_content() reports, counted while reading.
  struct Summary {
    std::size_t texture_coordinates = 0;
    std::size_t objects = 0;
    std::size_t lines = 0;               // l elements
    std::size_t points = 0;              // p elements
    std::size_t with_w = 0;              // v lines of 4 numbers
    std::vector<std::string> groups;     // distinct g names, in order
    std::vector<std::string> mtllibs;    // the text after each mtllib
    std::vector<std::string> materials;  // distinct usemtl names, in order
  };

  std::string text_;
  bool has_colours_ = false;
  // The columns (x y z, then r g b with colours) as read; columns() are as now.
  std::vector<std::vector<double>> read_columns_;
  std::vector<detail::LineSpan> vertex_lines_;
  // vn: 3K interleaved, as now and as read.
  std::vector<double> normals_;
  std::vector<double> read_normals_;
  std::vector<detail::LineSpan> normal_lines_;
  std::vector<std::uint32_t> normal_hosts_;
  Polygons polygons_;
  Summary summary_;
};

}  // namespace probedeform::io
