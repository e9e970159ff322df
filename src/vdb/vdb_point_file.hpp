#pragma once
// An OpenVDB file (.vdb) as a point file: the points of all its PointDataGrids, in file
// order, then leaf order, then index order within a leaf (the order of
// openvdb::points::pointOffsets). Every other grid (volumes) and the file's metadata are
// kept and written back untouched. Attributes are exposed by the spellings of
// vdb/vdb_names.hpp; a grid without an attribute that another grid has reads as 0 there and
// is not written.
//
// Writing the positions (x y z, through write_vec3 or write_scalar) moves the points into
// their new voxels (vdb/rebucket.hpp), carrying every attribute, group and string along:
// after it the point order is the new leaf order. Write vectors and normals first, then
// the positions.
//
// OpenVDB's headers stay in the .cpp files: they cost about a minute per translation unit.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/point_file.hpp"

namespace probedeform::vdb {

// The storage of the positions P (always a float 3-vector) in a point grid.
enum class PositionCodec { Null, Fixed16, Fixed8, Truncate };

// "null", "fxpt16", "fxpt8", "trnc": the codec names of OpenVDB's files.
std::optional<PositionCodec> parse_position_codec(std::string_view name);
std::string_view position_codec_name(PositionCodec codec);

// What `info` prints about one attribute array and one grid.
struct AttributeSummary {
  std::string name;
  std::string type;      // OpenVDB's value type name: "vec3s", "float", "int32", "string", ...
  std::string codec;     // "null", "fxpt16", "uvec", "trnc", "str", ...
  unsigned stride = 1;   // 0 for variable-length arrays
  bool uniform = false;  // one value for every point (in every leaf)
};

struct GridSummary {
  std::string name;
  std::string type;  // "Tree_ptdataidx32_5_4_3", "Tree_float_5_4_3", ...
  bool is_points = false;
  std::uint64_t point_count = 0;
  std::uint64_t leaf_count = 0;
  std::uint64_t active_voxels = 0;
  double voxel_size = 0.0;                   // of a uniform-scale transform; the x voxel size otherwise
  std::vector<AttributeSummary> attributes;  // points only
  std::vector<std::string> groups;           // points only
  // World-space bounds: of the points for point grids, of the active voxels for volumes.
  std::array<double, 3> min{}, max{};
  bool empty = true;
};

class VdbPointFile final : public io::PointFile {
 public:
  // Reads every grid and decompresses its arrays. Throws IoError "<path>: cannot open:
  // ..." and InputError "<path>: ..." for a file that is not VDB or is truncated, and for
  // attribute types this OpenVDB does not know (naming the grid and the type: OpenVDB
  // fails before the attribute's name can be seen).
  static std::unique_ptr<VdbPointFile> load(const std::filesystem::path& path);
  // Reads only the header and the grid descriptors, and checks that the grids they
  // describe are all in the file: what a frame sequence checks of every frame before it
  // writes anything. Throws what load() throws for a missing, foreign or short file.
  static void check_header(const std::filesystem::path& path);
  // The same, leaving the arrays compressed until decompress() or their first use: for a
  // caller with other work to overlap (the deformer compiles its device pipeline).
  static std::unique_ptr<VdbPointFile> load_compressed(const std::filesystem::path& path);
  // Decompresses every array, leaves in parallel; once all are read OpenVDB lets go of the
  // file's mapping, whose pages would otherwise count in our memory for the whole run.
  void decompress();

  // Builds a one-grid file ("points") from any point file: x y z become P (in `codec`), the
  // spellings of vdb_names.hpp become 3-vectors and groups, every other scalar keeps its
  // type (unsigned integers widen to the next signed type, which OpenVDB has). The voxel
  // size is `voxel_size`, or chosen by openvdb::points::computeVoxelSize for 8 points per
  // voxel. Throws InputError naming `source_name` for list attributes and a non-positive
  // or non-finite voxel size.
  static std::unique_ptr<VdbPointFile> from_points(const io::PointFile& source, std::string_view source_name,
                                                   std::optional<double> voxel_size, PositionCodec codec);

  VdbPointFile(const VdbPointFile& other);  // deep copy of every grid
  ~VdbPointFile() override;

  io::FileFormat format() const override;
  std::size_t point_count() const override;
  std::vector<io::AttributeInfo> attributes() const override;
  std::vector<double> read_scalar(std::string_view name) const override;
  void write_scalar(std::string_view name, std::span<const double> values) override;
  std::vector<double> read_vec3(const std::array<std::string, 3>& names) const override;
  void write_vec3(const std::array<std::string, 3>& names, std::span<const double> xyz) override;
  // Frees `xyz` once the last point grid has its new positions, before its other
  // attributes are copied into the new leaves.
  void write_positions(HugePageVector<double>&& xyz) override;
  void read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const override;
  void write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values) override;
  void read_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                       std::span<double> xyz) const override;
  // Positions are written whole (they move the points); a range of them rewrites them all.
  void write_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                        std::span<const double> xyz) override;
  void save(const std::filesystem::path& path) const override;
  std::vector<std::string> add_float_attribute(const std::string& name, std::size_t components) override;
  std::string describe() const override;
  std::vector<std::string> extra_content() const override;
  std::unique_ptr<io::PointFile> clone() const override;

  // Every grid, points and volumes, in file order.
  std::vector<GridSummary> grids() const;
  // Re-encodes P in every point grid (the next write_vec3 of positions keeps it).
  void set_position_codec(PositionCodec codec);
  // Names of the attributes that no other format can hold (strings, variable-length
  // arrays), "grid/attribute", for `convert` to refuse.
  std::vector<std::string> unconvertible_attributes() const;

 private:
  struct Content;
  explicit VdbPointFile(std::unique_ptr<Content> content);
  // Moves every point to its deformed world position (3 doubles per point, in this file's
  // order), re-bucketing each point grid. With `release` the positions are handed over:
  // their memory is reused (overwritten) on the way, and `release` is called once they are
  // no longer needed.
  void move_points(std::span<const double> xyz, const std::function<void()>& release = {});
  std::unique_ptr<Content> content_;
};

}  // namespace probedeform::vdb
