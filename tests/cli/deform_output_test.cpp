// What `deform` writes and says (src/cli/deform_command.cpp): another point format than it
// reads, converted as `convert` converts; --json's summary; and what stderr holds when it is
// not a terminal, with --stats and with --quiet.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"
#include "io/ply.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {
namespace {

using io::Column;
using io::ScalarType;
using testing::asset;
using testing::expect_one_error_line;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

constexpr std::size_t kPoints = 27;

// A 3x3x3 lattice with attributes of several types: an id to match points by (VDB files
// reorder them), normals, a velocity, and scalars of widths no float would keep.
// `nan_point`: that point's x is NaN (a point every backend leaves alone, with a warning).
io::PlyFile lattice_ply(std::optional<std::size_t> nan_point = std::nullopt) {
  std::vector<float> x, y, z, nx, ny, nz, vx, vy, vz;
  std::vector<std::int32_t> id;
  std::vector<std::uint8_t> uc;
  std::vector<std::int16_t> s;
  std::vector<double> d;
  for (std::size_t p = 0; p < kPoints; ++p) {
    x.push_back(0.41f * static_cast<float>(p % 3) - 0.3f);
    y.push_back(0.41f * static_cast<float>(p / 3 % 3) + 0.1f);
    z.push_back(0.41f * static_cast<float>(p / 9) - 0.2f);
    nx.push_back(0.6f);
    ny.push_back(p % 2 ? 0.8f : -0.8f);
    nz.push_back(0.0f);
    vx.push_back(0.25f * static_cast<float>(p));
    vy.push_back(-1.5f);
    vz.push_back(1e-3f * static_cast<float>(p));
    id.push_back(static_cast<std::int32_t>(1000 + p));
    uc.push_back(p == 0 ? 255 : static_cast<std::uint8_t>(7 * p));
    s.push_back(static_cast<std::int16_t>(-1000 * static_cast<int>(p)));
    d.push_back(0.1 * static_cast<double>(p) + 1e-13);  // not a float
  }
  if (nan_point) x[*nan_point] = std::numeric_limits<float>::quiet_NaN();
  io::PlyFile ply;
  io::PlyElement& vertex = ply.add_element("vertex", kPoints);
  vertex.add_property("x", Column(x));
  vertex.add_property("y", Column(y));
  vertex.add_property("z", Column(z));
  vertex.add_property("nx", Column(nx));
  vertex.add_property("ny", Column(ny));
  vertex.add_property("nz", Column(nz));
  vertex.add_property("vx", Column(vx));
  vertex.add_property("vy", Column(vy));
  vertex.add_property("vz", Column(vz));
  vertex.add_property("id", Column(id));
  vertex.add_property("uc", Column(uc));
  vertex.add_property("s", Column(s));
  vertex.add_property("d", Column(d));
  return ply;
}

std::map<std::string, ScalarType> types_of(const io::PointFile& file) {
  std::map<std::string, ScalarType> types;
  for (const auto& attribute : file.attributes()) types[attribute.name] = attribute.type;
  return types;
}

// Every attribute's values, by point id.
std::map<std::string, std::map<double, double>> values_by_id(const io::PointFile& file) {
  const std::vector<double> ids = file.read_scalar("id");
  std::map<std::string, std::map<double, double>> values;
  for (const auto& attribute : file.attributes()) {
    const std::vector<double> column = file.read_scalar(attribute.name);
    for (std::size_t i = 0; i < ids.size(); ++i) values[attribute.name][ids[i]] = column[i];
  }
  return values;
}

class DeformOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch(std::string("deform_output_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    lattice_ply().save(dir_ / "in.ply");
    // Every probe at rest: the deformation is the identity, whatever the frame.
    write_text(dir_ / "still.json", R"({"version": 1, "probes": [{"rest": {"position": [0.1, 0.2, 0]}}]})");
    write_text(dir_ / "bend.json", R"({"version": 1, "probes": [
        {"rest": {"position": [0, 0, 0]}, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 30}}},
        {"rest": {"position": [1, 0.5, 0]}, "pose": {"translate": [0.2, 0, 0.1]}}]})");
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// Writing a .vdb straight from a PLY input gives what deforming into PLY and converting
// gives: the same attributes, in the same types, with the same values.
TEST_F(DeformOutput, VdbFromPlyIsWhatConvertMakesOfThePlyOutput) {
  const std::string deform = "deform " + path("bend.json") + " " + path("in.ply") + " --backend cpu --quiet -o ";
  ASSERT_EQ(run(deform + path("direct.vdb"), dir_).status, 0);
  ASSERT_EQ(run(deform + path("plain.ply"), dir_).status, 0);
  ASSERT_EQ(run("convert " + path("plain.ply") + " " + path("converted.vdb"), dir_).status, 0);
  const auto direct = vdb::VdbPointFile::load(dir_ / "direct.vdb");
  const auto converted = vdb::VdbPointFile::load(dir_ / "converted.vdb");
  ASSERT_EQ(direct->point_count(), kPoints);
  EXPECT_EQ(types_of(*direct), types_of(*converted));
  EXPECT_EQ(values_by_id(*direct), values_by_id(*converted));
  // The deformation did happen (the rig is not still).
  const auto plain = io::PlyFile::load(dir_ / "plain.ply");
  EXPECT_NE(plain.read_scalar("x"), lattice_ply().read_scalar("x"));
}

// PLY to VDB to PLY through deform, with a still rig: each attribute comes back with every
// value, in the type a VDB gives it (no unsigned integers: uchar widens to int16), and the
// positions within one fxpt16 step.
TEST_F(DeformOutput, PlyToVdbToPlyKeepsTypesAndValues) {
  const std::string deform = "deform " + path("still.json") + " ";
  const auto to_vdb = run(deform + path("in.ply") + " -o " + path("mid.vdb") + " --backend cpu --quiet", dir_);
  ASSERT_EQ(to_vdb.status, 0) << to_vdb.err;
  const auto to_ply = run(deform + path("mid.vdb") + " -o " + path("back.ply") + " --backend cpu --quiet", dir_);
  ASSERT_EQ(to_ply.status, 0) << to_ply.err;
  const io::PlyFile in = lattice_ply();
  const auto back = io::PlyFile::load(dir_ / "back.ply");
  std::map<std::string, ScalarType> expected = types_of(in);
  expected["uc"] = ScalarType::Int16;
  EXPECT_EQ(types_of(back), expected);
  auto before = values_by_id(in), after = values_by_id(back);
  ASSERT_EQ(after["id"].size(), kPoints);  // every point once
  const double step = 1.0 / 65535.0 * vdb::VdbPointFile::load(dir_ / "mid.vdb")->grids().front().voxel_size;
  for (const char* axis : {"x", "y", "z"}) {
    for (const auto& [id, value] : before[axis])
      EXPECT_NEAR(after[axis][id], value, step + 1e-6) << axis << " of " << id;
    before.erase(axis);
    after.erase(axis);
  }
  EXPECT_EQ(after, before);
}

TEST_F(DeformOutput, AFormatThatCannotHoldTheAttributesIsRefusedBeforeAnyWork) {
  const auto r = run("deform " + path("bend.json") + " " + path("in.ply") + " -o " + path("out.xyz"), dir_);
  expect_one_error_line(r, "-o: " + path("out.xyz") + ": cannot hold vx, vy, vz, id, uc, s, d of " + path("in.ply"));
  EXPECT_FALSE(fs::exists(dir_ / "out.xyz"));
  // Positions and normals are all XYZ holds, and a PLY of only those converts.
  const auto plate = run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " +
                             path("plate.xyz") + " --backend simd --quiet",
                         dir_);
  EXPECT_EQ(plate.status, 0) << plate.err;
  EXPECT_TRUE(fs::exists(dir_ / "plate.xyz"));
}

// --json: one object on stdout, and stderr without the summary and check lines it replaces.
TEST_F(DeformOutput, JsonSummaryOfASequenceWithCheck) {
  const auto r = run("deform " + path("bend.json") + " " + path("in.ply") + " -o '" + path("seq.${F4}.vdb") +
                         "' --frames 2-6:2 --backend simd --check --json",
                     dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "one line: " << r.out;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["frames"], 3);
  EXPECT_EQ(summary["points"], 3 * kPoints);
  EXPECT_EQ(summary["backend"], "simd");
  EXPECT_EQ(summary["deformer"], "points");
  EXPECT_NE(summary["backend_description"].get<std::string>().find("simd"), std::string::npos);
  EXPECT_GT(summary["seconds"].get<double>(), 0.0);
  EXPECT_GT(summary["points_per_second"].get<double>(), 0.0);
  EXPECT_EQ(summary["outputs"],
            nlohmann::json::array({path("seq.0002.vdb"), path("seq.0004.vdb"), path("seq.0006.vdb")}));
  for (const auto& output : summary["outputs"]) EXPECT_TRUE(fs::exists(output.get<std::string>())) << output;
  EXPECT_FALSE(fs::exists(dir_ / "seq.0003.vdb"));
  EXPECT_EQ(summary["warnings"], nlohmann::json::array());
  ASSERT_TRUE(summary["check"].is_object()) << r.out;
  EXPECT_EQ(summary["check"]["passed"], true);
  EXPECT_LE(summary["check"]["largest_deviation"].get<double>(), 1e-5);
  EXPECT_EQ(summary["check"]["tolerance"], 1e-5);
  EXPECT_EQ(summary["check"]["reference"], "cpu");
  EXPECT_EQ(r.err.find("probedeform: deformed"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("check passed"), std::string::npos) << r.err;
}

// A warning said on stderr is in the summary too, without its prefix; --quiet silences
// stderr, not the object asked for.
TEST_F(DeformOutput, JsonKeepsTheWarningsAndQuietKeepsTheJson) {
  lattice_ply(4).save(dir_ / "nan.ply");
  const std::string command =
      "deform " + path("bend.json") + " " + path("nan.ply") + " -o " + path("o.ply") + " --backend cpu --json";
  const auto loud = run(command, dir_);
  ASSERT_EQ(loud.status, 0) << loud.err;
  const auto summary = nlohmann::json::parse(loud.out);
  ASSERT_EQ(summary["warnings"].size(), 1u) << loud.out << loud.err;
  const std::string warning = summary["warnings"][0];
  EXPECT_EQ(warning.rfind(path("nan.ply") + ": 1 point", 0), 0u) << warning;
  EXPECT_NE(loud.err.find("probedeform: warning: " + warning + "\n"), std::string::npos) << loud.err;
  EXPECT_TRUE(summary["check"].is_null());

  const auto quiet = run(command + " --quiet", dir_);
  ASSERT_EQ(quiet.status, 0);
  EXPECT_EQ(quiet.err, "");
  EXPECT_EQ(nlohmann::json::parse(quiet.out)["warnings"], summary["warnings"]);
}

// stderr is no terminal here: no bar, no carriage return. A sequence's per-frame lines
// come only with --stats; --quiet leaves errors alone.
TEST_F(DeformOutput, SequenceLogWithoutATerminal) {
  const std::string command = "deform " + path("bend.json") + " " + path("in.ply") + " -o '" + path("f.####.ply") +
                              "' --frames 1-4 --backend simd";
  const auto plain = run(command, dir_);
  ASSERT_EQ(plain.status, 0) << plain.err;
  EXPECT_EQ(plain.err.rfind("probedeform: deformed 108 points, 4 frames, ", 0), 0u) << plain.err;
  EXPECT_EQ(std::count(plain.err.begin(), plain.err.end(), '\n'), 1) << plain.err;
  EXPECT_EQ(plain.err.find('\r'), std::string::npos);
  EXPECT_EQ(plain.out, "");

  const auto stats = run(command + " --stats", dir_);
  ASSERT_EQ(stats.status, 0) << stats.err;
  for (int f = 1; f <= 4; ++f) {
    EXPECT_NE(stats.err.find("probedeform: stats: frame " + std::to_string(f) + ": read "), std::string::npos)
        << stats.err;
  }
  EXPECT_NE(stats.err.find("probedeform: stats: peak memory"), std::string::npos) << stats.err;

  const auto quiet = run(command + " --quiet", dir_);
  EXPECT_EQ(quiet.status, 0);
  EXPECT_EQ(quiet.err, "");
  EXPECT_EQ(quiet.out, "");
  const auto failed = run(
      "deform " + path("bend.json") + " " + path("in.ply") + " -o '" + path("f.####.ply") + "' --frames 1-x --quiet",
      dir_);
  expect_one_error_line(failed, "--frames");
}

}  // namespace
}  // namespace probedeform
