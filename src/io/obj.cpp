#include "io/obj.hpp"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <istream>
#include <limits>
#include <stdexcept>
#include <streambuf>
#include <unordered_set>
#include <utility>

#include "io/message.hpp"
#include "util/error.hpp"

namespace probedeform::io {

namespace {

using detail::fail;
using detail::fail_at_line;
using detail::LineSpan;
using detail::parse_double;
using detail::quote;

// tinyobjloader reads a std::istream; this one reads the text where it lies, without the
// copy a std::istringstream makes (std::spanstream is C++23). Nothing is ever written
// through it: the reader only calls sbumpc and sgetc.
class TextBuffer : public std::streambuf {
 public:
  explicit TextBuffer(std::string_view text) {
    char* begin = const_cast<char*>(text.data());
    setg(begin, begin, begin + text.size());
  }
};

// tinyobjloader's message, which ends in line breaks, as one line.
std::string one_line(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  std::replace(text.begin(), text.end(), '\r', ' ');
  const auto end = text.find_last_not_of(' ');
  text.erase(end == std::string::npos ? 0 : end + 1);
  return text;
}

// One f line, as the scan saw it: what the faces from tinyobjloader are checked against
// and what their error messages need.
struct FaceLine {
  std::size_t number = 0;  // line number
  LineSpan span;
  std::size_t corners = 0;
  std::size_t first_corner = 0;    // its corners' indices: Corners, from here
  std::size_t vertices_above = 0;  // v lines before this line: what -1 counts back from
  std::size_t normals_above = 0;
};

// A face corner's v and vn indices as written (v, v/vt, v//vn or v/vt/vn), read strictly
// as whole numbers: tinyobjloader reads them with atoi, which takes "1.5" as 1 and wraps
// 4294967297 to 1. Beyond the int64 range an index saturates, still out of any range.
struct CornerIndices {
  static constexpr std::int64_t kAbsent = 0;  // no vn part (0 is no index in OBJ)
  static constexpr std::int64_t kNotWhole = std::numeric_limits<std::int64_t>::min();
  std::int64_t vertex = kAbsent;
  std::int64_t normal = kAbsent;
};

std::int64_t parse_index(std::string_view text) {
  if (text.empty()) return CornerIndices::kNotWhole;
  std::int64_t value = 0;
  const auto result = std::from_chars(text.data() + (text.front() == '+'), text.data() + text.size(), value);
  if (result.ptr != text.data() + text.size() ||
      (result.ec != std::errc() && result.ec != std::errc::result_out_of_range)) {
    return CornerIndices::kNotWhole;
  }
  if (result.ec == std::errc::result_out_of_range) {
    value =
        text.front() == '-' ? std::numeric_limits<std::int64_t>::min() + 1 : std::numeric_limits<std::int64_t>::max();
  }
  return value;
}

CornerIndices parse_corner(std::string_view token) {
  CornerIndices corner;
  const auto first = token.find('/');
  corner.vertex = parse_index(token.substr(0, first));
  if (first == std::string_view::npos) return corner;
  const auto second = token.find('/', first + 1);
  if (second != std::string_view::npos && second + 1 < token.size()) {
    corner.normal = parse_index(token.substr(second + 1));
  }
  return corner;
}

// `name` appended to `names` unless `seen` has it: a file may have 10^5 groups.
void add_distinct(std::vector<std::string>& names, std::unordered_set<std::string>& seen, std::string name) {
  if (seen.insert(name).second) names.push_back(std::move(name));
}

// The text of corner `corner` of the face on `line`.
std::string corner_text(std::string_view text, const FaceLine& line, std::size_t corner) {
  std::vector<std::string_view> tokens;
  detail::split_tokens(text.substr(line.span.begin, line.span.end - line.span.begin), tokens);
  return corner + 1 < tokens.size() ? std::string(tokens[corner + 1]) : std::string();
}

struct Faces {
  Polygons polygons;
  std::vector<std::uint32_t> normal_hosts;
};

// The faces, read with tinyobjloader and checked against the f lines of the scan.
Faces read_faces(std::string_view text, std::string_view source, std::size_t vertices, std::size_t normals,
                 const std::vector<FaceLine>& face_lines, const std::vector<CornerIndices>& corners);

}  // namespace

ObjFile ObjFile::load(const std::filesystem::path& path) { return parse(detail::read_text_file(path), path.string()); }

ObjFile ObjFile::parse(std::string text, std::string_view source_name) {
  ObjFile file;
  file.text_ = std::move(text);
  const std::string source(source_name);
  const std::string_view all = file.text_;

  // The scan: every v and vn line's numbers (read strictly: tinyobjloader reads a bad
  // number as 0) and where they lie, and the f lines. first_w and first_colour are the
  // numbers of the first v line with a w and the first with colours, 0 for none.
  std::vector<FaceLine> face_lines;
  std::vector<CornerIndices> corner_indices;  // of every f line, in order
  std::size_t first_w = 0;
  std::size_t first_colour = 0;
  std::vector<std::string_view> tokens;
  std::array<std::vector<double>, 6> columns;  // x y z r g b; r g b 1 where a line has none
  std::unordered_set<std::string> seen_groups, seen_materials;
  std::size_t last_line = 0;
  detail::for_each_line(all, [&](std::size_t number, std::string_view line, std::size_t begin) {
    last_line = number;
    if (line.find('\0') != std::string_view::npos) {
      fail_at_line(source, number, "a NUL byte: an OBJ file is text");
    }
    detail::split_tokens(line, tokens);
    if (tokens.empty()) return;
    const std::string_view keyword = tokens[0];
    const LineSpan span{begin, begin + line.size()};
    if (keyword == "v") {
      const std::size_t count = tokens.size() - 1;
      if (count != 3 && count != 4 && count != 6) {
        fail_at_line(source, number,
                     "a v line of " + std::to_string(count) + " numbers (expected x y z, x y z w or x y z r g b)");
      }
      for (std::size_t k = 0; k < 3; ++k) {
        columns[k].push_back(parse_double(tokens[1 + k], source, number));
      }
      for (std::size_t k = 3; k < 6; ++k) {
        columns[k].push_back(count == 6 ? parse_double(tokens[1 + k], source, number) : 1.0);
      }
      if (count == 4) {
        (void)parse_double(tokens[4], source, number);
        ++file.summary_.with_w;
        if (first_w == 0) first_w = number;
      }
      if (count == 6 && first_colour == 0) first_colour = number;
      file.vertex_lines_.push_back(span);
    } else if (keyword == "vn") {
      if (tokens.size() != 4) {
        fail_at_line(source, number, "a vn line of " + std::to_string(tokens.size() - 1) + " numbers (expected x y z)");
      }
      for (std::size_t k = 1; k < 4; ++k) file.normals_.push_back(parse_double(tokens[k], source, number));
      file.normal_lines_.push_back(span);
    } else if (keyword == "f") {
      const std::size_t corners = tokens.size() - 1;
      if (corners < 3) {
        fail_at_line(source, number, "a face of " + std::to_string(corners) + " corners; a face needs at least 3");
      }
      face_lines.push_back(
          {number, span, corners, corner_indices.size(), file.vertex_lines_.size(), file.normal_lines_.size()});
      for (std::size_t k = 1; k < tokens.size(); ++k) corner_indices.push_back(parse_corner(tokens[k]));
    } else if (keyword == "vt") {
      ++file.summary_.texture_coordinates;
    } else if (keyword == "o") {
      ++file.summary_.objects;
    } else if (keyword == "g" && tokens.size() > 1) {
      // tinyobjloader's name for a line of several groups: the names joined by spaces.
      std::string name(tokens[1]);
      for (std::size_t k = 2; k < tokens.size(); ++k) name += " " + std::string(tokens[k]);
      add_distinct(file.summary_.groups, seen_groups, std::move(name));
    } else if (keyword == "mtllib" && tokens.size() > 1) {
      const auto start = static_cast<std::size_t>(tokens[1].data() - line.data());
      const auto end = static_cast<std::size_t>(tokens.back().data() - line.data()) + tokens.back().size();
      file.summary_.mtllibs.emplace_back(line.substr(start, end - start));
    } else if (keyword == "usemtl" && tokens.size() > 1) {
      add_distinct(file.summary_.materials, seen_materials, std::string(tokens[1]));
    } else if (keyword == "l") {
      ++file.summary_.lines;
    } else if (keyword == "p") {
      ++file.summary_.points;
    }
  });

  detail::require_final_line_break(all, "\r\n", source, last_line);
  // No count says how many vertices there should be: a file without any is more likely a
  // failed write or a cut than a mesh of none.
  if (file.vertex_lines_.empty()) fail(source, "no vertices: an OBJ file holds a v line per vertex");
  if (first_w != 0 && first_colour != 0) {
    fail_at_line(source, std::max(first_w, first_colour),
                 "line " + std::to_string(first_w) + " has x y z w and line " + std::to_string(first_colour) +
                     " has x y z r g b; a file cannot mix the two (they read alike)");
  }
  file.has_colours_ = first_colour != 0;
  std::vector<std::string> names{"x", "y", "z"};
  if (file.has_colours_) names.insert(names.end(), {"r", "g", "b"});
  file.set_columns(std::move(names), source, "this OBJ file");
  for (std::size_t k = 0; k < file.columns().size(); ++k) file.column(k) = std::move(columns[k]);
  file.read_columns_ = file.columns();
  file.read_normals_ = file.normals_;
  Faces faces =
      read_faces(file.text_, source, file.point_count(), file.normals_.size() / 3, face_lines, corner_indices);
  file.polygons_ = std::move(faces.polygons);
  file.normal_hosts_ = std::move(faces.normal_hosts);
  return file;
}

namespace {

Faces read_faces(std::string_view text, std::string_view source, std::size_t vertices, std::size_t normals,
                 const std::vector<FaceLine>& face_lines, const std::vector<CornerIndices>& corner_indices) {
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warning;
  std::string error;
  TextBuffer buffer(text);
  std::istream stream(&buffer);
  // No material reader: mtllib lines are kept, not followed. No triangulation, no colour
  // fallback (the colours are ours).
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warning, &error, &stream, nullptr,
                        /*triangulate=*/false, /*default_vcols_fallback=*/false)) {
    fail(source, one_line(error.empty() ? "tinyobjloader could not read the file" : error));
  }

  // tinyobjloader keeps the faces of each o/g/usemtl run in a shape, in file order: face k
  // of all shapes together is the k-th f line. It counts at most 255 corners per face, so
  // the corner counts come from the scan, checked where tinyobjloader can say them.
  std::size_t face_count = 0;
  std::size_t corner_count = 0;
  for (const auto& shape : shapes) {
    face_count += shape.mesh.num_face_vertices.size();
    corner_count += shape.mesh.indices.size();
  }
  std::size_t scanned_corners = 0;
  for (const auto& line : face_lines) scanned_corners += line.corners;
  if (attrib.vertices.size() != 3 * vertices || attrib.normals.size() != 3 * normals ||
      face_count != face_lines.size() || corner_count != scanned_corners) {
    fail(source, "tinyobjloader read " + std::to_string(attrib.vertices.size() / 3) + " vertices, " +
                     std::to_string(face_count) + " faces where the file has " + std::to_string(vertices) +
                     " v lines and " + std::to_string(face_lines.size()) + " f lines");
  }

  Faces faces;
  Polygons& polygons = faces.polygons;
  polygons.offsets.reserve(face_lines.size() + 1);
  polygons.indices.reserve(corner_count);
  faces.normal_hosts.assign(normals, PointFile::kNoHost);
  std::size_t face = 0;
  for (const auto& shape : shapes) {
    std::size_t corner_index = 0;
    for (const unsigned char tiny_corners : shape.mesh.num_face_vertices) {
      const FaceLine& line = face_lines[face++];
      if (tiny_corners != static_cast<unsigned char>(line.corners)) {
        fail_at_line(source, line.number,
                     "tinyobjloader read " + std::to_string(tiny_corners) + " corners where the line has " +
                         std::to_string(line.corners));
      }
      for (std::size_t corner = 0; corner < line.corners; ++corner) {
        const tinyobj::index_t& index = shape.mesh.indices[corner_index++];
        const CornerIndices& written = corner_indices[line.first_corner + corner];
        const auto fail_corner = [&](const std::string& what) {
          fail_at_line(source, line.number, "face corner " + quote(corner_text(text, line, corner)) + " " + what);
        };
        // The index as written, resolved (counted from 1, or back from the line above for a
        // negative one) and checked against `count`; -1 for one before the first.
        const auto resolve = [&](std::int64_t raw, std::size_t above, std::size_t count, const std::string& kind,
                                 const std::string& kinds, const std::string& lines) -> std::int64_t {
          if (raw == CornerIndices::kNotWhole) fail_corner("has a " + kind + " index that is not a whole number");
          const std::int64_t resolved = raw > 0 ? raw - 1 : static_cast<std::int64_t>(above) + raw;
          if (resolved < 0) {
            fail_corner("names a " + kind + " before the first (" + std::to_string(above) + " " + lines +
                        " lines above this line)");
          }
          if (static_cast<std::uint64_t>(resolved) >= count) {
            fail_corner("names " + kind + " " + std::to_string(raw) + ", but the file has " + std::to_string(count) +
                        " " + kinds);
          }
          return resolved;
        };
        const std::int64_t v = resolve(written.vertex, line.vertices_above, vertices, "vertex", "vertices", "v");
        // tinyobjloader's atoi must have read the same; if not, its faces are not the file's.
        if (v != index.vertex_index)
          fail_corner("was read by tinyobjloader as vertex " + std::to_string(index.vertex_index + 1));
        polygons.indices.push_back(static_cast<std::uint32_t>(v));
        if (written.normal == CornerIndices::kAbsent) continue;
        const std::int64_t n = resolve(written.normal, line.normals_above, normals, "normal", "normals", "vn");
        if (n != index.normal_index)
          fail_corner("was read by tinyobjloader as normal " + std::to_string(index.normal_index + 1));
        auto& host = faces.normal_hosts[static_cast<std::size_t>(n)];
        if (host == PointFile::kNoHost) host = static_cast<std::uint32_t>(v);
      }
      polygons.offsets.push_back(polygons.indices.size());
    }
  }
  return faces;
}

}  // namespace

PointFile::IndexedNormals ObjFile::indexed_normals() const { return {normals_, normal_hosts_}; }

void ObjFile::write_indexed_normals(std::span<const double> xyz) {
  if (xyz.size() != normals_.size()) {
    throw std::invalid_argument(source_name() + ": write_indexed_normals: " + std::to_string(xyz.size()) +
                                " values for " + std::to_string(normals_.size() / 3) + " normals");
  }
  normals_.assign(xyz.begin(), xyz.end());
}

std::string ObjFile::serialize() const {
  std::string out;
  out.reserve(text_.size());
  const std::string_view text = text_;
  std::size_t copied = 0;  // text[0, copied) is in `out`
  std::vector<std::string_view> tokens;
  std::array<double, 6> before{};
  std::array<double, 6> after{};
  // `tokens` are the line's, split by the caller.
  const auto rewrite = [&](LineSpan span, std::size_t numbers_before, std::size_t numbers_after) {
    const std::string_view line = text.substr(span.begin, span.end - span.begin);
    out.append(text.substr(copied, span.begin - copied));
    detail::append_updated_line(line, tokens, 1, std::span(before).first(numbers_before),
                                std::span(after).first(numbers_after), out);
    copied = span.end;
  };
  const auto changed = [&](std::size_t count) {
    for (std::size_t k = 0; k < count; ++k) {
      if (!detail::same_bits(before[k], after[k])) return true;
    }
    return false;
  };

  // The v and vn lines in file order, each rewritten only if one of its numbers changed.
  const std::size_t width = has_colours_ ? 6 : 3;
  std::size_t v = 0;
  std::size_t n = 0;
  while (v < vertex_lines_.size() || n < normal_lines_.size()) {
    const bool vertex_next =
        n == normal_lines_.size() || (v < vertex_lines_.size() && vertex_lines_[v].begin < normal_lines_[n].begin);
    if (vertex_next) {
      for (std::size_t k = 0; k < width; ++k) {
        before[k] = read_columns_[k][v];
        after[k] = columns()[k][v];
      }
      if (changed(width)) {
        // The colour tokens are there if the line has 6 numbers; a line of 3 reads 1 1 1
        // and gets colour tokens once its colour is no longer that.
        const LineSpan span = vertex_lines_[v];
        detail::split_tokens(text.substr(span.begin, span.end - span.begin), tokens);
        const bool colour_tokens = tokens.size() == 7;
        const bool colour_changed = width == 6 && !colour_tokens &&
                                    !std::equal(before.begin() + 3, before.end(), after.begin() + 3,
                                                [](double a, double b) { return detail::same_bits(a, b); });
        rewrite(span, colour_tokens ? 6 : 3, colour_tokens || colour_changed ? 6 : 3);
      }
      ++v;
    } else {
      for (std::size_t k = 0; k < 3; ++k) {
        before[k] = read_normals_[3 * n + k];
        after[k] = normals_[3 * n + k];
      }
      if (changed(3)) {
        const LineSpan span = normal_lines_[n];
        detail::split_tokens(text.substr(span.begin, span.end - span.begin), tokens);
        rewrite(span, 3, 3);
      }
      ++n;
    }
  }
  out.append(text.substr(copied));
  return out;
}

void ObjFile::save(const std::filesystem::path& path) const { detail::write_text_file(path, serialize()); }

std::vector<std::string> ObjFile::extra_content() const {
  std::vector<std::string> out;
  const auto count = [&](std::size_t value, const std::string& what) {
    if (value != 0) out.push_back(what + ": " + std::to_string(value));
  };
  const auto names = [](const std::vector<std::string>& list) {
    constexpr std::size_t shown = 8;
    std::string text;
    for (std::size_t k = 0; k < std::min(list.size(), shown); ++k) {
      if (k != 0) text += ", ";
      text += list[k];
    }
    if (list.size() > shown) text += ", ...";
    return text;
  };
  count(summary_.texture_coordinates, "texture coordinates (vt)");
  count(summary_.objects, "objects (o)");
  if (!summary_.groups.empty()) {
    out.push_back("groups (g): " + std::to_string(summary_.groups.size()) + ": " + names(summary_.groups));
  }
  for (const auto& library : summary_.mtllibs) out.push_back("mtllib " + library + " (kept, not read)");
  if (!summary_.materials.empty()) {
    out.push_back("materials (usemtl): " + std::to_string(summary_.materials.size()) + ": " +
                  names(summary_.materials));
  }
  count(summary_.lines, "lines (l)");
  count(summary_.points, "points (p)");
  count(summary_.with_w, "vertices with a w (kept as text)");
  return out;
}

std::unique_ptr<PointFile> ObjFile::clone() const { return std::make_unique<ObjFile>(*this); }

}  // namespace probedeform::io
