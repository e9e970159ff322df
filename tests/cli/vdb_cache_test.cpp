// `deform`, `info` and sequences on OpenVDB point caches, checked with files written and
// read by OpenVDB directly (tests/vdb/vdb_fixture.hpp) and against the CPU deformer
// called on the same decoded points.
#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"
#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "rig/rig.hpp"
#include "vdb/vdb_fixture.hpp"

namespace probedeform::testing {
namespace {

// Three probes, one per cluster of the zoo: turned and scaled near the origin, moved and
// turned far from it, sheared beside the second grid; keyed so that every frame differs.
constexpr const char* kZooRig = R"({
  "version": 1, "blend": "lie",
  "weights": { "mode": "inverse", "power": 2, "normalise": "linear" },
  "probes": [
    { "name": "near", "rest": { "position": [0, 0, 0] },
      "keys": [ { "frame": 1, "pose": { "rotate": { "axis": [0, 0, 1], "degrees": 60 }, "scale": [1.2, 1, 0.9] } },
                { "frame": 3, "pose": { "rotate": { "axis": [0, 0, 1], "degrees": 200 } } } ] },
    { "name": "far", "rest": { "position": [37.3, -12.9, 5.1] },
      "keys": [ { "frame": 1, "pose": { "translate": [3, 1, -2], "rotate": { "axis": [1, 0, 0], "degrees": 45 } } },
                { "frame": 3, "pose": { "translate": [-4, 0, 1] } } ] },
    { "name": "more", "rest": { "position": [-20.4, 3.3, 8.8] },
      "pose": { "matrix": [1, 0.3, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1] } }
  ]
})";

// The deformed content the CLI must produce from `rest` at `frame`: positions, v and N
// from deform_points on the decoded points, orient turned by R_J, everything else as it was. N is only checked
// to within its codec (compare_normals), so it is dropped here.
VdbContent expected_after_deform(const VdbContent& rest, const fs::path& rig_path, double frame) {
  const DeformFrame deform_frame = make_deform_frame(load_rig(rig_path), frame);
  VdbContent expected = rest;
  for (GridContent& grid : expected.grids) {
    for (auto& [id, point] : grid.points) {
      std::vector<double> x(point.world.begin(), point.world.end()), y(3);
      std::vector<double> v(3, 0.0), n(3, 0.0);
      const bool has_v = point.values.count("v") > 0, has_n = point.values.count("N") > 0;
      for (int a = 0; a < 3; ++a) {
        if (has_v) v[a] = as_double(point.values["v"][a]);
        if (has_n) n[a] = as_double(point.values["N"][a]);
      }
      std::vector<double> j(9);
      PointBuffers buffers{x, y, {}, {std::span<double>(v)}, {std::span<double>(n)}, j, {}};
      deform_points(deform_frame, buffers);
      if (auto it = point.values.find("orient"); it != point.values.end()) {
        // q(R_J) ⊗ q, R_J the polar factor of J (by Eigen's SVD here, not the code under
        // test), in OpenVDB's x y z w order, renormalised, on the input's side (w >= 0).
        const Eigen::Matrix3d jacobian = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(j.data());
        const Eigen::JacobiSVD<Eigen::Matrix3d> svd(jacobian, Eigen::ComputeFullU | Eigen::ComputeFullV);
        const Eigen::Quaterniond turn(Eigen::Matrix3d(svd.matrixU() * svd.matrixV().transpose()));
        const Eigen::Quaterniond q(as_double(it->second[3]), as_double(it->second[0]), as_double(it->second[1]),
                                   as_double(it->second[2]));
        Eigen::Quaterniond turned = turn * q;
        turned.coeffs() *= q.norm() / turned.norm();
        if ((turned.w() < 0.0) != (q.w() < 0.0)) turned.coeffs() = -turned.coeffs();
        const double xyzw[4] = {turned.x(), turned.y(), turned.z(), turned.w()};
        for (int a = 0; a < 4; ++a) it->second[a] = xyzw[a];
      }
      for (int a = 0; a < 3; ++a) point.world[a] = y[a];
      if (has_v) {
        for (int a = 0; a < 3; ++a) point.values["v"][a] = static_cast<double>(static_cast<float>(v[a]));
      }
      if (has_n) {
        for (int a = 0; a < 3; ++a) point.values["N"][a] = n[a];
      }
    }
  }
  return expected;
}

// orient (float quats) computed in double here: compared to float precision, then dropped.
void compare_and_drop_orients(VdbContent& expected, VdbContent& actual) {
  for (GridContent& grid : expected.grids) {
    GridContent& out = actual.grid(grid.name);
    for (auto& [id, point] : grid.points) {
      auto it = point.values.find("orient");
      if (it == point.values.end()) continue;
      ASSERT_TRUE(out.points.count(id)) << "point " << id;
      const auto& got = out.points.at(id).values.at("orient");
      for (int a = 0; a < 4; ++a) EXPECT_NEAR(as_double(got[a]), as_double(it->second[a]), 1e-6) << "point " << id;
      point.values.erase(it);
      out.points.at(id).values.erase("orient");
    }
  }
}

// N is stored as a 16-bit unit vector (126 steps across an octant: about 0.02 per
// component, twice that to be safe): compare it to within that resolution, then
// drop it so that `differences` checks everything else bit for bit.
constexpr double kUnitVectorTolerance = 4e-2;

void compare_and_drop_normals(VdbContent& expected, VdbContent& actual) {
  for (GridContent& grid : expected.grids) {
    GridContent& out = actual.grid(grid.name);
    for (auto& [id, point] : grid.points) {
      auto it = point.values.find("N");
      if (it == point.values.end()) continue;
      ASSERT_TRUE(out.points.count(id)) << "point " << id;
      const auto& got = out.points.at(id).values.at("N");
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(as_double(got[a]), as_double(it->second[a]), kUnitVectorTolerance);
      point.values.erase(it);
      out.points.at(id).values.erase("N");
    }
  }
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& line : lines) out += line + "\n";
  return out;
}

class VdbCache : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
    write_text(dir_ / "rig.json", kZooRig);
  }
  fs::path dir_;
};

TEST_F(VdbCache, DeformMatchesTheCpuDeformerOnTheSamePointsAndKeepsEverythingElse) {
  for (const char* codec : {"fxpt16", "null", "fxpt8", "trnc"}) {
    SCOPED_TRACE(codec);
    ZooOptions options;
    options.position_codec = codec;
    const Zoo zoo = write_codec_zoo(dir_ / "zoo.vdb", options);
    const RunResult r = run("deform " + (dir_ / "rig.json").string() + " " + (dir_ / "zoo.vdb").string() + " -o " +
                                (dir_ / "out.vdb").string() + " --backend cpu",
                            dir_);
    ASSERT_EQ(r.status, 0) << r.err;
    VdbContent expected = expected_after_deform(zoo.content, dir_ / "rig.json", 1.0);
    VdbContent actual = read_vdb_points(dir_ / "out.vdb");
    compare_and_drop_normals(expected, actual);
    compare_and_drop_orients(expected, actual);
    // Positions are re-encoded by rounding: half a quantum, and a little for the float offset.
    EXPECT_EQ(joined(differences(expected, actual, {1.0, true})), "");
  }
}

TEST_F(VdbCache, AStillRigKeepsEveryStoredPositionCode) {
  write_codec_zoo(dir_ / "zoo.vdb");
  write_text(dir_ / "still.json", R"({"version": 1, "probes": [{"name": "a", "rest": {"position": [0, 0, 0]}}]})");
  const RunResult r = run("deform " + (dir_ / "still.json").string() + " " + (dir_ / "zoo.vdb").string() + " -o " +
                              (dir_ / "out.vdb").string() + " --backend cpu",
                          dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  // No allowance at all: every voxel, offset and value as it was (OpenVDB's own
  // truncating encoder would move 4 points in 10 by one code).
  const VdbContent before = read_vdb_points(dir_ / "zoo.vdb"), after = read_vdb_points(dir_ / "out.vdb");
  for (const GridContent& grid : before.grids) {
    for (const auto& [id, point] : grid.points) {
      const PointContent& moved = after.grid(grid.name).points.at(id);
      EXPECT_EQ(moved.voxel, point.voxel) << grid.name << " " << id;
      EXPECT_EQ(moved.offset, point.offset) << grid.name << " " << id;
    }
  }
}

TEST_F(VdbCache, TheVulkanBackendAgreesWithTheCpuOnACache) {
  write_codec_zoo(dir_ / "zoo.vdb");
  const RunResult r = run("deform " + (dir_ / "rig.json").string() + " " + (dir_ / "zoo.vdb").string() + " -o " +
                              (dir_ / "out.vdb").string() + " --check",
                          dir_);
  if (r.status == 2 && r.err.find("--check: compares the Vulkan backend") != std::string::npos) GTEST_SKIP() << r.err;
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("check passed"), std::string::npos) << r.err;
}

TEST_F(VdbCache, VdbPrintReadsTheOutputAndPointsLieInTheirVoxels) {
  write_codec_zoo(dir_ / "zoo.vdb");
  ASSERT_EQ(run("deform " + (dir_ / "rig.json").string() + " " + (dir_ / "zoo.vdb").string() + " -o " +
                    (dir_ / "out.vdb").string() + " --backend cpu",
                dir_)
                .status,
            0);
  for (const GridContent& grid : read_vdb_points(dir_ / "out.vdb").grids) {
    for (const auto& [id, point] : grid.points) EXPECT_TRUE(point.in_own_voxel) << grid.name << " " << id;
  }
  if (!fs::exists("/usr/bin/vdb_print")) GTEST_SKIP() << "vdb_print (libopenvdb-tools) is not installed";
  const std::string command = "/usr/bin/vdb_print -l " + (dir_ / "out.vdb").string() + " >/dev/null 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0);
}

TEST_F(VdbCache, PositionCodecChangesOnlyTheCodecOfP) {
  write_codec_zoo(dir_ / "zoo.vdb");
  const RunResult r = run("deform " + (dir_ / "rig.json").string() + " " + (dir_ / "zoo.vdb").string() + " -o " +
                              (dir_ / "out.vdb").string() + " --backend cpu --position-codec null",
                          dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  const VdbContent out = read_vdb_points(dir_ / "out.vdb");
  EXPECT_EQ(out.grid("points").attributes.at("P").codec, "null");
  EXPECT_EQ(out.grid("more").attributes.at("P").codec, "null");
  EXPECT_EQ(out.grid("points").attributes.at("v").codec, "null");
  EXPECT_EQ(out.grid("points").attributes.at("N").codec, "uvec");
}

TEST_F(VdbCache, AFrameAloneGivesTheBytesOfThatFrameInTheSequence) {
  for (int f = 1; f <= 3; ++f) {
    ZooOptions options;
    options.seed = static_cast<std::uint64_t>(f);
    options.point_count = 800;
    write_codec_zoo(dir_ / ("cache." + std::to_string(f) + ".vdb"), options);
  }
  const std::string rig = (dir_ / "rig.json").string();
  const RunResult sequence = run("deform " + rig + " " + (dir_ / "cache.#.vdb").string() + " -o " +
                                     (dir_ / "out.####.vdb").string() + " --frames 1-3 --backend cpu --stats",
                                 dir_);
  ASSERT_EQ(sequence.status, 0) << sequence.err;
  for (int f = 1; f <= 3; ++f) {
    EXPECT_NE(sequence.err.find("stats: frame " + std::to_string(f) + ": read"), std::string::npos) << sequence.err;
  }
  EXPECT_NE(sequence.err.find("stats: peak memory"), std::string::npos) << sequence.err;
  const RunResult alone = run("deform " + rig + " " + (dir_ / "cache.2.vdb").string() + " -o " +
                                  (dir_ / "alone.vdb").string() + " --frame 2 --backend cpu",
                              dir_);
  ASSERT_EQ(alone.status, 0) << alone.err;
  EXPECT_EQ(read_file(dir_ / "alone.vdb"), read_file(dir_ / "out.0002.vdb"));
  EXPECT_NE(read_file(dir_ / "out.0001.vdb"), read_file(dir_ / "out.0002.vdb"));
}

TEST_F(VdbCache, BadCachesAndOptionsAreOneLineErrorsWithNoOutput) {
  write_codec_zoo(dir_ / "zoo.vdb");
  const std::string rig = (dir_ / "rig.json").string(), zoo = (dir_ / "zoo.vdb").string();
  expect_one_error_line(
      run("deform " + rig + " " + zoo + " -o " + (dir_ / "o.vdb").string() + " --position-codec fxpt12 --backend cpu",
          dir_),
      "--position-codec");
  write_text(dir_ / "p.ply",
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n0 0 0\n");
  expect_one_error_line(run("deform " + rig + " " + (dir_ / "p.ply").string() + " -o " + (dir_ / "o.ply").string() +
                                " --position-codec null --backend cpu",
                            dir_),
                        "--position-codec");
  write_text(dir_ / "not.vdb", "this is not a VDB file");
  expect_one_error_line(
      run("deform " + rig + " " + (dir_ / "not.vdb").string() + " -o " + (dir_ / "o.vdb").string() + " --backend cpu",
          dir_),
      "not.vdb");
  const UnregisteredAttribute custom = write_unregistered_attribute_file(dir_ / "custom.vdb");
  const RunResult r = run(
      "deform " + rig + " " + (dir_ / "custom.vdb").string() + " -o " + (dir_ / "o.vdb").string() + " --backend cpu",
      dir_);
  expect_one_error_line(r, "custom.vdb");
  EXPECT_NE(r.err.find(custom.type + "_" + custom.codec), std::string::npos) << r.err;
  expect_only(dir_, 5);  // rig, zoo, p.ply, not.vdb, custom.vdb
}

TEST_F(VdbCache, InfoListsGridsAttributesCodecsGroupsAndBounds) {
  write_codec_zoo(dir_ / "zoo.vdb");
  const RunResult text = run("info " + (dir_ / "zoo.vdb").string(), dir_);
  ASSERT_EQ(text.status, 0) << text.err;
  for (const char* expected :
       {"grid 'points': 3000 points", "grid 'more': 400 points", "grid 'density_volume'", "attribute P: vec3s fxpt16",
        "attribute N: vec3s uvec", "attribute name: string str", "attribute weights3: float null, stride 3",
        "attribute density: float null, uniform", "groups: alpha beta gamma delta epsilon zeta eta theta iota"}) {
    EXPECT_NE(text.out.find(expected), std::string::npos) << expected << "\n" << text.out;
  }
  const RunResult json = run("info --json " + (dir_ / "zoo.vdb").string(), dir_);
  ASSERT_EQ(json.status, 0) << json.err;
  const auto report = nlohmann::json::parse(json.out);
  ASSERT_EQ(report["grids"].size(), 3u);
  EXPECT_EQ(report["grids"][0]["point_count"], 3000);
  EXPECT_EQ(report["grids"][2]["points"], false);
  EXPECT_EQ(report["points"], 3400);
  // The bounds of the points grid hold both of its clusters.
  EXPECT_LT(report["grids"][0]["bounds"]["min"][0].get<double>(), -1.0);
  EXPECT_GT(report["grids"][0]["bounds"]["max"][0].get<double>(), 37.0);
}

}  // namespace
}  // namespace probedeform::testing
