// `probedeform convert` (src/cli/convert_command.cpp), run as a user would: scans into VDB
// caches and back, what each format keeps, and the errors of the contract.
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "io/ply.hpp"
#include "io/xyz.hpp"
#include "vdb/vdb_fixture.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::expect_only;
using testing::read_file;
using testing::run;
using testing::scratch;
namespace fs = std::filesystem;
using io::Column;
using io::ScalarType;

// 64 points on a 4x4x4 lattice (0.37 apart, off any voxel centre) with a property of each
// PLY type, normals, a velocity and a group. Row 0 holds each integer type's extreme,
// which a narrower or unsigned-to-signed detour would change.
constexpr std::size_t kLatticePoints = 64;

io::PlyFile every_type_ply() {
  std::vector<float> x, y, z, nx, ny, nz, vx, vy, vz, mask;
  std::vector<std::int8_t> c;
  std::vector<std::uint8_t> uc, chosen;
  std::vector<std::int16_t> s;
  std::vector<std::uint16_t> us;
  std::vector<std::int32_t> i32;
  std::vector<std::uint32_t> u32;
  std::vector<double> d;
  for (std::size_t p = 0; p < kLatticePoints; ++p) {
    x.push_back(0.37f * static_cast<float>(p % 4) - 0.1f);
    y.push_back(0.37f * static_cast<float>(p / 4 % 4) + 5.0f);
    z.push_back(0.37f * static_cast<float>(p / 16) - 2.0f);
    nx.push_back(0.6f);
    ny.push_back(p % 2 ? 0.8f : -0.8f);
    nz.push_back(0.0f);
    vx.push_back(static_cast<float>(p) * 0.25f);
    vy.push_back(-1.5f);
    vz.push_back(1e-3f * static_cast<float>(p));
    mask.push_back(static_cast<float>(p) / 63.0f);
    c.push_back(p == 0 ? std::numeric_limits<std::int8_t>::min() : static_cast<std::int8_t>(p));
    uc.push_back(p == 0 ? 255 : static_cast<std::uint8_t>(3 * p));
    chosen.push_back(p % 3 == 0 ? 1 : 0);
    s.push_back(p == 0 ? std::numeric_limits<std::int16_t>::min()
                       : static_cast<std::int16_t>(-100 * static_cast<int>(p)));
    us.push_back(p == 0 ? 65535 : static_cast<std::uint16_t>(1000 * p));
    i32.push_back(p == 0 ? std::numeric_limits<std::int32_t>::max() : static_cast<std::int32_t>(p * p));
    u32.push_back(p == 0 ? 4294967295u : static_cast<std::uint32_t>(3000000000u + p));
    d.push_back(0.1 * static_cast<double>(p) + 1e-12);
  }
  io::PlyFile ply;
  io::PlyElement& vertex = ply.add_element("vertex", kLatticePoints);
  vertex.add_property("x", Column(x));
  vertex.add_property("y", Column(y));
  vertex.add_property("z", Column(z));
  vertex.add_property("nx", Column(nx));
  vertex.add_property("ny", Column(ny));
  vertex.add_property("nz", Column(nz));
  vertex.add_property("vx", Column(vx));
  vertex.add_property("vy", Column(vy));
  vertex.add_property("vz", Column(vz));
  vertex.add_property("mask", Column(mask));
  vertex.add_property("c", Column(c));
  vertex.add_property("uc", Column(uc));
  vertex.add_property("s", Column(s));
  vertex.add_property("us", Column(us));
  vertex.add_property("i", Column(i32));
  vertex.add_property("ui", Column(u32));
  vertex.add_property("d", Column(d));
  vertex.add_property("group:chosen", Column(chosen));
  return ply;
}

std::vector<double> positions(const io::PointFile& file) { return file.read_vec3({"x", "y", "z"}); }

// For each point of `to`, the index of the nearest point of `from`: VDB stores points in
// leaf order, so a round trip returns them permuted. The inputs' points lie far apart
// compared with any codec's error, so the nearest point is the same point.
std::vector<std::size_t> nearest_rows(const std::vector<double>& from, const std::vector<double>& to) {
  std::vector<std::size_t> rows;
  for (std::size_t b = 0; b < to.size(); b += 3) {
    std::size_t best = 0;
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < from.size(); a += 3) {
      double distance = 0.0;
      for (std::size_t axis = 0; axis < 3; ++axis) distance += std::pow(from[a + axis] - to[b + axis], 2);
      if (distance < best_distance) best_distance = distance, best = a / 3;
    }
    rows.push_back(best);
  }
  return rows;
}

// `rows` (from nearest_rows) is a permutation: every input point came back once.
void expect_permutation(std::vector<std::size_t> rows, std::size_t count) {
  ASSERT_EQ(rows.size(), count);
  std::sort(rows.begin(), rows.end());
  EXPECT_TRUE(std::adjacent_find(rows.begin(), rows.end()) == rows.end()) << "two points matched one input point";
}

// Every position of `back` within `tolerance(x)` of its input point, per axis.
template <class Tolerance>
void expect_positions_near(const std::vector<double>& in, const std::vector<double>& back,
                           const std::vector<std::size_t>& rows, Tolerance tolerance) {
  for (std::size_t k = 0; k < rows.size(); ++k) {
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const double expected = in[3 * rows[k] + axis];
      EXPECT_NEAR(back[3 * k + axis], expected, tolerance(expected)) << "point " << rows[k] << " axis " << axis;
    }
  }
}

vdb::GridSummary only_point_grid(const std::vector<vdb::GridSummary>& grids) {
  EXPECT_EQ(grids.size(), 1u);
  EXPECT_TRUE(grids.at(0).is_points);
  return grids.at(0);
}

std::string codec_of_p(const vdb::GridSummary& grid) {
  for (const auto& attribute : grid.attributes) {
    if (attribute.name == "P") return attribute.codec;
  }
  return "(no P)";
}

// A run that must succeed, with its stderr as the failure message.
::testing::AssertionResult succeeds(const testing::RunResult& r) {
  if (r.status == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "exit " << r.status << ": " << r.err;
}

std::string convert(const fs::path& in, const fs::path& out, const std::string& options = "") {
  return "convert " + in.string() + " " + out.string() + (options.empty() ? "" : " " + options);
}

// Scan to cache and back: every property keeps its values exactly (in the type VDB has
// for it), and positions move by at most one fxpt16 step.
TEST(Convert, PlyToVdbToPlyKeepsEveryValue) {
  const fs::path dir = scratch("convert_ply_vdb_ply");
  const io::PlyFile in = every_type_ply();
  in.save(dir / "in.ply");
  const auto to_vdb = run(convert(dir / "in.ply", dir / "mid.vdb"), dir);
  ASSERT_EQ(to_vdb.status, 0) << to_vdb.err;
  EXPECT_EQ(to_vdb.err, "probedeform: converted 64 points: " + (dir / "in.ply").string() + " -> " +
                            (dir / "mid.vdb").string() + "\n");
  const auto to_ply = run(convert(dir / "mid.vdb", dir / "back.ply"), dir);
  ASSERT_EQ(to_ply.status, 0) << to_ply.err;

  const auto cache = vdb::VdbPointFile::load(dir / "mid.vdb");
  const vdb::GridSummary grid = only_point_grid(cache->grids());
  EXPECT_EQ(codec_of_p(grid), "fxpt16");                       // the default
  EXPECT_EQ(grid.groups, std::vector<std::string>{"chosen"});  // group:chosen became a group

  // OpenVDB has no unsigned integers: each widens to the next signed type, and int64 (the
  // home of uint32) is shown as a double; groups are 0/1 uint8 (vdb_point_file.hpp,
  // vdb_value_types.hpp). Each type still holds every value of the input's.
  const std::map<std::string, ScalarType> expected_types = {
      {"x", ScalarType::Float32},    {"y", ScalarType::Float32},  {"z", ScalarType::Float32},
      {"nx", ScalarType::Float32},   {"ny", ScalarType::Float32}, {"nz", ScalarType::Float32},
      {"vx", ScalarType::Float32},   {"vy", ScalarType::Float32}, {"vz", ScalarType::Float32},
      {"mask", ScalarType::Float32}, {"c", ScalarType::Int8},     {"uc", ScalarType::Int16},
      {"s", ScalarType::Int16},      {"us", ScalarType::Int32},   {"i", ScalarType::Int32},
      {"ui", ScalarType::Float64},   {"d", ScalarType::Float64},  {"group:chosen", ScalarType::UInt8}};
  const io::PlyFile back = io::PlyFile::load(dir / "back.ply");
  std::map<std::string, ScalarType> back_types;
  for (const auto& attribute : back.attributes()) back_types[attribute.name] = attribute.type;
  EXPECT_EQ(back_types, expected_types);

  const std::vector<std::size_t> rows = nearest_rows(positions(in), positions(back));
  expect_permutation(rows, kLatticePoints);
  for (const auto& attribute : in.attributes()) {
    if (attribute.name == "x" || attribute.name == "y" || attribute.name == "z") continue;
    const std::vector<double> original = in.read_scalar(attribute.name), returned = back.read_scalar(attribute.name);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      EXPECT_EQ(returned[k], original[rows[k]]) << attribute.name << " of point " << rows[k];
    }
  }
  // fxpt16 stores a position as one of 65536 steps across its voxel; the PLY's float
  // adds its own rounding.
  const double step = grid.voxel_size / 65535.0;
  expect_positions_near(positions(in), positions(back), rows,
                        [&](double x) { return step + FLT_EPSILON * std::abs(x); });
}

// A Houdini-style cache's multi-component attributes: a quaternion (orient_x .. orient_w),
// 3x3 and 4x4 matrices (NAME_00 ..), splat-style arrays (scale_0 ..) and an array spelled
// with brackets (legal in PLY, refused by OpenVDB as a name). Each becomes one OpenVDB
// attribute of its kind, and comes back to PLY with every value, in the VDB spelling.
TEST(Convert, QuaternionsMatricesAndArraysRoundTripPlyVdbPly) {
  const fs::path dir = scratch("convert_compounds");
  constexpr std::size_t n = 8;
  io::PlyFile in;
  std::vector<float> x, y, z;
  for (std::size_t p = 0; p < n; ++p) {
    x.push_back(0.5f * static_cast<float>(p));
    y.push_back(1.0f);
    z.push_back(-0.25f * static_cast<float>(p));
  }
  auto& vertex = in.add_element("vertex", n);
  vertex.add_property("x", Column(x));
  vertex.add_property("y", Column(y));
  vertex.add_property("z", Column(z));
  const auto values = [&](double scale) {
    std::vector<float> column;
    for (std::size_t p = 0; p < n; ++p) column.push_back(static_cast<float>(scale * (static_cast<double>(p) + 1.5)));
    return column;
  };
  std::vector<std::string> expected_names;
  double scale = 0.125;
  const auto add_floats = [&](const std::string& name) {
    vertex.add_property(name, Column(values(scale += 0.25)));
    expected_names.push_back(name);
  };
  for (const char* c : {"x", "y", "z", "w"}) add_floats(std::string("orient_") + c);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) add_floats("transform_" + std::to_string(r) + std::to_string(c));
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::vector<double> column;
      for (std::size_t p = 0; p < n; ++p) column.push_back(1.0 / static_cast<double>(3 + p + 4 * r + c));
      vertex.add_property("world_" + std::to_string(r) + std::to_string(c), Column(column));
      expected_names.push_back("world_" + std::to_string(r) + std::to_string(c));
    }
  }
  for (int k = 0; k < 3; ++k) add_floats("scale_" + std::to_string(k));
  for (int k = 0; k < 4; ++k) {
    std::vector<std::uint8_t> column;
    for (std::size_t p = 0; p < n; ++p) column.push_back(static_cast<std::uint8_t>(10 * k + p));
    vertex.add_property("legacy[" + std::to_string(k) + "]", Column(column));
  }
  in.save(dir / "in.ply");
  const auto to_vdb = run(convert(dir / "in.ply", dir / "mid.vdb") + " --position-codec null", dir);
  ASSERT_EQ(to_vdb.status, 0) << to_vdb.err;
  const auto cache = vdb::VdbPointFile::load(dir / "mid.vdb");
  std::map<std::string, std::string> kinds;
  for (const auto& a : only_point_grid(cache->grids()).attributes) {
    kinds[a.name] = a.type + (a.stride > 1 ? "[" + std::to_string(a.stride) + "]" : "");
  }
  const std::map<std::string, std::string> expected_kinds = {{"P", "vec3s"},         {"orient", "quats"},
                                                             {"transform", "mat3s"}, {"world", "mat4d"},
                                                             {"scale", "float[3]"},  {"legacy", "int16[4]"}};
  EXPECT_EQ(kinds, expected_kinds);

  const auto to_ply = run(convert(dir / "mid.vdb", dir / "back.ply"), dir);
  ASSERT_EQ(to_ply.status, 0) << to_ply.err;
  const io::PlyFile back = io::PlyFile::load(dir / "back.ply");
  const std::vector<std::size_t> rows = nearest_rows(positions(in), positions(back));
  expect_permutation(rows, n);
  for (int k = 0; k < 4; ++k) expected_names.push_back("legacy_" + std::to_string(k));
  for (const std::string& name : expected_names) {
    ASSERT_TRUE(back.has_attribute(name)) << name;
    const std::size_t bracket = name.find('_');
    const bool legacy = name.rfind("legacy_", 0) == 0;
    const std::vector<double> original = in.read_scalar(legacy ? "legacy[" + name.substr(bracket + 1) + "]" : name);
    const std::vector<double> returned = back.read_scalar(name);
    for (std::size_t k = 0; k < rows.size(); ++k) EXPECT_EQ(returned[k], original[rows[k]]) << name;
  }
}

TEST(Convert, NullCodecKeepsPositionsToFloatPrecision) {
  const fs::path dir = scratch("convert_null_codec");
  every_type_ply().save(dir / "in.ply");
  ASSERT_TRUE(succeeds(run(convert(dir / "in.ply", dir / "mid.vdb", "--position-codec null"), dir)));
  ASSERT_TRUE(succeeds(run(convert(dir / "mid.vdb", dir / "back.ply"), dir)));
  const vdb::GridSummary grid = only_point_grid(vdb::VdbPointFile::load(dir / "mid.vdb")->grids());
  EXPECT_EQ(codec_of_p(grid), "null");
  const auto in = io::PlyFile::load(dir / "in.ply"), back = io::PlyFile::load(dir / "back.ply");
  const std::vector<std::size_t> rows = nearest_rows(positions(in), positions(back));
  expect_permutation(rows, kLatticePoints);
  // A float offset within the voxel plus the voxel's position, then a float in the PLY:
  // a few float roundings of numbers no larger than |x| + one voxel.
  expect_positions_near(positions(in), positions(back), rows,
                        [&](double x) { return 4 * FLT_EPSILON * (std::abs(x) + grid.voxel_size); });
}

TEST(Convert, XyzToVdbToXyz) {
  const fs::path dir = scratch("convert_xyz");
  ASSERT_TRUE(succeeds(run(convert(asset("sphere.xyz"), dir / "mid.vdb"), dir)));
  const auto r = run(convert(dir / "mid.vdb", dir / "back.xyz"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("converted 2000 points"), std::string::npos) << r.err;
  const io::XyzFile in = io::XyzFile::load(asset("sphere.xyz")), back = io::XyzFile::load(dir / "back.xyz");
  ASSERT_TRUE(back.has_normals());
  const std::vector<std::size_t> rows = nearest_rows(positions(in), positions(back));
  expect_permutation(rows, 2000);
  // XYZ's doubles: the normals keep their type (vec3d) and come back exactly; P is
  // always float in OpenVDB.
  const std::vector<double> in_normals = in.read_vec3({"nx", "ny", "nz"}),
                            back_normals = back.read_vec3({"nx", "ny", "nz"});
  for (std::size_t k = 0; k < rows.size(); ++k) {
    for (std::size_t axis = 0; axis < 3; ++axis) {
      EXPECT_EQ(back_normals[3 * k + axis], in_normals[3 * rows[k] + axis]) << "point " << rows[k];
    }
  }
  const double step = only_point_grid(vdb::VdbPointFile::load(dir / "mid.vdb")->grids()).voxel_size / 65535.0;
  expect_positions_near(positions(in), positions(back), rows,
                        [&](double x) { return step + 2 * FLT_EPSILON * std::abs(x); });
}

TEST(Convert, VoxelSizeAndCodecAreHonoured) {
  const fs::path dir = scratch("convert_voxel_size");
  every_type_ply().save(dir / "in.ply");
  ASSERT_TRUE(succeeds(run(convert(dir / "in.ply", dir / "a.vdb", "--voxel-size 0.25 --position-codec fxpt8"), dir)));
  const vdb::GridSummary a = only_point_grid(vdb::VdbPointFile::load(dir / "a.vdb")->grids());
  EXPECT_EQ(a.voxel_size, 0.25);
  EXPECT_EQ(a.point_count, kLatticePoints);
  EXPECT_EQ(codec_of_p(a), "fxpt8");

  // .vdb to .vdb: a copy keeps the voxels and the codec; --position-codec re-encodes P;
  // --voxel-size rebuilds the grid and still keeps the codec.
  ASSERT_TRUE(succeeds(run(convert(dir / "a.vdb", dir / "copy.vdb"), dir)));
  const vdb::GridSummary copy = only_point_grid(vdb::VdbPointFile::load(dir / "copy.vdb")->grids());
  EXPECT_EQ(copy.voxel_size, 0.25);
  EXPECT_EQ(codec_of_p(copy), "fxpt8");
  ASSERT_TRUE(succeeds(run(convert(dir / "a.vdb", dir / "null.vdb", "--position-codec null"), dir)));
  const vdb::GridSummary null = only_point_grid(vdb::VdbPointFile::load(dir / "null.vdb")->grids());
  EXPECT_EQ(null.voxel_size, 0.25);
  EXPECT_EQ(codec_of_p(null), "null");
  ASSERT_TRUE(succeeds(run(convert(dir / "a.vdb", dir / "coarse.vdb", "--voxel-size=0.5"), dir)));
  const vdb::GridSummary coarse = only_point_grid(vdb::VdbPointFile::load(dir / "coarse.vdb")->grids());
  EXPECT_EQ(coarse.voxel_size, 0.5);
  EXPECT_EQ(coarse.point_count, kLatticePoints);
  EXPECT_EQ(codec_of_p(coarse), "fxpt8");
  EXPECT_EQ(coarse.groups, std::vector<std::string>{"chosen"});
}

TEST(Convert, SameFormatKeepsTheWholeFile) {
  // A PLY's faces and comments survive a PLY output: the file is kept, byte for byte.
  const fs::path dir = scratch("convert_same_format");
  ASSERT_TRUE(succeeds(run(convert(asset("plate.ply"), dir / "plate.ply"), dir)));
  EXPECT_TRUE(read_file(dir / "plate.ply") == read_file(asset("plate.ply")));
  // So does an XYZ's text, its comment and number spellings included.
  ASSERT_TRUE(succeeds(run(convert(asset("sphere.xyz"), dir / "sphere.xyz"), dir)));
  EXPECT_TRUE(read_file(dir / "sphere.xyz") == read_file(asset("sphere.xyz")));
}

TEST(Convert, XyzRefusesOtherAttributesUnlessDropped) {
  const fs::path dir = scratch("convert_drop");
  every_type_ply().save(dir / "in.ply");
  const auto refused = run(convert(dir / "in.ply", dir / "out.xyz"), dir);
  expect_one_error_line(refused, "out.xyz: cannot hold vx, vy, vz, mask, c, uc, s, us, i, ui, d, group:chosen");
  EXPECT_NE(refused.err.find("--drop-attributes"), std::string::npos) << refused.err;
  expect_only(dir, 1);

  const auto dropped = run(convert(dir / "in.ply", dir / "out.xyz", "--drop-attributes"), dir);
  ASSERT_EQ(dropped.status, 0) << dropped.err;
  EXPECT_EQ(dropped.err.rfind("probedeform: warning: " + (dir / "out.xyz").string() +
                                  ": dropped vx, vy, vz, mask, c, uc, s, us, i, ui, d, group:chosen\n",
                              0),
            0u)
      << dropped.err;
  EXPECT_EQ(std::count(dropped.err.begin(), dropped.err.end(), '\n'), 2) << dropped.err;  // and the summary
  const io::XyzFile xyz = io::XyzFile::load(dir / "out.xyz");
  EXPECT_TRUE(xyz.has_normals());
  EXPECT_EQ(xyz.read_scalar("ny"), every_type_ply().read_scalar("ny"));
}

TEST(Convert, PlyListsAreRefusedForVdbUnlessDropped) {
  const fs::path dir = scratch("convert_lists");
  io::PlyFile ply = every_type_ply();
  std::vector<std::uint64_t> offsets;
  for (std::size_t p = 0; p <= kLatticePoints; ++p) offsets.push_back(p);  // one value a row
  ply.find_element("vertex")->add_list_property("neighbours", ScalarType::UInt8, offsets,
                                                Column(std::vector<std::int32_t>(kLatticePoints, 7)));
  ply.save(dir / "in.ply");
  expect_one_error_line(run(convert(dir / "in.ply", dir / "out.vdb"), dir), "cannot hold neighbours");
  expect_only(dir, 1);
  const auto dropped = run(convert(dir / "in.ply", dir / "out.vdb", "--drop-attributes"), dir);
  ASSERT_EQ(dropped.status, 0) << dropped.err;
  EXPECT_NE(dropped.err.find("dropped neighbours\n"), std::string::npos) << dropped.err;
  EXPECT_FALSE(vdb::VdbPointFile::load(dir / "out.vdb")->has_attribute("neighbours"));
}

// A cache with every kind of OpenVDB attribute, written by OpenVDB itself (the fixture):
// strings have no place in PLY or XYZ, nor in a rebuilt grid, and are named; a plain
// .vdb to .vdb copy keeps every grid, attribute and string as it was.
TEST(Convert, VdbStringsAreNamedUnlessDropped) {
  const fs::path dir = scratch("convert_vdb_strings");
  testing::ZooOptions options;
  options.point_count = 300;
  const testing::Zoo zoo = testing::write_codec_zoo(dir / "zoo.vdb", options);
  expect_one_error_line(run(convert(dir / "zoo.vdb", dir / "zoo.ply"), dir), "zoo.ply: cannot hold points/name");
  expect_one_error_line(run(convert(dir / "zoo.vdb", dir / "zoo.xyz"), dir), "points/name");
  expect_one_error_line(run(convert(dir / "zoo.vdb", dir / "rebuilt.vdb", "--voxel-size 0.2"), dir),
                        "rebuilt.vdb: cannot hold points/name");
  expect_only(dir, 1);

  const auto dropped = run(convert(dir / "zoo.vdb", dir / "zoo.ply", "--drop-attributes"), dir);
  ASSERT_TRUE(succeeds(dropped));
  EXPECT_NE(dropped.err.find(": dropped points/name\n"), std::string::npos) << dropped.err;
  const io::PlyFile ply = io::PlyFile::load(dir / "zoo.ply");
  EXPECT_EQ(ply.point_count(), 300 + testing::kMoreCount);
  EXPECT_TRUE(ply.has_attribute("id"));
  EXPECT_FALSE(ply.has_attribute("name"));

  ASSERT_TRUE(succeeds(run(convert(dir / "zoo.vdb", dir / "copy.vdb"), dir)));
  const std::vector<std::string> changes =
      testing::differences(zoo.content, testing::read_vdb_points(dir / "copy.vdb"));
  for (const std::string& change : changes) ADD_FAILURE() << change;
}

TEST(Convert, BadOptionsAndFilesAreOneLineAndNoOutput) {
  const fs::path dir = scratch("convert_errors");
  every_type_ply().save(dir / "in.ply");
  const fs::path in = dir / "in.ply", vdb_out = dir / "out.vdb";
  for (const char* size : {"0", "-1", "inf", "nan", "abc"}) {
    SCOPED_TRACE(size);
    // CLI11 rejects "abc" itself, in the same "<option>: <what>" form.
    expect_one_error_line(run(convert(in, vdb_out, std::string("--voxel-size=") + size), dir), "error: --voxel-size: ");
  }
  expect_one_error_line(run(convert(in, vdb_out, "--position-codec fxpt32"), dir), "--position-codec");
  expect_one_error_line(run(convert(in, dir / "out.ply", "--position-codec null"), dir), "--position-codec");
  expect_one_error_line(run(convert(in, dir / "out.xyz", "--voxel-size 1"), dir), "--voxel-size");
  expect_one_error_line(run(convert(in, dir / "out.obj"), dir),
                        "out.obj: convert writes point files (.ply, .xyz, .vdb), not .obj or .off");
  expect_one_error_line(run(convert(in, dir / "out"), dir), "no file extension");
  expect_one_error_line(run(convert(dir / "in.pts", vdb_out), dir), "in.pts: unknown file type");
  expect_one_error_line(run(convert(dir / "nowhere.ply", vdb_out), dir), "nowhere.ply");
  expect_one_error_line(run(convert(dir / "nowhere.vdb", dir / "out.ply"), dir), "nowhere.vdb");
  expect_one_error_line(run("convert " + in.string(), dir), "OUTPUT: missing");
  expect_only(dir, 1);
}

TEST(Convert, VdbPrintReadsTheOutput) {
  if (std::system("command -v vdb_print >/dev/null 2>&1") != 0) GTEST_SKIP() << "no vdb_print (libopenvdb-tools)";
  const fs::path dir = scratch("convert_vdb_print");
  ASSERT_TRUE(succeeds(run(convert(asset("particles.ply"), dir / "particles.vdb"), dir)));
  const std::string command = "vdb_print " + (dir / "particles.vdb").string() + " -l >/dev/null 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0);
}

}  // namespace
}  // namespace probedeform
