#pragma once
// PLY (Stanford polygon file format): read, build, write. Our own codec; Debian has none
// that keeps everything a file holds.
//
// The format. A text header, then the data of each element in header order:
//
//   ply                                    magic, the first line
//   format binary_little_endian 1.0        or ascii, binary_big_endian
//   comment made by a scanner              kept, in order
//   obj_info scanner 42                    kept, in order
//   element vertex 8                       an element: name, row count
//   property float x                       a column: type, name
//   property uchar red
//   element face 6
//   property list uchar int vertex_indices a list: count type, value type, name
//   end_header
//
// Types: char uchar short ushort int uint float double, or int8 uint8 int16 uint16 int32
// uint32 float32 float64. A list's count type is an integer type. Binary data is the rows
// of each element back to back, each row its properties in order, a list as its count
// then its values, in the format's byte order with no padding. ASCII data is the same
// values as whitespace-separated numbers (by convention one row per line; this reader
// only counts tokens).
//
// What we keep. Every element, property (in its own type), comment and obj_info line.
// The header text itself is kept verbatim and written back as long as the structure it
// describes is unchanged (same encoding, comments, elements, counts, properties and
// types), so a binary file that is read and saved comes back byte for byte. ASCII data
// read into the same elements, properties, types and list lengths is written back as
// read, except that a value whose bits changed (-0 against 0 counts) is replaced by its
// shortest text; other ASCII data is written one row per line in that shortest text.
//
// How it is stored. By column: one Column (typed array) per property; a list property is
// offsets (rows + 1, into the values) plus one Column of all rows' values concatenated.
// Binary rows of fixed size (no lists) are kept as read instead: one buffer of the
// element's rows, in the machine's byte order, with each property in place in every row
// until its Column is asked for (PlyProperty::values(): gathered then, once, and the
// column is its value from then on). Reading and writing through PointFile, and changing
// values in place (PlyProperty::in_place), work on the rows without a copy, and an element
// whose properties are all still in its rows is written from them in one piece: a file
// read and saved costs a copy each way and nothing per property.
// The "vertex" element's properties are the PointFile attributes; x, y and z must be
// scalar properties of it.
//
// Meshes. The faces (PointFile::polygons) are the "face" element's list property
// "vertex_indices" (or "vertex_index", the other spelling in use), the face attributes
// its scalar properties. Every index must name a vertex: one that does not (negative, past
// the last vertex, or not a whole number) is an InputError at load, "mesh.ply: face 12
// refers to vertex 900; the file has 800 vertices".
//
// Errors. parse() and load() throw InputError "<source>: <what>", with "line N: " for
// header and ASCII problems, "truncated: element 'vertex' needs 1200 bytes more" where
// data ends early, and an error for data left after the last element (the header's
// counts are wrong either way) and for ASCII data whose last value has no white space
// after it (a value cut short would still read). Nothing is allocated beyond what the
// input's size could hold, whatever the header claims.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "io/column.hpp"
#include "io/point_file.hpp"

namespace probedeform::io {

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

// "ascii", "binary_little_endian", "binary_big_endian".
std::string_view ply_encoding_name(PlyEncoding encoding);

// One header line that is not structure.
struct PlyComment {
  enum class Kind { Comment, ObjInfo };
  Kind kind = Kind::Comment;
  std::string text;  // after "comment " / "obj_info "; no line breaks

  bool operator==(const PlyComment&) const = default;
};

namespace detail {
struct PlyRows;  // an element's rows of fixed size, as read (ply.cpp)
}

// A scalar property's values where they lie, to be changed in place: value i is
// first[i * stride] (stride 1 in a column, the row's size in values in rows). `first` is
// null where rows do not hold T at addresses aligned for it.
template <class T>
struct StridedSpan {
  T* first = nullptr;
  std::size_t stride = 1;
  T& operator[](std::size_t i) const { return first[i * stride]; }
};

// One property of an element: a scalar column (one value per row) or a list (a variable
// number of values per row).
class PlyProperty {
 public:
  // A scalar property.
  PlyProperty(std::string name, Column values);
  // A list property: row r's values are values[offsets[r] .. offsets[r + 1]).
  PlyProperty(std::string name, ScalarType count_type, std::vector<std::uint64_t> offsets, Column values);
  // A scalar property of `type` at byte `offset` of each of `rows` (the reader's).
  PlyProperty(std::string name, ScalarType type, std::shared_ptr<detail::PlyRows> rows, std::size_t offset);
  PlyProperty(const PlyProperty& other);
  PlyProperty(PlyProperty&& other) noexcept;
  PlyProperty& operator=(const PlyProperty& other);
  PlyProperty& operator=(PlyProperty&& other) noexcept;
  ~PlyProperty() = default;

  const std::string& name() const { return name_; }
  // The value type (for lists, the type of each list entry).
  ScalarType type() const { return values_.type(); }
  bool is_list() const { return is_list_; }
  // The type the file stores each row's list length in; meaningful for lists only.
  ScalarType count_type() const { return count_type_; }

  // Scalars: one value per row. Lists: every row's values, concatenated. The values may
  // be changed in place (or replaced by a column of another type for a scalar); the
  // number of values must stay, which save() and serialize() check. A property still in
  // its element's rows is gathered into its column by the first call (safe from several
  // threads at once), which is what counts from then on.
  const Column& values() const;
  Column& values();
  // Whether the values still lie in the element's rows (read from binary rows of fixed
  // size, values() never asked for).
  bool in_rows() const { return in_rows_.load(std::memory_order_acquire); }
  // A scalar's values where they lie (see StridedSpan), without gathering them: in the
  // rows while in_rows(), else in the column. T must be type() (std::invalid_argument
  // otherwise, and for a list).
  template <class T>
  StridedSpan<T> in_place();

  // Lists: rows + 1 non-decreasing offsets into values(), the first 0. Empty for scalars.
  std::span<const std::uint64_t> offsets() const { return offsets_; }
  // Lists: the number of values in `row`.
  std::size_t list_size(std::size_t row) const;

  // The rows the values lie in while in_rows() (null for a property made as a column) and
  // the property's byte offset in each row: the writer's and PlyElement's.
  const std::shared_ptr<detail::PlyRows>& rows() const { return rows_; }
  std::size_t row_offset() const { return row_offset_; }
  void rebind_rows(std::shared_ptr<detail::PlyRows> rows) { rows_ = std::move(rows); }

 private:
  void gather() const;

  std::string name_;
  mutable Column values_;  // empty, of the property's type, while in_rows()
  bool is_list_ = false;
  ScalarType count_type_ = ScalarType::UInt8;
  std::vector<std::uint64_t> offsets_;
  std::shared_ptr<detail::PlyRows> rows_;
  std::size_t row_offset_ = 0;
  mutable std::atomic<bool> in_rows_{false};
};

// A named set of rows with the same properties ("vertex", "face", "edge", "camera", ...).
class PlyElement {
 public:
  PlyElement(std::string name, std::size_t count);
  // A copy has rows of its own.
  PlyElement(const PlyElement& other);
  PlyElement& operator=(const PlyElement& other);
  PlyElement(PlyElement&&) = default;
  PlyElement& operator=(PlyElement&&) = default;

  const std::string& name() const { return name_; }
  std::size_t count() const { return count_; }
  const std::deque<PlyProperty>& properties() const { return properties_; }
  const PlyProperty* find(std::string_view property) const;
  PlyProperty* find(std::string_view property);

  // Appends a scalar property; values.size() must equal count(). References to
  // properties stay valid as more are added. Throws std::invalid_argument on a wrong
  // size, a duplicate or empty name.
  PlyProperty& add_property(std::string name, Column values);
  // Appends a list property from offsets (count() + 1 of them, non-decreasing, from 0 to
  // values.size()). Throws std::invalid_argument if they are inconsistent, if count_type
  // is not an integer type or a row is longer than count_type can say.
  PlyProperty& add_list_property(std::string name, ScalarType count_type, std::vector<std::uint64_t> offsets,
                                 Column values);
  // Appends a list property in which every row has `row_size` values (a triangle or quad
  // face list): values.size() must equal count() * row_size.
  PlyProperty& add_list_property(std::string name, ScalarType count_type, std::size_t row_size, Column values);
  // Removes a property; false if there is none of that name.
  bool remove_property(std::string_view property);

  // The reader's: the element's rows of fixed size, as read, with one property in them
  // for each of `properties` (name and type, in row order).
  void add_rows(std::shared_ptr<detail::PlyRows> rows, std::span<const std::pair<std::string, ScalarType>> properties);
  // The rows as read, or null (the writer's).
  const std::shared_ptr<detail::PlyRows>& rows() const { return rows_; }

 private:
  void check_new_name(const std::string& name) const;

  std::string name_;
  std::size_t count_ = 0;
  std::deque<PlyProperty> properties_;
  // The position of each property by name, so that adding and finding stay O(log n) in
  // an element of many properties.
  std::map<std::string, std::size_t, std::less<>> positions_;
  std::shared_ptr<detail::PlyRows> rows_;
};

class PlyFile final : public PointFile {
 public:
  // An empty file (no elements) to build: add a "vertex" element with x, y, z to make it
  // a point file, other elements for a mesh, then save().
  explicit PlyFile(PlyEncoding encoding = PlyEncoding::BinaryLittleEndian);

  // Reads a file: a binary one of fixed-size rows only straight into its rows, anything
  // else memory-mapped and parsed. Throws IoError if it cannot be read, InputError
  // "<path>: ..." if it is not a valid PLY point file (see the header comment).
  static PlyFile load(const std::filesystem::path& path);
  // Reads only the header (and, for binary rows of fixed size, checks that the data the
  // header describes is all there): what a frame sequence checks of every frame before it
  // writes anything. Throws what load() throws for a bad header or a short file.
  static void check_header(const std::filesystem::path& path);
  // Parses a whole file held in memory; `source_name` starts every error message.
  static PlyFile parse(std::span<const std::byte> bytes, std::string_view source_name);

  // The file's bytes: header then data in encoding(). Throws std::logic_error if a
  // property's number of values no longer matches its element.
  std::vector<std::byte> serialize() const;
  void write(std::ostream& out) const;

  PlyEncoding encoding() const { return encoding_; }
  void set_encoding(PlyEncoding encoding) { encoding_ = encoding; }
  // Where the file came from ("scan.ply"), or "(new ply)"; starts error messages.
  const std::string& source_name() const { return source_name_; }

  const std::vector<PlyComment>& comments() const { return comments_; }
  // Throws std::invalid_argument if `text` holds a line break.
  void add_comment(std::string text);
  void add_obj_info(std::string text);
  void clear_comments() { comments_.clear(); }

  const std::deque<PlyElement>& elements() const { return elements_; }
  const PlyElement* find_element(std::string_view name) const;
  PlyElement* find_element(std::string_view name);
  // Appends an element with `count` rows and no properties yet; references to elements
  // stay valid as more are added. Throws std::invalid_argument on a duplicate name.
  PlyElement& add_element(std::string name, std::size_t count);
  // Removes an element; false if there is none of that name.
  bool remove_element(std::string_view name);

  // PointFile: the points are the rows of "vertex" (0 if there is none yet).
  FileFormat format() const override { return FileFormat::Ply; }
  std::size_t point_count() const override;
  std::vector<AttributeInfo> attributes() const override;
  std::vector<double> read_scalar(std::string_view name) const override;
  void read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const override;
  void write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values) override;
  void write_scalar(std::string_view name, std::span<const double> values) override;
  // Three properties still in the vertex rows (x y z, nx ny nz) in one pass over the rows,
  // on every core; others axis by axis, as PointFile's.
  std::vector<double> read_vec3(const std::array<std::string, 3>& names) const override;
  void write_vec3(const std::array<std::string, 3>& names, std::span<const double> xyz) override;
  void read_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                       std::span<double> xyz) const override;
  void write_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                        std::span<const double> xyz) override;
  std::vector<std::string> add_float_attribute(const std::string& name, std::size_t components) override;
  void save(const std::filesystem::path& path) const override;
  // The rows of the face element's index list, as they are now (empty without one).
  Polygons polygons() const override;
  std::vector<std::string> face_attributes() const override;
  std::vector<double> read_face_scalar(std::string_view name) const override;
  std::string describe() const override;
  std::vector<std::string> extra_content() const override;
  std::unique_ptr<PointFile> clone() const override;

 private:
  // The header text for the current structure, in our canonical spelling.
  std::string canonical_header() const;
  // load() for a binary file whose elements are all rows of fixed size, read into their
  // rows without a mapping; nothing where it is another file, for parse() to read.
  static std::optional<PlyFile> read_rows(const std::filesystem::path& path);

  PlyEncoding encoding_;
  std::string source_name_ = "(new ply)";
  std::vector<PlyComment> comments_;
  std::deque<PlyElement> elements_;
  std::map<std::string, std::size_t, std::less<>> positions_;  // of each element by name
  // The header as read, and canonical_header() at that moment: while the structure still
  // gives the same canonical header, the original text is written back.
  std::string original_header_;
  std::string original_canonical_header_;
  // The ASCII data text as read (empty for binary or new files).
  std::string original_ascii_data_;
};

}  // namespace probedeform::io
