#include "io/off.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <utility>

#include "io/message.hpp"
#include "io/text_number.hpp"
#include "util/error.hpp"

namespace probedeform::io {

namespace {

using detail::fail;
using detail::fail_at_line;
using detail::LineSpan;
using detail::parse_double;
using detail::quote;

// A whole number in [0, limit), or -1: indices and corner counts may be written "3.0".
double whole_number(std::string_view token, std::string_view source, std::size_t line) {
  const double value = parse_double(token, source, line);
  return value == std::floor(value) ? value : -1;
}

// Geomview's face colour: an index into a colour map, or r g b, or r g b a.
constexpr std::size_t max_face_colour = 4;

enum class Stage { Keyword, Counts, Vertices, Faces, Done };

// The tokens of an OFF line: '#' starts a comment anywhere, also right after a number
// (files in use have vertex lines like "1 -1 0 0.9 0 0#red").
void off_tokens(std::string_view line, std::vector<std::string_view>& tokens) {
  detail::split_tokens(line.substr(0, line.find('#')), tokens);
}

}  // namespace

OffFile OffFile::load(const std::filesystem::path& path) { return parse(detail::read_text_file(path), path.string()); }

OffFile OffFile::parse(std::string text, std::string_view source_name) {
  OffFile file;
  file.text_ = std::move(text);
  const std::string source(source_name);

  Stage stage = Stage::Keyword;
  std::uint64_t vertex_count = 0;
  std::uint64_t face_count = 0;
  bool has_colours = false;
  std::size_t width = 0;  // numbers per vertex line, fixed by the first
  std::size_t first_vertex_line = 0;
  std::size_t last_line = 0;
  std::vector<std::string_view> tokens;
  // The columns of names(), once has_normals_ and colour_components_ are known.
  const auto make_columns = [&] { file.set_columns(file.names(), source, "this OFF file"); };

  const auto read_counts = [&](std::span<const std::string_view> counts, std::size_t number) {
    std::array<std::uint64_t, 3> values{};
    bool ok = counts.size() == 3;
    for (std::size_t k = 0; ok && k < 3; ++k)
      ok = detail::parse_number(counts[k], values[k]) == detail::ParseStatus::Ok;
    if (!ok) {
      fail_at_line(source, number, "expected the counts 'vertices faces edges' (three whole numbers)");
    }
    if (values[0] >= PointFile::kNoHost) {
      fail_at_line(source, number, std::to_string(values[0]) + " vertices is more than this reader indexes");
    }
    vertex_count = values[0];
    face_count = values[1];
    file.edge_count_ = values[2];
    // Reserve no more than the text could hold (a vertex line takes 6 bytes at least).
    const std::size_t room = file.text_.size() / 6;
    file.vertex_lines_.reserve(std::min<std::uint64_t>(vertex_count, room));
    file.polygons_.offsets.reserve(std::min<std::uint64_t>(face_count, room) + 1);
    stage = vertex_count > 0 ? Stage::Vertices : face_count > 0 ? Stage::Faces : Stage::Done;
  };

  const auto read_keyword = [&](std::size_t number) {
    const std::string_view keyword = tokens[0];
    if (keyword == "OFF" || keyword == "COFF" || keyword == "NOFF" || keyword == "CNOFF") {
      has_colours = keyword.front() == 'C';
      file.has_normals_ = keyword.find('N') != std::string_view::npos;
    } else if (keyword.size() > 3 && keyword.substr(keyword.size() - 3) == "OFF") {
      fail_at_line(source, number,
                   "unsupported OFF variant " + quote(keyword) + "; this reader knows OFF, COFF, NOFF and CNOFF");
    } else {
      fail_at_line(source, number, "expected the keyword OFF, COFF, NOFF or CNOFF, not " + quote(keyword));
    }
    if (tokens.size() > 1 && tokens[1] == "BINARY") {
      fail_at_line(source, number, "binary OFF is not supported; only ASCII OFF is read");
    }
    if (tokens.size() == 1) {
      stage = Stage::Counts;
    } else {
      read_counts(std::span<const std::string_view>(tokens).subspan(1), number);
    }
  };

  const auto read_vertex = [&](std::size_t number, LineSpan span) {
    const std::size_t base = file.has_normals_ ? 6 : 3;
    if (width == 0) {
      // The first vertex line fixes the colour components.
      const std::size_t colours = tokens.size() - std::min(tokens.size(), base);
      if (tokens.size() < base || (has_colours ? colours != 3 && colours != 4 : colours != 0)) {
        const std::string expected = file.has_normals_ ? "x y z nx ny nz" : "x y z";
        fail_at_line(
            source, number,
            std::to_string(tokens.size()) + " numbers; a vertex line of this file holds " + expected +
                (has_colours ? " r g b [a] (" + std::to_string(base + 3) + " or " + std::to_string(base + 4) + ")"
                             : " (" + std::to_string(base) + ")"));
      }
      file.colour_components_ = colours;
      width = tokens.size();
      first_vertex_line = number;
      make_columns();
    } else if (tokens.size() != width) {
      fail_at_line(source, number,
                   std::to_string(tokens.size()) + " numbers, but line " + std::to_string(first_vertex_line) + " has " +
                       std::to_string(width));
    }
    for (std::size_t k = 0; k < width; ++k) file.column(k).push_back(parse_double(tokens[k], source, number));
    file.vertex_lines_.push_back(span);
    if (file.vertex_lines_.size() == vertex_count) stage = face_count > 0 ? Stage::Faces : Stage::Done;
  };

  const auto read_face = [&](std::size_t number) {
    const std::size_t face = file.polygons_.size();
    const double corners = whole_number(tokens[0], source, number);
    if (corners < 3) {
      fail_at_line(source, number,
                   "face " + std::to_string(face) + " has " + quote(tokens[0]) +
                       " corners; a face needs a whole number of at least 3");
    }
    const std::size_t count = static_cast<double>(tokens.size() - 1) < corners ? 0 : static_cast<std::size_t>(corners);
    if (count == 0) {
      fail_at_line(source, number,
                   "face " + std::to_string(face) + " says " + std::string(tokens[0]) + " corners but lists " +
                       std::to_string(tokens.size() - 1) + " indices");
    }
    for (std::size_t k = 1; k <= count; ++k) {
      const double index = whole_number(tokens[k], source, number);
      if (index < 0 || index >= static_cast<double>(vertex_count)) {
        fail_at_line(source, number,
                     "face " + std::to_string(face) + " refers to vertex " + std::string(tokens[k]) +
                         "; the file has " + std::to_string(vertex_count) + " vertices");
      }
      file.polygons_.indices.push_back(static_cast<std::uint32_t>(index));
    }
    const std::size_t colour = tokens.size() - 1 - count;
    if (colour > max_face_colour) {
      fail_at_line(source, number,
                   "face " + std::to_string(face) + " has " + std::to_string(colour) + " numbers after its " +
                       std::to_string(count) + " indices; a face colour has at most 4");
    }
    for (std::size_t k = 1 + count; k < tokens.size(); ++k) (void)parse_double(tokens[k], source, number);
    if (colour > 0) ++file.coloured_faces_;
    file.polygons_.offsets.push_back(file.polygons_.indices.size());
    if (file.polygons_.size() == face_count) stage = Stage::Done;
  };

  detail::for_each_line(file.text_, [&](std::size_t number, std::string_view line, std::size_t begin) {
    last_line = number;
    off_tokens(line, tokens);
    if (tokens.empty()) return;
    switch (stage) {
      case Stage::Keyword:
        return read_keyword(number);
      case Stage::Counts:
        return read_counts(tokens, number);
      case Stage::Vertices:
        return read_vertex(number, {begin, begin + line.size()});
      case Stage::Faces:
        return read_face(number);
      case Stage::Done:
        break;
    }
    fail_at_line(source, number,
                 "a line after the last of the " + std::to_string(face_count) + " faces the counts announce");
  });

  switch (stage) {
    case Stage::Keyword:
      fail(source, "no OFF keyword: the file is empty");
    case Stage::Counts:
      fail_at_line(source, last_line, "the file ends before the counts 'vertices faces edges'");
    case Stage::Vertices:
      fail_at_line(source, last_line,
                   "the file ends after " + std::to_string(file.vertex_lines_.size()) + " of the " +
                       std::to_string(vertex_count) + " vertices the counts announce");
    case Stage::Faces:
      fail_at_line(source, last_line,
                   "the file ends after " + std::to_string(file.polygons_.size()) + " of the " +
                       std::to_string(face_count) + " faces the counts announce");
    case Stage::Done:
      break;
  }
  detail::require_final_line_break(file.text_, "\r\n", source, last_line);
  if (width == 0) {
    // No vertex lines: the columns still exist, empty.
    file.colour_components_ = has_colours ? 3 : 0;
    make_columns();
  }
  file.read_columns_ = file.columns();
  return file;
}

std::vector<std::string> OffFile::names() const {
  std::vector<std::string> out{"x", "y", "z"};
  if (has_normals_) out.insert(out.end(), {"nx", "ny", "nz"});
  if (colour_components_ > 0) out.insert(out.end(), {"r", "g", "b"});
  if (colour_components_ == 4) out.push_back("a");
  return out;
}

std::string OffFile::serialize() const {
  std::string out;
  out.reserve(text_.size());
  const std::string_view text = text_;
  std::size_t copied = 0;  // text[0, copied) is in `out`
  std::vector<std::string_view> tokens;
  const std::size_t width = columns().size();
  std::vector<double> before(width);
  std::vector<double> after(width);
  for (std::size_t v = 0; v < vertex_lines_.size(); ++v) {
    bool changed = false;
    for (std::size_t k = 0; k < width; ++k) {
      before[k] = read_columns_[k][v];
      after[k] = columns()[k][v];
      changed = changed || !detail::same_bits(before[k], after[k]);
    }
    if (!changed) continue;
    const LineSpan span = vertex_lines_[v];
    const std::string_view line = text.substr(span.begin, span.end - span.begin);
    off_tokens(line, tokens);
    out.append(text.substr(copied, span.begin - copied));
    detail::append_updated_line(line, tokens, 0, before, after, out);
    copied = span.end;
  }
  out.append(text.substr(copied));
  return out;
}

void OffFile::save(const std::filesystem::path& path) const { detail::write_text_file(path, serialize()); }

std::string OffFile::describe() const {
  const std::string keyword = std::string(colour_components_ > 0 ? "C" : "") + (has_normals_ ? "N" : "") + "OFF";
  return keyword == "OFF" ? "off" : "off " + keyword;
}

std::vector<std::string> OffFile::extra_content() const {
  std::vector<std::string> out;
  if (edge_count_ != 0) out.push_back("edges (counted in the header): " + std::to_string(edge_count_));
  if (coloured_faces_ != 0) out.push_back("faces with a colour: " + std::to_string(coloured_faces_));
  return out;
}

std::unique_ptr<PointFile> OffFile::clone() const { return std::make_unique<OffFile>(*this); }

}  // namespace probedeform::io
