// VdbPointFile against files written and read by OpenVDB itself (tests/vdb/vdb_fixture):
// what load() shows, what save() keeps, how writing positions moves points, from_points,
// and the errors. Points are matched by their `id`: any move re-orders them.
#include "vdb/vdb_point_file.hpp"
#include "util/seeded_random.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <ostream>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "io/ply.hpp"
#include "io/test_support.hpp"
#include "util/error.hpp"
#include "vdb/vdb_fixture.hpp"

namespace probedeform::vdb {
namespace {

namespace fs = std::filesystem;
namespace fx = probedeform::testing;  // `testing` alone is GoogleTest's inside this namespace
using io::ScalarType;
using io::test_support::contains_all;
using io::test_support::message_of;
using Vec3 = std::array<double, 3>;

const std::vector<std::string> kPositionCodecs = {"null", "fxpt16", "fxpt8", "trnc"};
const std::array<std::string, 3> kPositionNames = {"x", "y", "z"};
const std::array<std::string, 3> kVelocityNames = {"vx", "vy", "vz"};
// x y z as read: the fixture's double computation of indexToWorld(offset + ijk), up to
// the order of floating-point operations.
constexpr double kPositionReadRelative = 1e-12;
constexpr std::size_t kMaxReported = 10;

// ---------------------------------------------------------------------------------------
// Helpers.

// A fresh scratch folder named after the running test.
fs::path test_folder() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "." + info->name();
  std::replace(name.begin(), name.end(), '/', '_');
  return io::test_support::scratch_folder(name);
}

struct LoadedZoo {
  fs::path folder;
  fx::Zoo zoo;
  std::unique_ptr<VdbPointFile> file;
};

LoadedZoo load_zoo(const fx::ZooOptions& options = {}) {
  LoadedZoo loaded;
  loaded.folder = test_folder();
  loaded.zoo = fx::write_codec_zoo(loaded.folder / "zoo.vdb", options);
  loaded.file = VdbPointFile::load(loaded.folder / "zoo.vdb");
  return loaded;
}

fx::VdbContent save_and_read(const io::PointFile& file, const fs::path& path) {
  file.save(path);
  return fx::read_vdb_points(path);
}

::testing::AssertionResult same_content(const fx::VdbContent& expected, const fx::VdbContent& actual,
                                        const fx::Allowance& allowance = {}) {
  const std::vector<std::string> lines = fx::differences(expected, actual, allowance);
  if (lines.empty()) return ::testing::AssertionSuccess();
  auto failure = ::testing::AssertionFailure();
  for (const std::string& line : lines) failure << "\n  " << line;
  return failure;
}

PositionCodec codec_named(const std::string& name) {
  const auto codec = parse_position_codec(name);
  if (!codec) throw std::invalid_argument("no position codec " + name);
  return *codec;
}

// Keeps the first few failed checks, so that one wrong attribute is one failure with
// examples, not thousands.
class Checks {
 public:
  void expect(bool ok, const std::string& what) {
    if (ok) return;
    if (failed_++ < kMaxReported) examples_ += "\n  " + what;
  }
  ::testing::AssertionResult result() const {
    if (failed_ == 0) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << failed_ << " failed checks, the first:" << examples_;
  }

 private:
  std::size_t failed_ = 0;
  std::string examples_;
};

std::vector<std::int64_t> ids_of(const io::PointFile& file) {
  const std::vector<double> ids = file.read_scalar("id");
  return std::vector<std::int64_t>(ids.begin(), ids.end());
}

// Every point of `content` by id, with its grid.
struct Located {
  const fx::GridContent* grid;
  const fx::PointContent* point;
};
std::map<std::int64_t, Located> locate(const fx::VdbContent& content) {
  std::map<std::int64_t, Located> where;
  for (const fx::GridContent& grid : content.grids) {
    for (const auto& [id, point] : grid.points) where[id] = {&grid, &point};
  }
  return where;
}

std::vector<fx::Number> float_numbers(const Vec3& v) {  // a vec3s as the fixture reads it
  return {static_cast<double>(static_cast<float>(v[0])), static_cast<double>(static_cast<float>(v[1])),
          static_cast<double>(static_cast<float>(v[2]))};
}

// ---------------------------------------------------------------------------------------
// The scalar names a content's attributes should appear under, by vdb_names.hpp (written
// out again here: the test states the contract, it does not reuse the code).

struct ExpectedScalar {
  enum class Kind { Position, Value, Group };
  std::string name;
  ScalarType type;
  Kind kind;
  std::string attribute;  // OpenVDB attribute, or group
  unsigned element = 0;   // index into PointContent::values[attribute] (or the axis)
};

struct ValueTypeFacts {
  std::string_view type;
  ScalarType element_type;  // what one element is shown as
  unsigned elements;
};
// int64 has no ScalarType: the implementation shows it as a double (exact up to 2^53).
constexpr std::array<ValueTypeFacts, 16> kValueTypes = {{
    {"bool", ScalarType::UInt8, 1},
    {"int8", ScalarType::Int8, 1},
    {"int16", ScalarType::Int16, 1},
    {"int32", ScalarType::Int32, 1},
    {"int64", ScalarType::Float64, 1},
    {"float", ScalarType::Float32, 1},
    {"double", ScalarType::Float64, 1},
    {"vec3s", ScalarType::Float32, 3},
    {"vec3d", ScalarType::Float64, 3},
    {"vec3i", ScalarType::Int32, 3},
    {"quats", ScalarType::Float32, 4},
    {"quatd", ScalarType::Float64, 4},
    {"mat3s", ScalarType::Float32, 9},
    {"mat3d", ScalarType::Float64, 9},
    {"mat4s", ScalarType::Float32, 16},
    {"mat4d", ScalarType::Float64, 16},
}};

std::array<std::string, 3> component_names(const std::string& vector) {
  if (vector == "P") return kPositionNames;
  if (vector == "v") return kVelocityNames;
  if (vector == "N") return {"nx", "ny", "nz"};
  return {vector + "_x", vector + "_y", vector + "_z"};
}

// The union over the point grids, in first-seen order, groups after the attributes of
// their grid; strings have none.
std::vector<ExpectedScalar> expected_scalars(const fx::VdbContent& content) {
  std::vector<ExpectedScalar> scalars;
  std::set<std::string> seen;
  auto add = [&](ExpectedScalar scalar) {
    if (seen.insert(scalar.name).second) scalars.push_back(std::move(scalar));
  };
  for (const fx::GridContent& grid : content.grids) {
    for (const std::string& name : grid.attribute_order) {
      const fx::AttributeLayout& layout = grid.attributes.at(name);
      if (layout.codec == "grp" || layout.codec == "str") continue;
      const auto facts = std::find_if(kValueTypes.begin(), kValueTypes.end(),
                                      [&](const ValueTypeFacts& f) { return f.type == layout.type; });
      if (facts == kValueTypes.end()) throw std::logic_error("no facts for type " + layout.type);
      const auto kind = name == "P" ? ExpectedScalar::Kind::Position : ExpectedScalar::Kind::Value;
      for (unsigned s = 0; s < layout.stride; ++s) {
        // A strided array's values are NAME_s; a 3-vector's elements NAME_x NAME_y NAME_z
        // (v and N: vx, nx, ...), a quaternion's NAME_x .. NAME_w, a matrix's NAME_00 ..
        // row by row; a strided multi-element value's NAME_s_x, NAME_s_00, ...
        const std::string base = layout.stride > 1 ? name + "_" + std::to_string(s) : name;
        for (unsigned e = 0; e < facts->elements; ++e) {
          const unsigned side = facts->elements == 16 ? 4 : 3;
          const std::string scalar = facts->elements == 3   ? component_names(base)[e]
                                     : facts->elements == 4 ? base + "_" + "xyzw"[e]
                                     : facts->elements > 4
                                         ? base + "_" + std::to_string(e / side) + std::to_string(e % side)
                                         : base;
          add({scalar, facts->element_type, kind, name, s * facts->elements + e});
        }
      }
    }
    for (const std::string& group : grid.groups) {
      add({"group:" + group, ScalarType::UInt8, ExpectedScalar::Kind::Group, group, 0});
    }
  }
  return scalars;
}

// What read_scalar should give for `scalar` at a point; 0 where its grid lacks it.
double expected_value(const ExpectedScalar& scalar, const Located& where) {
  switch (scalar.kind) {
    case ExpectedScalar::Kind::Position:
      return where.point->world[scalar.element];
    case ExpectedScalar::Kind::Group:
      return where.point->groups.count(scalar.attribute) ? 1.0 : 0.0;
    case ExpectedScalar::Kind::Value:
      break;
  }
  const auto found = where.point->values.find(scalar.attribute);
  return found == where.point->values.end() ? 0.0 : fx::as_double(found->second.at(scalar.element));
}

// ---------------------------------------------------------------------------------------
// Moves.

// A rotation about z by `angle` and a translation, then a jitter of up to `jitter` per
// axis that varies with the id, in world units.
struct Move {
  std::string name;
  double angle = 0.0;
  Vec3 translation{};
  double jitter = 0.0;

  Vec3 position(const Vec3& p, std::int64_t id) const {
    const double c = std::cos(angle), s = std::sin(angle);
    Vec3 out{c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]};
    for (int a = 0; a < 3; ++a) {
      out[a] += translation[a] + jitter * std::sin(1.7 * static_cast<double>(id) + 2.1 * a);
    }
    return out;
  }
  // Vectors turn with the points and gain a constant, so that every v changes.
  Vec3 vector(const Vec3& v) const {
    const double c = std::cos(angle), s = std::sin(angle);
    return {c * v[0] - s * v[1] + 0.5, s * v[0] + c * v[1] - 0.25, v[2] + 0.125};
  }
};

void PrintTo(const Move& move, std::ostream* out) { *out << move.name; }  // for test names

// Far: the far cluster (|x| ~ 40) travels ~20 world units, hundreds of voxels, into new
// leaves. Near: up to 0.3 voxel of "points", so most points stay in their leaf and many
// change voxel.
const Move kFarMove{"far", 0.5, {3.7, -2.2, 1.05}, 0.0};
const Move kNearMove{"near", 0.0, {0.0, 0.0, 0.0}, 0.03};

Vec3 vector_of(const fx::PointContent& point, const std::string& attribute) {
  const std::vector<fx::Number>& v = point.values.at(attribute);
  return {fx::as_double(v.at(0)), fx::as_double(v.at(1)), fx::as_double(v.at(2))};
}

// Writes v then positions, moved by `move` from the fixture's values (by id), and returns
// what the file should then hold: the same content with the new positions and v.
fx::VdbContent apply_move(io::PointFile& file, const fx::VdbContent& before, const Move& move) {
  const auto where = locate(before);
  const std::vector<std::int64_t> ids = ids_of(file);
  std::vector<double> positions(3 * ids.size()), velocities(3 * ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const Located& point = where.at(ids[i]);
    const Vec3 p = move.position(point.point->world, ids[i]);
    const Vec3 v = move.vector(vector_of(*point.point, "v"));
    std::copy(p.begin(), p.end(), positions.begin() + 3 * i);
    std::copy(v.begin(), v.end(), velocities.begin() + 3 * i);
  }
  file.write_vec3(kVelocityNames, velocities);  // vectors first: the positions re-order the points
  file.write_vec3(kPositionNames, positions);

  fx::VdbContent expected = before;
  for (fx::GridContent& grid : expected.grids) {
    for (auto& [id, point] : grid.points) {
      point.world = move.position(point.world, id);
      point.values["v"] = float_numbers(move.vector(vector_of(point, "v")));
    }
  }
  return expected;
}

// The file's positions (read in memory, in its current order) are within a quantum of
// `expected`'s, by id.
::testing::AssertionResult positions_match(const io::PointFile& file, const fx::VdbContent& expected) {
  const auto where = locate(expected);
  const std::vector<std::int64_t> ids = ids_of(file);
  const std::vector<double> xyz = file.read_vec3(kPositionNames);
  Checks checks;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const Located& point = where.at(ids[i]);
    const double quantum = fx::position_quantum(point.grid->attributes.at("P").codec);
    for (int a = 0; a < 3; ++a) {
      const double error = std::abs(xyz[3 * i + a] - point.point->world[a]);
      checks.expect(error <= (quantum + 0x1p-23) * point.grid->voxel_size[a],
                    "id " + std::to_string(ids[i]) + " axis " + std::to_string(a) + ": error " + std::to_string(error));
    }
  }
  return checks.result();
}

// ---------------------------------------------------------------------------------------
// The fixture itself: what it writes is what it reads, and what it meant to write.

class CodecZoo : public ::testing::TestWithParam<std::string> {};

TEST_P(CodecZoo, FixtureReadsBackWhatItWrote) {
  const fs::path path = test_folder() / "zoo.vdb";
  const fx::Zoo zoo = fx::write_codec_zoo(path, {.position_codec = GetParam()});
  const fx::VdbContent read = fx::read_vdb_points(path);
  EXPECT_TRUE(same_content(zoo.content, read));

  // Decoded positions are within one quantum of the positions they were made from: the
  // fixture's own decoding (offset + ijk through the transform) is right.
  Checks checks;
  for (const auto& grid : read.grids) {
    for (const auto& [id, point] : grid.points) {
      const double quantum = fx::position_quantum(grid.attributes.at("P").codec);
      for (int a = 0; a < 3; ++a) {
        const double error = std::abs(point.world[a] - zoo.requested.at(id)[a]);
        checks.expect(error <= (quantum + 0x1p-23) * grid.voxel_size[a] && point.in_own_voxel,
                      grid.name + " id " + std::to_string(id) + ": error " + std::to_string(error));
      }
    }
  }
  EXPECT_TRUE(checks.result());

  const fx::GridContent& points = read.grid("points");
  EXPECT_EQ(points.attributes.at("P").codec, GetParam());
  EXPECT_GT(points.leaf_count, 20u);
  EXPECT_EQ(points.points.size(), fx::ZooOptions{}.point_count);
  EXPECT_EQ(points.points.begin()->first, 0);  // ids 0..n-1
  EXPECT_EQ(points.points.rbegin()->first, static_cast<std::int64_t>(points.points.size()) - 1);
  EXPECT_NE(points.order.front(), 0);  // ... and not in storage order
  // Collapsed in every leaf; the others hold one value per point.
  EXPECT_EQ(points.attributes.at("density").uniform_leaves, points.leaf_count);
  EXPECT_EQ(points.attributes.at("mass").uniform_leaves, 0u) << "a leaf with a single point?";
  EXPECT_EQ(points.groups.size(), 9u);
  EXPECT_EQ(points.attributes.count("__group"), 1u);
  EXPECT_EQ(points.attributes.at("weights3").stride, 3u);
  EXPECT_EQ(points.attributes.at("name"), (fx::AttributeLayout{"uint32", "str", 1, false, false, 0}));
  EXPECT_EQ(points.defaults.count("pscale"), 1u);
  EXPECT_EQ(read.grid("density_volume").voxels.size(), fx::kVolumeVoxels);
  EXPECT_EQ(read.metadata.at("project"), "probedeform codec zoo");
}

INSTANTIATE_TEST_SUITE_P(EveryPositionCodec, CodecZoo, ::testing::ValuesIn(kPositionCodecs));

// ---------------------------------------------------------------------------------------
// load -> save keeps everything.

class SaveUnchanged : public ::testing::TestWithParam<std::string> {};

TEST_P(SaveUnchanged, KeepsEveryValueTypeCodecGroupStringAndGrid) {
  const LoadedZoo loaded = load_zoo({.position_codec = GetParam()});
  EXPECT_EQ(loaded.file->format(), io::FileFormat::Vdb);
  EXPECT_EQ(loaded.file->point_count(), fx::ZooOptions{}.point_count + fx::kMoreCount);
  // Bit for bit, uniform arrays still uniform, the same leaves, metadata, volume and
  // transforms (differences() compares all of it).
  const fx::VdbContent saved = save_and_read(*loaded.file, loaded.folder / "saved.vdb");
  EXPECT_TRUE(same_content(loaded.zoo.content, saved));
  // And our own output loads again.
  EXPECT_EQ(VdbPointFile::load(loaded.folder / "saved.vdb")->point_count(), loaded.file->point_count());
}

INSTANTIATE_TEST_SUITE_P(EveryPositionCodec, SaveUnchanged, ::testing::ValuesIn(kPositionCodecs));

// ---------------------------------------------------------------------------------------
// What load() shows.

TEST(VdbPointFileAttributes, NamesAndTypesFollowVdbNames) {
  const LoadedZoo loaded = load_zoo();
  const std::vector<io::AttributeInfo> attributes = loaded.file->attributes();
  ASSERT_GE(attributes.size(), 3u);
  EXPECT_EQ(attributes[0].name, "x");  // P first: positions lead
  EXPECT_EQ(attributes[1].name, "y");
  EXPECT_EQ(attributes[2].name, "z");

  std::map<std::string, ScalarType> actual;
  for (const io::AttributeInfo& info : attributes) {
    EXPECT_FALSE(info.is_list) << info.name;
    EXPECT_TRUE(actual.emplace(info.name, info.type).second) << "twice: " << info.name;
  }
  std::map<std::string, ScalarType> expected;
  for (const ExpectedScalar& scalar : expected_scalars(loaded.zoo.content)) expected[scalar.name] = scalar.type;
  EXPECT_EQ(actual, expected);
  // Spot checks of the spellings, by hand.
  for (const std::string name : {"vx", "nz", "Cd_y", "vd_z", "vi_x", "orient_w", "xform_33", "weights3_2",
                                 "group:alpha", "group:iota", "group:hot", "temperature", "big", "alive"}) {
    EXPECT_EQ(actual.count(name), 1u) << name;
  }
  EXPECT_EQ(actual.count("name"), 0u) << "strings have no scalar";
  EXPECT_EQ(loaded.file->unconvertible_attributes(), std::vector<std::string>{"points/name"});
}

TEST(VdbPointFileAttributes, ReadScalarGivesTheDecodedValuesInFileOrder) {
  const LoadedZoo loaded = load_zoo();
  const fx::VdbContent& content = loaded.zoo.content;
  const std::vector<std::int64_t> ids = ids_of(*loaded.file);

  // File order, then leaf order, then index order (openvdb::points::pointOffsets).
  std::vector<std::int64_t> file_order;
  for (const auto& grid : content.grids) file_order.insert(file_order.end(), grid.order.begin(), grid.order.end());
  EXPECT_EQ(ids, file_order);

  const auto where = locate(content);
  for (const ExpectedScalar& scalar : expected_scalars(content)) {
    const std::vector<double> values = loaded.file->read_scalar(scalar.name);
    ASSERT_EQ(values.size(), ids.size()) << scalar.name;
    Checks checks;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const double expected = expected_value(scalar, where.at(ids[i]));
      const bool ok = scalar.kind == ExpectedScalar::Kind::Position
                          ? std::abs(values[i] - expected) <= kPositionReadRelative * std::max(1.0, std::abs(expected))
                          : values[i] == expected;
      checks.expect(ok, scalar.name + " of id " + std::to_string(ids[i]) + ": expected " + std::to_string(expected) +
                            ", got " + std::to_string(values[i]));
    }
    EXPECT_TRUE(checks.result()) << scalar.name;
  }

  // read_vec3 interleaves the same values.
  for (const auto& names : {kPositionNames, kVelocityNames, std::array<std::string, 3>{"Cd_x", "Cd_y", "Cd_z"}}) {
    const std::vector<double> xyz = loaded.file->read_vec3(names);
    ASSERT_EQ(xyz.size(), 3 * ids.size());
    for (int a = 0; a < 3; ++a) {
      const std::vector<double> column = loaded.file->read_scalar(names[a]);
      std::vector<double> from_vec3(ids.size());
      for (std::size_t i = 0; i < ids.size(); ++i) from_vec3[i] = xyz[3 * i + a];
      EXPECT_EQ(from_vec3, column) << names[a];
    }
  }
}

TEST(VdbPointFileAttributes, AbsentAttributesAndWrongSizesAreRefused) {
  const LoadedZoo loaded = load_zoo({.second_grid = false, .volume = false});
  EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)loaded.file->read_scalar("nope"); }), {"'nope'"}));
  EXPECT_TRUE(contains_all(message_of<InputError>([&] {
                             loaded.file->write_scalar("nope", std::vector<double>(loaded.file->point_count()));
                           }),
                           {"'nope'"}));
  EXPECT_THROW(loaded.file->write_scalar("mass", std::vector<double>(3)), std::invalid_argument);
  EXPECT_THROW(loaded.file->write_vec3(kPositionNames, std::vector<double>(3)), std::invalid_argument);
}

TEST(VdbPointFileAttributes, GridsSummariseEveryGrid) {
  const LoadedZoo loaded = load_zoo();
  const std::vector<GridSummary> grids = loaded.file->grids();
  std::vector<std::string> names, expected_names;
  for (const GridSummary& summary : grids) names.push_back(summary.name);
  for (const fx::GridContent& grid : loaded.zoo.content.grids) expected_names.push_back(grid.name);
  EXPECT_EQ(names, expected_names) << "in file order";
  // The rest by name, so that an order problem is one failure.
  for (const fx::GridContent& grid : loaded.zoo.content.grids) {
    SCOPED_TRACE(grid.name);
    const auto found =
        std::find_if(grids.begin(), grids.end(), [&](const GridSummary& g) { return g.name == grid.name; });
    ASSERT_NE(found, grids.end());
    const GridSummary& summary = *found;
    EXPECT_EQ(summary.type, grid.type);
    EXPECT_EQ(summary.is_points, grid.is_points);
    EXPECT_EQ(summary.leaf_count, grid.leaf_count);
    EXPECT_EQ(summary.active_voxels, grid.active_voxels);
    EXPECT_EQ(summary.voxel_size, grid.voxel_size[0]);
    EXPECT_FALSE(summary.empty);
    if (grid.is_points) {
      EXPECT_EQ(summary.point_count, grid.points.size());
      std::vector<std::string> groups = summary.groups;
      std::sort(groups.begin(), groups.end());
      EXPECT_EQ(groups, grid.groups);
      // Every attribute but the group arrays (shown as groups), in descriptor order;
      // strings as type "string".
      std::vector<AttributeSummary> expected;
      for (const std::string& name : grid.attribute_order) {
        const fx::AttributeLayout& layout = grid.attributes.at(name);
        if (layout.codec == "grp") continue;
        expected.push_back({name, layout.codec == "str" ? "string" : layout.type, layout.codec, layout.stride,
                            layout.uniform_leaves == grid.leaf_count});
      }
      ASSERT_EQ(summary.attributes.size(), expected.size());
      for (std::size_t a = 0; a < expected.size(); ++a) {
        const AttributeSummary& got = summary.attributes[a];
        EXPECT_EQ(
            std::tie(got.name, got.type, got.codec, got.stride, got.uniform),
            std::tie(expected[a].name, expected[a].type, expected[a].codec, expected[a].stride, expected[a].uniform));
      }
      // The points' exact bounding box.
      for (int a = 0; a < 3; ++a) {
        double low = std::numeric_limits<double>::max(), high = std::numeric_limits<double>::lowest();
        for (const auto& entry : grid.points) {
          low = std::min(low, entry.second.world[a]);
          high = std::max(high, entry.second.world[a]);
        }
        EXPECT_NEAR(summary.min[a], low, kPositionReadRelative * std::abs(low)) << a;
        EXPECT_NEAR(summary.max[a], high, kPositionReadRelative * std::abs(high)) << a;
      }
    } else {
      // The active voxels' centres lie inside, and the box is at most a voxel larger than
      // theirs (whether it is of centres or of the voxels' extent is the reader's choice).
      const double voxel = grid.voxel_size[0];
      for (int a = 0; a < 3; ++a) {
        double low = std::numeric_limits<double>::max(), high = std::numeric_limits<double>::lowest();
        for (const auto& entry : grid.voxels) {
          // Row-vector convention: world = ijk * M, translation in the last row.
          double centre = grid.index_to_world[12 + a];
          for (int r = 0; r < 3; ++r) centre += entry.first[r] * grid.index_to_world[4 * r + a];
          low = std::min(low, centre);
          high = std::max(high, centre);
        }
        EXPECT_LE(summary.min[a], low) << a;
        EXPECT_GE(summary.max[a], high) << a;
        EXPECT_GE(summary.min[a], low - voxel) << a;
        EXPECT_LE(summary.max[a], high + voxel) << a;
      }
    }
  }
}

TEST(VdbPointFileAttributes, DescribesTheFileAndItsOtherGrids) {
  const LoadedZoo loaded = load_zoo();
  EXPECT_FALSE(loaded.file->describe().empty());
  const std::vector<std::string> extra = loaded.file->extra_content();
  EXPECT_TRUE(std::any_of(extra.begin(), extra.end(), [](const std::string& line) {
    return line.find("density_volume") != std::string::npos;
  })) << "the volume grid is kept content that is not points";
}

TEST(VdbPointFileAttributes, PositionCodecNamesAreOpenVdbs) {
  for (const std::string& name : kPositionCodecs) {
    ASSERT_TRUE(parse_position_codec(name)) << name;
    EXPECT_EQ(position_codec_name(*parse_position_codec(name)), name);
  }
  EXPECT_FALSE(parse_position_codec("fxpt32"));
  EXPECT_FALSE(parse_position_codec("FXPT16"));
  EXPECT_FALSE(parse_position_codec(""));
}

// ---------------------------------------------------------------------------------------
// Writing.

class Deform : public ::testing::TestWithParam<std::tuple<std::string, Move>> {};

TEST_P(Deform, MovedPointsKeepEveryOtherValue) {
  const auto& [codec, move] = GetParam();
  const LoadedZoo loaded = load_zoo({.position_codec = codec});
  const fx::VdbContent expected = apply_move(*loaded.file, loaded.zoo.content, move);
  EXPECT_EQ(loaded.file->point_count(), fx::ZooOptions{}.point_count + fx::kMoreCount);
  // In memory (the new order), then on disk.
  EXPECT_TRUE(positions_match(*loaded.file, expected));
  const fx::VdbContent saved = save_and_read(*loaded.file, loaded.folder / "moved.vdb");
  // Each point within one quantum of its new position and in the voxel that holds it, v
  // the new value (as a float), everything else bit for bit its own.
  EXPECT_TRUE(same_content(expected, saved, {.position_quanta = 1.0, .rebucketed = true}));
  // movePoints expands uniform arrays; compactAttributes makes them uniform again.
  const fx::GridContent& points = saved.grid("points");
  EXPECT_EQ(points.attributes.at("density").uniform_leaves, points.leaf_count) << "uniform density was expanded";
  if (move.name == "far") {
    EXPECT_NE(points.leaf_count, loaded.zoo.content.grid("points").leaf_count) << "no new leaves";
  }
}

INSTANTIATE_TEST_SUITE_P(EveryPositionCodec, Deform,
                         ::testing::Combine(::testing::ValuesIn(kPositionCodecs),
                                            ::testing::Values(kFarMove, kNearMove)),
                         [](const auto& test) { return std::get<0>(test.param) + "_" + std::get<1>(test.param).name; });

TEST(VdbPointFileWrite, VectorsAloneDoNotMovePoints) {
  const LoadedZoo loaded = load_zoo();
  std::vector<double> v = loaded.file->read_vec3(kVelocityNames);
  for (double& value : v) value = -value;  // negation is exact in float
  loaded.file->write_vec3(kVelocityNames, v);
  fx::VdbContent expected = loaded.zoo.content;
  for (fx::GridContent& grid : expected.grids) {
    for (auto& [id, point] : grid.points) {
      for (fx::Number& n : point.values.at("v")) n = -fx::as_double(n);
    }
  }
  // Positions, voxels and leaves exactly as they were.
  EXPECT_TRUE(same_content(expected, save_and_read(*loaded.file, loaded.folder / "v.vdb")));
}

TEST(VdbPointFileWrite, WriteScalarConvertsIntoTheAttributesTypeAndOnlyWhereItExists) {
  const LoadedZoo loaded = load_zoo();
  const std::vector<std::int64_t> ids = ids_of(*loaded.file);
  const auto where = locate(loaded.zoo.content);
  // int8: rounded to nearest, clamped to its range (io::point_file.hpp).
  const std::array<std::pair<double, std::int64_t>, 5> kInt8Cases = {
      {{300.0, 127}, {-300.0, -128}, {2.6, 3}, {-3.4, -3}, {17.0, 17}}};
  std::vector<double> mass(ids.size()), i8(ids.size()), alpha(ids.size());
  fx::VdbContent expected = loaded.zoo.content;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    mass[i] = 1.0 + 1.0 / static_cast<double>(i + 3);  // needs all of a double's digits
    i8[i] = kInt8Cases[i % kInt8Cases.size()].first;
    const std::string& grid = where.at(ids[i]).grid->name;
    fx::PointContent& point = expected.grid(grid).points.at(ids[i]);
    // "more" has none of the three: its values are ignored, nothing is added to it.
    if (grid == "more") {
      alpha[i] = 1.0;
      continue;
    }
    alpha[i] = point.groups.count("alpha") ? 0.0 : 1.0;  // membership flipped
    if (alpha[i] == 1.0) {
      point.groups.insert("alpha");
    } else {
      point.groups.erase("alpha");
    }
    point.values["mass"] = {mass[i]};
    point.values["i8"] = {kInt8Cases[i % kInt8Cases.size()].second};
  }
  loaded.file->write_scalar("mass", mass);
  loaded.file->write_scalar("i8", i8);
  loaded.file->write_scalar("group:alpha", alpha);
  EXPECT_TRUE(same_content(expected, save_and_read(*loaded.file, loaded.folder / "written.vdb")));
}

class SetPositionCodec : public ::testing::TestWithParam<std::string> {};

TEST_P(SetPositionCodec, ReencodesPInEveryPointGridAndKeepsTheRest) {
  const std::string target = GetParam();
  const std::string source = target == "fxpt16" ? "null" : "fxpt16";
  const LoadedZoo loaded = load_zoo({.position_codec = source});
  loaded.file->set_position_codec(codec_named(target));
  fx::VdbContent expected = loaded.zoo.content;
  for (fx::GridContent& grid : expected.grids) {
    if (grid.is_points) grid.attributes.at("P").codec = target;
  }
  EXPECT_TRUE(
      same_content(expected, save_and_read(*loaded.file, loaded.folder / "recoded.vdb"), {.position_quanta = 1.0}));

  // The next write of positions keeps the new codec.
  const fx::VdbContent moved = apply_move(*loaded.file, expected, kNearMove);
  for (const GridSummary& grid : loaded.file->grids()) {
    if (!grid.is_points) continue;
    const auto p = std::find_if(grid.attributes.begin(), grid.attributes.end(),
                                [](const AttributeSummary& a) { return a.name == "P"; });
    ASSERT_NE(p, grid.attributes.end()) << grid.name;
    EXPECT_EQ(p->codec, target) << grid.name;
  }
  EXPECT_TRUE(positions_match(*loaded.file, moved));
}

INSTANTIATE_TEST_SUITE_P(EveryPositionCodec, SetPositionCodec, ::testing::ValuesIn(kPositionCodecs));

// Batches: [begin, begin + count) of the whole-file calls, across the boundary between the
// two point grids too.
TEST(VdbPointFileRanges, AgreeWithTheWholeFileCalls) {
  const LoadedZoo loaded = load_zoo();
  io::PointFile& file = *loaded.file;
  // Where the file's second point grid starts (by the grids' ids, whatever their order).
  const std::vector<std::int64_t> ids = ids_of(file);
  const auto where = locate(loaded.zoo.content);
  std::size_t boundary = 0;
  while (where.at(ids[boundary]).grid == where.at(ids[0]).grid) ++boundary;
  struct Range {
    std::size_t begin, count;
  };
  const std::vector<Range> ranges = {{0, 1000}, {boundary - 100, 200}, {file.point_count() - 50, 50}};
  for (const Range& r : ranges) {
    SCOPED_TRACE(std::to_string(r.begin) + " + " + std::to_string(r.count));
    for (const std::string name : {"x", "mass", "temperature", "group:hot", "orient_w"}) {
      const std::vector<double> whole = file.read_scalar(name);
      std::vector<double> part(r.count);
      file.read_scalar_range(name, r.begin, part);
      EXPECT_TRUE(std::equal(part.begin(), part.end(), whole.begin() + r.begin)) << name;
    }
    for (const auto& names : {kPositionNames, kVelocityNames}) {
      const std::vector<double> whole = file.read_vec3(names);
      std::vector<double> part(3 * r.count);
      file.read_vec3_range(names, r.begin, part);
      EXPECT_TRUE(std::equal(part.begin(), part.end(), whole.begin() + 3 * r.begin)) << names[0];
    }
  }
  std::vector<double> past_the_end(2);
  EXPECT_THROW(file.read_scalar_range("mass", file.point_count() - 1, past_the_end), std::out_of_range);

  // Writing a range across the grids changes that range only, and only where the
  // attribute exists ("more" has no mass).
  const Range r = ranges[1];
  const std::vector<double> mass = file.read_scalar("mass");
  std::vector<double> v = file.read_vec3(kVelocityNames);
  file.write_scalar_range("mass", r.begin, std::vector<double>(r.count, 0.5));
  file.write_vec3_range(kVelocityNames, r.begin, std::vector<double>(3 * r.count, -0.5));
  std::vector<double> expected_mass = mass;
  for (std::size_t i = r.begin; i < r.begin + r.count; ++i) {
    if (where.at(ids[i]).grid->name != "more") expected_mass[i] = 0.5;  // 0 stays 0 in "more"
  }
  std::fill(v.begin() + 3 * r.begin, v.begin() + 3 * (r.begin + r.count), -0.5);
  EXPECT_EQ(file.read_scalar("mass"), expected_mass);
  EXPECT_EQ(file.read_vec3(kVelocityNames), v);
  EXPECT_THROW(file.write_scalar_range("mass", file.point_count() - 1, past_the_end), std::out_of_range);
}

TEST(VdbPointFileCopy, CloneAndCopyAreDeep) {
  const LoadedZoo loaded = load_zoo();
  const std::vector<double> positions = loaded.file->read_vec3(kPositionNames);
  std::unique_ptr<io::PointFile> clone = loaded.file->clone();
  ASSERT_NE(dynamic_cast<VdbPointFile*>(clone.get()), nullptr);
  VdbPointFile copy(*loaded.file);
  for (io::PointFile* changed : {clone.get(), static_cast<io::PointFile*>(&copy)}) {
    std::vector<double> shifted = positions;
    for (double& value : shifted) value += 1.0;  // ten voxels: new leaves
    changed->write_vec3(kPositionNames, shifted);
    changed->write_scalar("mass", std::vector<double>(changed->point_count(), 2.0));
    EXPECT_NE(changed->read_vec3(kPositionNames), positions);
  }
  EXPECT_EQ(loaded.file->read_vec3(kPositionNames), positions);
  EXPECT_TRUE(same_content(loaded.zoo.content, save_and_read(*loaded.file, loaded.folder / "original.vdb")));
}

// ---------------------------------------------------------------------------------------
// from_points.

// A scan as a PLY file: positions, v, N, Cd, and scalars of several types.
struct Scan {
  io::PlyFile ply;
  std::vector<float> xyz, v, n, cd;
  std::vector<std::int32_t> ids;
  std::vector<std::uint8_t> mask, left;
  std::vector<std::uint16_t> count;
  std::vector<double> weight;
};

constexpr std::size_t kScanPoints = 600;

template <class T>
void add_column(io::PlyElement& vertex, const std::string& name, const std::vector<T>& values) {
  vertex.add_property(name, io::Column(values));
}

void add_vector(io::PlyElement& vertex, const std::array<std::string, 3>& names, const std::vector<float>& xyz) {
  for (int a = 0; a < 3; ++a) {
    std::vector<float> column(xyz.size() / 3);
    for (std::size_t i = 0; i < column.size(); ++i) column[i] = xyz[3 * i + a];
    add_column(vertex, names[a], column);
  }
}

Scan make_scan() {
  Scan scan;
  SeededRandom random(2024);
  auto uniform = [&](double lo, double hi) {
    return static_cast<float>(std::uniform_real_distribution<>(lo, hi)(random));
  };
  const std::size_t n = kScanPoints;
  for (std::size_t i = 0; i < n; ++i) {
    const std::array<float, 3> centre = {10.0f, -3.0f, 0.5f};
    for (int a = 0; a < 3; ++a) {
      scan.xyz.push_back(centre[a] + uniform(-2, 2));
      scan.v.push_back(uniform(-1, 1));
      scan.cd.push_back(uniform(0, 1));
    }
    const float nz = uniform(-1, 1), phi = uniform(0, 6.28);
    const float r = std::sqrt(1 - nz * nz);
    scan.n.insert(scan.n.end(), {r * std::cos(phi), r * std::sin(phi), nz});
    scan.mask.push_back(static_cast<std::uint8_t>(random() % 256));
    scan.left.push_back(scan.xyz[3 * i] < 10.0f ? 1 : 0);
    scan.count.push_back(static_cast<std::uint16_t>(random() % 65536));
    scan.weight.push_back(std::uniform_real_distribution<>(0, 1)(random));
    scan.ids.push_back(static_cast<std::int32_t>(i));
  }
  std::shuffle(scan.ids.begin(), scan.ids.end(), random);
  io::PlyElement& vertex = scan.ply.add_element("vertex", n);
  add_vector(vertex, kPositionNames, scan.xyz);
  add_vector(vertex, kVelocityNames, scan.v);
  add_vector(vertex, {"nx", "ny", "nz"}, scan.n);
  add_vector(vertex, {"Cd_x", "Cd_y", "Cd_z"}, scan.cd);
  add_column(vertex, "id", scan.ids);
  add_column(vertex, "mask", scan.mask);
  add_column(vertex, "count", scan.count);
  add_column(vertex, "weight", scan.weight);
  add_column(vertex, "group:left", scan.left);
  return scan;
}

TEST(VdbFromPoints, BuildsOnePointGridWithTypesGroupsAndTheGivenVoxelSize) {
  const Scan scan = make_scan();
  constexpr double kVoxel = 0.05;
  const auto file = VdbPointFile::from_points(scan.ply, "scan.ply", kVoxel, PositionCodec::Fixed16);
  ASSERT_EQ(file->point_count(), kScanPoints);
  // The PLY's names come back (a scan converted to VDB and back keeps its properties);
  // unsigned types widen to the next signed one.
  std::map<std::string, ScalarType> names;
  for (const io::AttributeInfo& info : file->attributes()) names[info.name] = info.type;
  const std::map<std::string, ScalarType> expected_names = {
      {"x", ScalarType::Float32},      {"y", ScalarType::Float32},       {"z", ScalarType::Float32},
      {"vx", ScalarType::Float32},     {"vy", ScalarType::Float32},      {"vz", ScalarType::Float32},
      {"nx", ScalarType::Float32},     {"ny", ScalarType::Float32},      {"nz", ScalarType::Float32},
      {"Cd_x", ScalarType::Float32},   {"Cd_y", ScalarType::Float32},    {"Cd_z", ScalarType::Float32},
      {"id", ScalarType::Int32},       {"mask", ScalarType::Int16},      {"count", ScalarType::Int32},
      {"weight", ScalarType::Float64}, {"group:left", ScalarType::UInt8}};
  EXPECT_EQ(names, expected_names);

  const fx::VdbContent content = save_and_read(*file, test_folder() / "scan.vdb");
  ASSERT_EQ(content.grids.size(), 1u);
  const fx::GridContent& grid = content.grids[0];
  EXPECT_EQ(grid.name, "points");
  EXPECT_TRUE(grid.is_points);
  EXPECT_EQ(grid.voxel_size, (Vec3{kVoxel, kVoxel, kVoxel}));
  auto layout = [&](const std::string& name) {
    const auto found = grid.attributes.find(name);
    return found == grid.attributes.end() ? std::string("missing") : found->second.type + "/" + found->second.codec;
  };
  EXPECT_EQ(layout("P"), "vec3s/fxpt16");
  EXPECT_EQ(layout("v"), "vec3s/null");
  EXPECT_EQ(layout("N"), "vec3s/null");
  EXPECT_EQ(layout("Cd"), "vec3s/null");
  EXPECT_EQ(layout("id"), "int32/null");
  EXPECT_EQ(layout("mask"), "int16/null");
  EXPECT_EQ(layout("count"), "int32/null");
  EXPECT_EQ(layout("weight"), "double/null");
  EXPECT_EQ(grid.groups, std::vector<std::string>{"left"});
  EXPECT_EQ(grid.attributes.size(), 9u) << "P v N Cd id mask count weight and one group array";

  const double tolerance = (fx::position_quantum("fxpt16") + 0x1p-23) * kVoxel;
  Checks checks;
  for (std::size_t i = 0; i < kScanPoints; ++i) {
    const std::string what = "row " + std::to_string(i);
    const auto found = grid.points.find(scan.ids[i]);
    checks.expect(found != grid.points.end(), what + ": id missing");
    if (found == grid.points.end()) continue;
    const fx::PointContent& point = found->second;
    for (int a = 0; a < 3; ++a)
      checks.expect(std::abs(point.world[a] - scan.xyz[3 * i + a]) <= tolerance, what + " position");
    checks.expect(point.in_own_voxel, what + " outside its voxel");
    const auto vec = [&](const std::vector<float>& xyz) {
      return float_numbers({xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]});
    };
    checks.expect(point.values.at("v") == vec(scan.v), what + " v");
    checks.expect(point.values.at("N") == vec(scan.n), what + " N");
    checks.expect(point.values.at("Cd") == vec(scan.cd), what + " Cd");
    checks.expect(point.values.at("mask") == std::vector<fx::Number>{std::int64_t{scan.mask[i]}}, what + " mask");
    checks.expect(point.values.at("count") == std::vector<fx::Number>{std::int64_t{scan.count[i]}}, what + " count");
    checks.expect(point.values.at("weight") == std::vector<fx::Number>{scan.weight[i]}, what + " weight");
    checks.expect(point.groups.count("left") == scan.left[i], what + " group left");
  }
  EXPECT_TRUE(checks.result());
}

TEST(VdbFromPoints, ChoosesTheVoxelSizeLikeOpenVdbAndTheCodecAsked) {
  const Scan scan = make_scan();
  const std::vector<double> xyz(scan.xyz.begin(), scan.xyz.end());
  constexpr unsigned kPointsPerVoxel = 8;
  for (const std::string& codec : kPositionCodecs) {
    const auto file = VdbPointFile::from_points(scan.ply, "scan.ply", std::nullopt, codec_named(codec));
    const fx::VdbContent content = save_and_read(*file, test_folder() / (codec + ".vdb"));
    const fx::GridContent& grid = content.grids.at(0);
    EXPECT_NEAR(grid.voxel_size[0], fx::computed_voxel_size(xyz, kPointsPerVoxel), 1e-6) << codec;
    EXPECT_EQ(grid.attributes.at("P").codec, codec);
  }
}

TEST(VdbFromPoints, RefusesListsAndBadVoxelSizes) {
  Scan scan = make_scan();
  for (const double voxel : {0.0, -0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_TRUE(contains_all(message_of<InputError>([&] {
                               (void)VdbPointFile::from_points(scan.ply, "scan.ply", voxel, PositionCodec::Fixed16);
                             }),
                             {"scan.ply"}))
        << voxel;
  }
  scan.ply.find_element("vertex")->add_list_property("neighbours", ScalarType::UInt8, 2,
                                                     io::Column(std::vector<std::int32_t>(2 * kScanPoints, 1)));
  EXPECT_TRUE(contains_all(message_of<InputError>([&] {
                             (void)VdbPointFile::from_points(scan.ply, "scan.ply", 0.1, PositionCodec::Fixed16);
                           }),
                           {"scan.ply", "neighbours"}));
}

// ---------------------------------------------------------------------------------------
// Errors.

// A point grid without leaves has no descriptor, yet zero points still have positions:
// it reads, deforms (to nothing), saves and reads back.
TEST(VdbPointFileEmpty, AGridWithoutPointsHasPositionsAndSurvivesAMove) {
  io::PlyFile empty;
  auto& vertex = empty.add_element("vertex", 0);
  for (const char* axis : {"x", "y", "z"}) vertex.add_property(axis, io::Column(io::ScalarType::Float32, 0));
  const auto file = VdbPointFile::from_points(empty, "empty.ply", 0.5, PositionCodec::Fixed16);
  EXPECT_EQ(file->point_count(), 0u);
  EXPECT_TRUE(file->has_attribute("x"));
  EXPECT_TRUE(file->read_vec3({"x", "y", "z"}).empty());
  file->write_positions({});
  const fs::path path = test_folder() / "empty.vdb";
  file->save(path);
  const auto back = VdbPointFile::load(path);
  EXPECT_EQ(back->point_count(), 0u);
  ASSERT_EQ(back->grids().size(), 1u);
  EXPECT_TRUE(back->grids()[0].is_points);
}

TEST(VdbPointFileErrors, NotAVdbFileIsAnInputErrorNamingThePath) {
  const fs::path folder = test_folder();
  const fs::path text = folder / "notes.vdb", empty = folder / "empty.vdb", truncated = folder / "truncated.vdb";
  io::test_support::write_file(text, io::test_support::to_bytes("this is not a vdb file\n"));
  io::test_support::write_file(empty, {});
  // A real file cut in half: the header and the first grid's metadata are there.
  fx::write_codec_zoo(folder / "zoo.vdb");
  std::vector<std::byte> bytes = io::test_support::read_file(folder / "zoo.vdb");
  bytes.resize(bytes.size() / 2);
  io::test_support::write_file(truncated, bytes);
  for (const fs::path& path : {text, empty, truncated}) {
    EXPECT_TRUE(contains_all(message_of<InputError>([&] {
                               const auto file = VdbPointFile::load(path);
                               (void)file->read_scalar("mass");  // a delayed load fails here, if not before
                             }),
                             {path.string() + ": "}));
  }
}

TEST(VdbPointFileErrors, MissingFileIsAnIoError) {
  const fs::path missing = test_folder() / "missing.vdb";
  EXPECT_TRUE(contains_all(message_of<IoError>([&] { (void)VdbPointFile::load(missing); }),
                           {missing.string() + ": cannot open"}));
}

// OpenVDB throws while it creates the arrays, after the descriptor has been read but
// before we can see it, so the message names the grid and the type, not the attribute.
TEST(VdbPointFileErrors, UnregisteredAttributeTypeNamesTheGridAndType) {
  const fs::path folder = test_folder();
  const fx::UnregisteredAttribute made = fx::write_unregistered_attribute_file(folder / "studio.vdb");
  const std::string message = message_of<InputError>([&] { (void)VdbPointFile::load(folder / "studio.vdb"); });
  EXPECT_TRUE(contains_all(
      message, {(folder / "studio.vdb").string() + ": ", "grid '" + made.grid + "'", made.type + "_" + made.codec}));
  // OpenVDB is still usable afterwards.
  fx::write_codec_zoo(folder / "zoo.vdb");
  EXPECT_EQ(VdbPointFile::load(folder / "zoo.vdb")->point_count(), fx::ZooOptions{}.point_count + fx::kMoreCount);
}

// ---------------------------------------------------------------------------------------
// OpenVDB's own tool reads what we write.

TEST(VdbPointFileTools, VdbPrintReadsOurFiles) {
  const fs::path vdb_print = "/usr/bin/vdb_print";
  if (!fs::exists(vdb_print)) GTEST_SKIP() << vdb_print << " is missing (package libopenvdb-tools)";
  const LoadedZoo loaded = load_zoo();
  apply_move(*loaded.file, loaded.zoo.content, kFarMove);
  loaded.file->save(loaded.folder / "moved.vdb");
  VdbPointFile::from_points(make_scan().ply, "scan.ply", std::nullopt, PositionCodec::Fixed8)
      ->save(loaded.folder / "scan.vdb");
  for (const std::string name : {"moved.vdb", "scan.vdb"}) {
    const fs::path log = loaded.folder / (name + ".txt");
    const std::string command =
        vdb_print.string() + " -l '" + (loaded.folder / name).string() + "' >'" + log.string() + "' 2>&1";
    const int status = std::system(command.c_str());
    const std::vector<std::byte> output = io::test_support::read_file(log);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << name << ":\n" << io::test_support::to_text(output);
    EXPECT_NE(io::test_support::to_text(output).find("points"), std::string::npos) << name;
  }
}

}  // namespace
}  // namespace probedeform::vdb
