#pragma once
// A point file as the deformer and the CLI see it, whatever its format (.ply, .xyz, .obj, .off, .vdb): N points, each
// with named attributes kept in their own on-disk type. The deformer reads positions, vectors and normals out as
// doubles and writes them back; everything else is carried bit for bit.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/polygons.hpp"
#include "io/scalar_type.hpp"
#include "util/huge_page_allocator.hpp"

namespace probedeform::io {

enum class FileFormat { Ply, Xyz, Vdb, Obj, Off };

// One per-point attribute. Scalars are one property ("id", "red", "mask"); lists are
// per-point variable-length (PLY list properties on the vertex element).
struct AttributeInfo {
  std::string name;
  ScalarType type = ScalarType::Float32;
  bool is_list = false;
};

class PointFile {
 public:
  virtual ~PointFile() = default;

  virtual FileFormat format() const = 0;
  virtual std::size_t point_count() const = 0;
  // The per-point attributes, in file order (positions x, y, z included).
  virtual std::vector<AttributeInfo> attributes() const = 0;
  bool has_attribute(std::string_view name) const;

  // One scalar attribute as doubles (count = point_count()). Throws InputError naming
  // the attribute if it is absent or a list.
  virtual std::vector<double> read_scalar(std::string_view name) const = 0;
  // Writes doubles back into the attribute's own type: floats round to nearest, integer
  // types round to nearest and clamp to their range. Throws InputError naming the
  // attribute if it is absent or a list, std::invalid_argument if values.size() is not
  // point_count().
  virtual void write_scalar(std::string_view name, std::span<const double> values) = 0;

  // Three scalar attributes (e.g. "x", "y", "z") interleaved: 3N doubles. write_vec3
  // takes 3N doubles (std::invalid_argument otherwise) and changes nothing if a name is
  // missing. By default three read_scalar / write_scalar calls; a format that stores
  // 3-vectors (VDB) reads and writes them in one pass.
  virtual std::vector<double> read_vec3(const std::array<std::string, 3>& names) const;
  virtual void write_vec3(const std::array<std::string, 3>& names, std::span<const double> xyz);

  // Writes the positions x y z (3N doubles), giving up the buffer: a format that moves its
  // points into new storage (VDB) frees it as soon as they are stored, which lowers the
  // peak memory of a huge frame. By default write_vec3.
  virtual void write_positions(HugePageVector<double>&& xyz);

  // The same for points [begin, begin + count) only, where count is out.size() (scalars)
  // or out.size() / 3 (3-vectors): what the deformer reads and writes batch by batch, so
  // that a frame's doubles are never all held at once. The range must lie in the file
  // (std::out_of_range). By default through the whole-file calls above (a whole read per
  // batch); every format of ours stores columns or leaves and overrides them.
  virtual void read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const;
  virtual void write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values);
  virtual void read_vec3_range(const std::array<std::string, 3>& names, std::size_t begin, std::span<double> xyz) const;
  virtual void write_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                                std::span<const double> xyz);

  // Adds attribute `name` of `components` floats a point, every value 0, for the deformer
  // to fill (--velocity-from-motion's v where there is none, --write-jacobian), and returns
  // its scalar names: 3 a vector (PLY vx vy vz for v, NAME_x NAME_y NAME_z otherwise; VDB
  // vec3s), 9 a 3x3 matrix row by row (NAME_00 .. NAME_22; VDB mat3s). Throws InputError
  // (for the caller to prefix with the path) where the format cannot hold it (XYZ, OBJ,
  // OFF) or the name is taken.
  virtual std::vector<std::string> add_float_attribute(const std::string& name, std::size_t components);

  // Writes the file in its own format (the format it was read in, or `format()`), to
  // `path`, atomically. Binary PLY that was read and not changed is written back byte for
  // byte.
  virtual void save(const std::filesystem::path& path) const = 0;

  // Meshes. The file's faces (PLY "face" element, OBJ f, OFF), empty for a point cloud.
  // Faces are carried unchanged into the output whatever happens to the points.
  virtual Polygons polygons() const { return {}; }
  // Per-face scalar attributes (PLY face properties other than the index list), in file
  // order, and one of them as doubles (one per face). read_face_scalar throws InputError
  // naming the attribute if the file has no such face attribute.
  virtual std::vector<std::string> face_attributes() const { return {}; }
  virtual std::vector<double> read_face_scalar(std::string_view name) const;

  // Normals kept apart from the points and shared by index (OBJ's vn lines): 3K doubles,
  // and for each the point it is first used with by a face (kNoHost if none uses it), at
  // which the deformer evaluates J. Empty for every other format. write_indexed_normals
  // takes 3K doubles (std::invalid_argument otherwise).
  static constexpr std::uint32_t kNoHost = UINT32_MAX;
  struct IndexedNormals {
    std::vector<double> xyz;
    std::vector<std::uint32_t> host;
  };
  virtual IndexedNormals indexed_normals() const { return {}; }
  virtual void write_indexed_normals(std::span<const double> xyz);

  // A short human description for `info`: format and encoding, e.g. "ply binary_little_endian".
  virtual std::string describe() const = 0;
  // Non-point content kept for the output, for `info`: PLY comments, other elements with
  // their counts. Empty for formats without it.
  virtual std::vector<std::string> extra_content() const = 0;

  // An independent copy (same concrete type), e.g. to deform one frame while keeping the
  // rest pose.
  virtual std::unique_ptr<PointFile> clone() const = 0;
};

// Reads .ply, .xyz, .obj or .off by extension (case-insensitive). Throws InputError
// "<path>: <what is wrong>" (bad header, truncated data, count mismatch, unknown type,
// unknown extension), UnsupportedError for .vdb (read by src/vdb, which this folder
// precedes; pipeline/point_files.hpp opens every format), IoError "<path>: cannot open:
// <reason>".
std::unique_ptr<PointFile> load_point_file(const std::filesystem::path& path);

// file.read_vec3(names) and file.write_vec3(names, xyz).
std::vector<double> read_vec3(const PointFile& file, const std::array<std::string, 3>& names);
void write_vec3(PointFile& file, const std::array<std::string, 3>& names, std::span<const double> xyz);

}  // namespace probedeform::io
