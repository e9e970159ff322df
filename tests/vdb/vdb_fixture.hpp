#pragma once
// OpenVDB point caches for the tests, written and read with OpenVDB directly, so that the
// tests of src/vdb (and of the CLI on .vdb files) do not check our code against itself.
// The interface is plain C++: only vdb_fixture.cpp compiles OpenVDB's headers (about a
// minute per translation unit).
//
// What a file holds is read into a VdbContent: per grid its transform, metadata and
// descriptor (every attribute's (type, codec) pair, stride and in how many leaves it is
// uniform), and per point, keyed by its `id`, the decoded value of every attribute, its
// groups and strings. Two contents are compared with `differences`, which says what
// differs in words.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <ostream>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace probedeform::testing {

// One number of a decoded attribute value, exactly: integer and bool values as int64,
// floating values as the double they widen to (exact for float and half).
using Number = std::variant<std::int64_t, double>;
double as_double(const Number& number);

// One point of a point grid.
struct PointContent {
  // World position in double: transform.indexToWorld(decoded P + voxel ijk).
  std::array<double, 3> world{};
  std::array<std::int32_t, 3> voxel{};  // index coordinates of the voxel that holds it
  std::array<double, 3> offset{};       // the decoded P: voxel-space offset from its centre
  // The decoded offset lies in the voxel, |offset| <= 0.5 per axis (plus a float ulp).
  bool in_own_voxel = false;
  // Every attribute but P, the group arrays and the strings, by OpenVDB name: stride x
  // elements numbers (vectors x y z, quaternions in storage order x y z w, matrices row by
  // row), for each stride index in turn.
  std::map<std::string, std::vector<Number>> values;
  std::map<std::string, std::string> strings;  // string attributes (stride 1)
  std::set<std::string> groups;                // the groups it is a member of

  bool operator==(const PointContent&) const = default;
};

// One attribute array of a point grid's descriptor.
struct AttributeLayout {
  std::string type;     // OpenVDB value type name: "vec3s", "float", "uint8", ...
  std::string codec;    // "null", "fxpt16", "uvec", "trnc", "grp", "str", ...
  unsigned stride = 1;  // 0 for variable-length arrays
  bool hidden = false;
  bool transient = false;
  std::size_t uniform_leaves = 0;  // leaves in which the array holds one value for all points

  bool operator==(const AttributeLayout&) const = default;
};
std::ostream& operator<<(std::ostream& out, const AttributeLayout& layout);

struct GridContent {
  std::string name;
  std::string type;  // "Tree_ptdataidx32_5_4_3", "Tree_float_5_4_3", ...
  bool is_points = false;
  // The transform's affine map, row by row (OpenVDB's row-vector convention: translation in
  // the last row).
  std::array<double, 16> index_to_world{};
  std::array<double, 3> voxel_size{};
  // Grid metadata as text, without the file_* entries that io::File writes itself (they
  // describe the write, not the grid).
  std::map<std::string, std::string> metadata;
  std::uint64_t leaf_count = 0;
  std::uint64_t active_voxels = 0;

  // Point grids only.
  std::map<std::string, AttributeLayout> attributes;  // P and the group arrays included
  std::vector<std::string> attribute_order;           // descriptor order
  std::map<std::string, std::string> defaults;        // attribute -> default value, as text
  std::vector<std::string> groups;                    // sorted
  // By the point's `id` (int32 or int64 attribute), or by its position in `order` for a
  // grid without one.
  std::map<std::int64_t, PointContent> points;
  std::vector<std::int64_t> order;  // the keys in leaf order, then index order in a leaf

  // Float volumes only: the active voxels' values by index coordinates.
  double background = 0.0;
  std::map<std::array<std::int32_t, 3>, double> voxels;

  bool operator==(const GridContent&) const = default;
};

struct VdbContent {
  std::map<std::string, std::string> metadata;  // file metadata as text
  std::vector<GridContent> grids;               // in file order

  // The grid named `name`; throws std::out_of_range if there is none.
  const GridContent& grid(std::string_view name) const;
  GridContent& grid(std::string_view name);

  bool operator==(const VdbContent&) const = default;
};

// Reads every grid of a .vdb file with OpenVDB.
VdbContent read_vdb_points(const std::filesystem::path& path);

// The largest error, in voxels per axis, of storing an offset in [-0.5, 0.5] in P with
// `codec` ("null", "fxpt16", "fxpt8", "trnc"): fixed point truncates to a multiple of
// 1/max, a half keeps 11 significant bits, a float 24. Throws std::invalid_argument for any
// other name.
double position_quantum(std::string_view codec);

// What may differ between an expected and an actual file.
struct Allowance {
  // Each world coordinate may differ by this many quanta of the actual grid's P codec, in
  // its voxel size, plus the float rounding of the offset; 0: positions and voxels exact.
  double position_quanta = 0.0;
  // The points were moved into new voxels: leaves, active voxels, point order and
  // uniformity may differ.
  bool rebucketed = false;
};

// Every difference between `expected` and `actual`, one line each, the first
// kMaxDifferences of them (then a count): file metadata, grids (names, types, transforms,
// metadata, volume voxels), descriptors (types, codecs, strides, flags, defaults, groups)
// and, point by point by id, positions (within the allowance), every attribute value bit
// for bit, strings and groups; and points that lie outside their voxel. Empty if none.
inline constexpr std::size_t kMaxDifferences = 20;
std::vector<std::string> differences(const VdbContent& expected, const VdbContent& actual,
                                     const Allowance& allowance = {});

// The codec zoo: a point grid "points" with an attribute of every kind OpenVDB registers,
// beside (optionally) a second point grid "more" and a float volume "density_volume".
//
// "points": `point_count` seeded-random points in two clusters (one around the origin, one
// far from it), spread over dozens of leaves, P in `position_codec`, and
//   v vec3s null, N vec3s uvec (unit vectors), Cd vec3s ufxpt16, pscale float trnc (with a
//   descriptor default value), density float null uniform in every leaf (collapsed), mass
//   double, i8 int8, i16 int16, id int32 (0..n-1, in random order), big int64 (beyond
//   2^53), alive bool, vd vec3d, vi vec3i, orient quats (unit), xform mat4s, weights3 float
//   with stride 3, name string (a few distinct values, "" among them), and the 9 groups of
//   kZooGroups (two group arrays); grid metadata "creator" (string) and "fps" (float).
// "more": kMoreCount points, P null, voxel kMoreVoxelSize, ids from kMoreFirstId: id, v,
//   temperature (float, which "points" lacks) and group "hot".
// "density_volume": a FloatGrid with kVolumeVoxels active voxels.
// File metadata: "project" (string) and "frame" (int32).
struct ZooOptions {
  std::string position_codec = "fxpt16";  // null, fxpt16, fxpt8, trnc
  std::size_t point_count = 3000;
  double voxel_size = 0.1;
  std::uint64_t seed = 7;
  bool second_grid = true;
  bool volume = true;
};

inline constexpr std::array<std::string_view, 9> kZooGroups = {"alpha", "beta", "gamma", "delta", "epsilon",
                                                               "zeta",  "eta",  "theta", "iota"};
inline constexpr std::size_t kMoreCount = 400;
inline constexpr double kMoreVoxelSize = 0.25;
inline constexpr std::int64_t kMoreFirstId = 1'000'000;
inline constexpr std::size_t kVolumeVoxels = 5;

struct Zoo {
  VdbContent content;  // what the file holds, decoded: what a reader must see
  // The world position each point was made from (by id), before P's encoding.
  std::map<std::int64_t, std::array<double, 3>> requested;
};
Zoo write_codec_zoo(const std::filesystem::path& path, const ZooOptions& options = {});

// A small point file with one attribute whose type OpenVDB does not know when it is read:
// the fixture registers TypedAttributeArray<float, a codec of its own> to write it, then
// unregisters it.
struct UnregisteredAttribute {
  std::string grid;       // "studio_points"
  std::string attribute;  // "wetness"
  std::string type;       // "float"
  std::string codec;      // "studio_log"
};
UnregisteredAttribute write_unregistered_attribute_file(const std::filesystem::path& path);

// The voxel size openvdb::points::computeVoxelSize picks for world positions `xyz` (3N,
// interleaved) at `points_per_voxel`.
double computed_voxel_size(std::span<const double> xyz, unsigned points_per_voxel);

}  // namespace probedeform::testing
