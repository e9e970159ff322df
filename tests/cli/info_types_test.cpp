// `info` names how each attribute follows a deformation (src/cli/info_command.cpp): the type
// `deform` gives it by default, Houdini's names in a particle cache, and a Gaussian-splat
// file with its SH degree, in text and in JSON. The expected lines are written out here
// from math.md's table, not taken from the planner.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "cli/cli_support.hpp"
#include "io/column.hpp"
#include "io/ply.hpp"

namespace probedeform::testing {
namespace {

using io::Column;
using nlohmann::json;

constexpr std::size_t kPoints = 5;

// A Houdini-style particle cache as PLY spells it: P, v, N, Cd, id, pscale, orient, up,
// age, life.
io::PlyFile houdini_cache() {
  io::PlyFile file;
  auto& vertex = file.add_element("vertex", kPoints);
  for (const char* name : {"x", "y", "z", "vx", "vy", "vz", "nx", "ny", "nz", "Cd_x", "Cd_y", "Cd_z"}) {
    vertex.add_property(name, Column(std::vector<float>(kPoints, 0.5f)));
  }
  vertex.add_property("id", Column(std::vector<std::int32_t>{0, 1, 2, 3, 4}));
  vertex.add_property("pscale", Column(std::vector<float>(kPoints, 0.1f)));
  for (const char* name : {"orient_x", "orient_y", "orient_z"}) {
    vertex.add_property(name, Column(std::vector<float>(kPoints, 0.0f)));
  }
  vertex.add_property("orient_w", Column(std::vector<float>(kPoints, 1.0f)));
  for (const char* name : {"up_x", "up_y", "up_z", "age", "life"}) {
    vertex.add_property(name, Column(std::vector<float>(kPoints, 1.0f)));
  }
  return file;
}

std::vector<std::string> numbered(const std::string& name, std::size_t count) {
  std::vector<std::string> names;
  for (std::size_t k = 0; k < count; ++k) names.push_back(name + "_" + std::to_string(k));
  return names;
}

// The 3DGS reference code's layout with `rest_count` SH coefficients beyond degree 0:
// x y z nx ny nz f_dc_0..2 f_rest_0..(3K-1) opacity scale_0..2 rot_0..3, all float.
io::PlyFile splat_file(std::size_t rest_count) {
  io::PlyFile file;
  auto& vertex = file.add_element("vertex", kPoints);
  std::vector<std::string> names = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (const std::string& name : numbered("f_rest", rest_count)) names.push_back(name);
  names.push_back("opacity");
  for (const std::string& name : numbered("scale", 3)) names.push_back(name);
  for (const std::string& name : numbered("rot", 4)) names.push_back(name);
  for (const std::string& name : names) {
    vertex.add_property(name, Column(std::vector<float>(kPoints, name == "rot_0" ? 1.0f : 0.0f)));
  }
  return file;
}

// (K + 1)² - 1 coefficients per channel, three channels.
std::size_t rest_count_of(int degree) { return 3 * static_cast<std::size_t>((degree + 1) * (degree + 1) - 1); }

struct Info {
  std::string text;
  json report;
};

Info info_of(const fs::path& path, const fs::path& dir) {
  const RunResult text = run("info " + path.string(), dir);
  EXPECT_EQ(text.status, 0) << text.err;
  const RunResult js = run("info " + path.string() + " --json", dir);
  EXPECT_EQ(js.status, 0) << js.err;
  return {text.out, json::parse(js.out)};
}

void expect_line(const std::string& text, const std::string& line) {
  EXPECT_NE(text.find("\n" + line + "\n"), std::string::npos) << "no line '" << line << "' in\n" << text;
}

// Houdini's defaults: v and up vectors, N a normal, orient a quaternion (x y z w); Cd, id,
// pscale, age and life carried bit for bit. Nothing about splats.
TEST(InfoTypes, AHoudiniCacheNamesEachAttributesType) {
  const fs::path dir = scratch("info_houdini");
  houdini_cache().save(dir / "cache.ply");
  const Info info = info_of(dir / "cache.ply", dir);
  expect_line(info.text, "follows the deformation:");
  expect_line(info.text, "  v (vector): vx vy vz");
  expect_line(info.text, "  N (normal): nx ny nz");
  expect_line(info.text, "  orient (quaternion): orient_x orient_y orient_z orient_w");
  expect_line(info.text, "  up (vector): up_x up_y up_z");
  expect_line(info.text, "carried unchanged: Cd_x Cd_y Cd_z id pscale age life");
  EXPECT_EQ(info.text.find("Gaussian splats"), std::string::npos) << info.text;
  // The scalar list is still there, as before.
  expect_line(info.text,
              "attributes: x:float y:float z:float vx:float vy:float vz:float nx:float ny:float nz:float "
              "Cd_x:float Cd_y:float Cd_z:float id:int pscale:float orient_x:float orient_y:float "
              "orient_z:float orient_w:float up_x:float up_y:float up_z:float age:float life:float");

  const json& report = info.report;
  EXPECT_EQ(report["attributes"].size(), 23u);  // the existing field, every scalar
  EXPECT_EQ(report["attributes"][0]["type"], "float");
  std::map<std::string, std::pair<std::string, std::vector<std::string>>> types;
  for (const json& a : report["attribute_types"]) {
    types[a["name"]] = {a["type"], a["components"].get<std::vector<std::string>>()};
  }
  using Entry = std::pair<std::string, std::vector<std::string>>;
  EXPECT_EQ(types.size(), 4u);
  EXPECT_EQ(types["v"], (Entry{"vector", {"vx", "vy", "vz"}}));
  EXPECT_EQ(types["N"], (Entry{"normal", {"nx", "ny", "nz"}}));
  EXPECT_EQ(types["orient"], (Entry{"quaternion", {"orient_x", "orient_y", "orient_z", "orient_w"}}));
  EXPECT_EQ(types["up"], (Entry{"vector", {"up_x", "up_y", "up_z"}}));
  EXPECT_EQ(report["unchanged"].get<std::vector<std::string>>(),
            (std::vector<std::string>{"Cd_x", "Cd_y", "Cd_z", "id", "pscale", "age", "life"}));
  EXPECT_FALSE(report.contains("splats"));
}

// The same cache as an OpenVDB point grid (orient a quats attribute, v, N and up vec3s):
// the same types.
TEST(InfoTypes, TheCacheAsVdbHasTheSameTypes) {
  const fs::path dir = scratch("info_houdini_vdb");
  houdini_cache().save(dir / "cache.ply");
  const RunResult converted = run("convert " + (dir / "cache.ply").string() + " " + (dir / "cache.vdb").string(), dir);
  ASSERT_EQ(converted.status, 0) << converted.err;
  const Info info = info_of(dir / "cache.vdb", dir);
  expect_line(info.text, "  v (vector): vx vy vz");
  expect_line(info.text, "  N (normal): nx ny nz");
  expect_line(info.text, "  orient (quaternion): orient_x orient_y orient_z orient_w");
  expect_line(info.text, "  up (vector): up_x up_y up_z");
  EXPECT_EQ(info.report["attribute_types"].size(), 4u);
}

// A splat file of each SH degree: said in one line, its shape (scale, rot w x y z) and its
// view-dependent colour (f_rest, none at degree 0) follow, f_dc and opacity are carried.
TEST(InfoTypes, SplatFilesOfEachShDegree) {
  for (int degree = 0; degree <= 3; ++degree) {
    SCOPED_TRACE(degree);
    const fs::path dir = scratch("info_splats_" + std::to_string(degree));
    const std::size_t rest = rest_count_of(degree);
    splat_file(rest).save(dir / "splats.ply");
    const Info info = info_of(dir / "splats.ply", dir);
    expect_line(info.text, "Gaussian splats, SH degree " + std::to_string(degree));
    expect_line(info.text, "  N (normal): nx ny nz");
    expect_line(info.text, "  scale (splat covariance, log sigma): scale_0 scale_1 scale_2");
    expect_line(info.text, "  rot (splat covariance, quaternion-wxyz): rot_0 rot_1 rot_2 rot_3");
    const std::string f_rest = "  f_rest (spherical harmonics up to degree " + std::to_string(degree) +
                               ", rotated): f_rest_0 .. f_rest_" + std::to_string(rest - 1);
    if (degree == 0) {
      EXPECT_EQ(info.text.find("f_rest"), std::string::npos) << info.text;
    } else {
      expect_line(info.text, f_rest);
    }
    expect_line(info.text, "carried unchanged: f_dc_0 f_dc_1 f_dc_2 opacity");

    const json& report = info.report;
    ASSERT_TRUE(report.contains("splats")) << report.dump();
    const json& splats = report["splats"];
    EXPECT_EQ(splats["sh_degree"], degree);
    EXPECT_EQ(splats["description"], "Gaussian splats, SH degree " + std::to_string(degree));
    EXPECT_EQ(splats["scale"].get<std::vector<std::string>>(), numbered("scale", 3));
    EXPECT_EQ(splats["rot"].get<std::vector<std::string>>(), numbered("rot", 4));
    EXPECT_EQ(splats["f_rest"].get<std::vector<std::string>>(), numbered("f_rest", rest));
    EXPECT_EQ(report["unchanged"].get<std::vector<std::string>>(),
              (std::vector<std::string>{"f_dc_0", "f_dc_1", "f_dc_2", "opacity"}));
    EXPECT_EQ(report["attributes"].size(), 17u + rest);
  }
}

// scale_* and rot_* with a number of f_rest that is no SH degree's (5, not 3 (K² - 1)): not
// a splat file, so nothing is said about splats and every one of them is carried.
TEST(InfoTypes, AnOddNumberOfShCoefficientsIsNoSplatFile) {
  const fs::path dir = scratch("info_not_splats");
  splat_file(5).save(dir / "odd.ply");
  const Info info = info_of(dir / "odd.ply", dir);
  EXPECT_EQ(info.text.find("Gaussian splats"), std::string::npos) << info.text;
  EXPECT_EQ(info.text.find("splat covariance"), std::string::npos) << info.text;
  EXPECT_FALSE(info.report.contains("splats"));
  const auto unchanged = info.report["unchanged"].get<std::vector<std::string>>();
  EXPECT_EQ(unchanged.size(), 16u);  // f_dc 3, f_rest 5, opacity, scale 3, rot 4; nx ny nz follow
  EXPECT_EQ(unchanged.back(), "rot_3");
}

}  // namespace
}  // namespace probedeform::testing
