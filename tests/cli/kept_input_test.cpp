// A sequence of one input on the Vulkan backend (pipeline/file_deformer.hpp, KeptInput):
// the rest positions and mask (and an OBJ's shared normals' hosts) go to the device once
// and stay there, and the frames come out byte for byte as when every frame sends them
// again.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "pipeline/backend.hpp"
#include "pipeline/file_deformer.hpp"
#include "pipeline/point_attributes.hpp"
#include "pipeline/point_files.hpp"
#include "rig/rig.hpp"
#include "support/masked_cloud.hpp"

namespace probedeform {
namespace {

namespace fs = std::filesystem;
using testing::asset;
using testing::have_vulkan;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_masked_cloud;

constexpr int kFrames = 6;

std::string frames_args(const std::string& input, const fs::path& output, const std::string& backend = "vulkan") {
  return "deform " + asset("rigs/tentacle_swirl.json") + " " + input + " -o " + output.string() + " --frames 1-" +
         std::to_string(kFrames) + " --backend " + backend + " --json --stats";
}

// A sequence of one input, and the per-frame path: a file of its own for every frame (the
// same bytes), which the sequence cannot take for one input.
struct TwoRuns {
  nlohmann::json kept, each;        // --json's reports
  std::string kept_log;             // the sequence's stderr
  std::vector<std::string> frames;  // the sequence's files, each checked equal to the per-frame run's
};

TwoRuns run_both_ways(const fs::path& dir, const fs::path& input, const std::string& extension) {
  for (int f = 1; f <= kFrames; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "in.%04d.", f);
    fs::copy_file(input, dir / (name + extension));
  }
  const testing::RunResult kept = run(frames_args(input.string(), dir / ("kept.####." + extension)), dir);
  EXPECT_EQ(kept.status, 0) << kept.err;
  const testing::RunResult each =
      run(frames_args((dir / ("in.####." + extension)).string(), dir / ("each.####." + extension)), dir);
  EXPECT_EQ(each.status, 0) << each.err;
  TwoRuns runs{
      nlohmann::json::parse(kept.out, nullptr, false), nlohmann::json::parse(each.out, nullptr, false), kept.err, {}};
  for (int f = 1; f <= kFrames; ++f) {
    char kept_name[32], each_name[32];
    std::snprintf(kept_name, sizeof kept_name, "kept.%04d.", f);
    std::snprintf(each_name, sizeof each_name, "each.%04d.", f);
    runs.frames.push_back(read_file(dir / (kept_name + extension)));
    EXPECT_FALSE(runs.frames.back().empty()) << kept_name;
    EXPECT_EQ(runs.frames.back(), read_file(dir / (each_name + extension))) << "frame " << f;
  }
  return runs;
}

TEST(VulkanSequence, OneInputGoesToTheDeviceOnceAndGivesTheFramesOfEveryFrameSendingIt) {
  const fs::path dir = scratch("kept_input_cli");
  if (!have_vulkan(dir)) GTEST_SKIP() << "no Vulkan device on this machine";
  const TwoRuns runs = run_both_ways(dir, asset("tentacle.ply"), "ply");
  ASSERT_TRUE(runs.kept["gpu"].is_object()) << runs.kept_log;
  // The tentacle is one chunk a frame: its rest positions went up with the first only.
  EXPECT_EQ(runs.kept["gpu"]["chunks"], kFrames);
  EXPECT_EQ(runs.kept["gpu"]["rest_uploads"], 1);
  EXPECT_EQ(runs.kept["gpu"]["rest_kept"], kFrames - 1);
  EXPECT_EQ(runs.each["gpu"]["rest_uploads"], kFrames);
  EXPECT_EQ(runs.each["gpu"]["rest_kept"], 0);
  EXPECT_NE(
      runs.kept_log.find("probedeform: stats: vulkan: rest positions sent with 1 of 6 chunks (5 found on the device)"),
      std::string::npos)
      << runs.kept_log;
  // The rig moves: the frames differ, so equal bytes say something.
  EXPECT_NE(runs.frames.back(), runs.frames.front());
}

// An OBJ mesh whose faces share 3 normals (vn) over a grid of points along the tentacle's
// probes, and a fourth normal no face uses.
void write_shared_normals_obj(const fs::path& path) {
  constexpr int kSide = 12;
  std::ostringstream text;
  text.precision(17);
  for (int i = 0; i < kSide; ++i) {
    for (int j = 0; j < kSide; ++j) text << "v " << 0.05 * i - 0.3 << ' ' << 0.02 * (i - j) << ' ' << 0.25 * j << '\n';
  }
  text << "vn 0 1 0\nvn 0.6 0.8 0\nvn 0 0.6 0.8\nvn 1 0 0\n";
  for (int i = 0; i + 1 < kSide; ++i) {
    for (int j = 0; j + 1 < kSide; ++j) {
      const int a = i * kSide + j + 1, b = a + 1, c = a + kSide, d = c + 1, n = (i + j) % 3 + 1;
      text << "f " << a << "//" << n << ' ' << b << "//" << n << ' ' << d << "//" << n << '\n';
      text << "f " << a << "//" << n << ' ' << d << "//" << n << ' ' << c << "//" << n << '\n';
    }
  }
  testing::write_text(path, text.str());
}

TEST(VulkanSequence, AnObjWithSharedNormalsGoesToTheDeviceOnceAndGivesTheFramesOfEveryFrameSendingIt) {
  const fs::path dir = scratch("kept_input_shared_normals");
  if (!have_vulkan(dir)) GTEST_SKIP() << "no Vulkan device on this machine";
  write_shared_normals_obj(dir / "mesh.obj");
  const TwoRuns runs = run_both_ways(dir, dir / "mesh.obj", "obj");
  ASSERT_TRUE(runs.kept["gpu"].is_object()) << runs.kept_log;
  // Two calls a frame of one chunk each: the shared normals at their hosts' positions, then
  // the points. Each input went up with the first frame only: neither pushed the other out.
  EXPECT_EQ(runs.kept["gpu"]["chunks"], 2 * kFrames);
  EXPECT_EQ(runs.kept["gpu"]["rest_uploads"], 2) << runs.kept_log;
  EXPECT_EQ(runs.kept["gpu"]["rest_kept"], 2 * (kFrames - 1));
  EXPECT_EQ(runs.each["gpu"]["chunks"], 2 * kFrames);
  EXPECT_EQ(runs.each["gpu"]["rest_uploads"], 2 * kFrames);
  // The rig moves the points and turns the shared normals: the frames differ in both.
  const std::string &first = runs.frames.front(), &last = runs.frames.back();
  ASSERT_NE(first.find("\nvn "), std::string::npos) << first;
  EXPECT_NE(last.substr(0, last.find("\nvn ")), first.substr(0, first.find("\nvn ")));
  EXPECT_NE(last.substr(last.find("\nvn ")), first.substr(first.find("\nvn ")));
}

TEST(VulkanSequence, NotAVulkanRunHasNoGpuReport) {
  const fs::path dir = scratch("kept_input_cpu");
  const testing::RunResult r = run(frames_args(asset("tentacle.ply"), dir / "o.####.ply", "cpu"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["gpu"].is_null()) << r.out;
  EXPECT_EQ(r.err.find("stats: vulkan"), std::string::npos) << r.err;
}

constexpr const char* kMaskedRig = R"({
  "version": 1,
  "blend": "lie",
  "weights": { "mode": "inverse", "power": 2, "mask": "m" },
  "probes": [
    { "name": "still", "rest": { "position": [-1, 0, 0] } },
    { "name": "turn", "rest": { "position": [1, 0, 0] },
      "keys": [ { "frame": 1, "pose": { "rotate": { "axis": [0, 0, 1], "degrees": 0 } } },
                { "frame": 6, "pose": { "rotate": { "axis": [0, 0, 1], "degrees": 90 } } } ] }
  ]
})";

std::vector<double> positions_of(io::PointFile& file) {
  std::vector<double> xyz(3 * file.point_count());
  file.read_vec3_range(kPositionNames, 0, xyz);
  return xyz;
}

TEST(VulkanSequence, AnInputThatChangesBetweenFramesGoesUpAgain) {
  const fs::path dir = scratch("kept_input_changed");
  if (!have_vulkan(dir)) GTEST_SKIP() << "no Vulkan device on this machine";
  constexpr std::size_t kPoints = 3000;
  write_masked_cloud(dir / "a.ply", kPoints, 0.0, 1.0);
  write_masked_cloud(dir / "b.ply", kPoints, 0.01, 1.0);     // moved
  write_masked_cloud(dir / "c.ply", kPoints, 0.01, 0.5);     // b's positions, another mask
  write_masked_cloud(dir / "d.ply", kPoints + 1, 0.0, 1.0);  // a point more
  const Rig rig = parse_rig(kMaskedRig, "rig.json");
  const FileDeformer deformer(rig, "rig.json", FileOptions{});
  gpu::Result<Backend> kept_backend = Backend::vulkan(std::nullopt), fresh_backend = Backend::vulkan(std::nullopt);
  ASSERT_TRUE(kept_backend && fresh_backend) << kept_backend.reason();
  Backend& sequence = kept_backend.value();
  KeptInput kept;
  // Each frame's file, and whether its rest positions and mask must go to the device.
  const std::vector<std::pair<std::string, bool>> frames = {{"a.ply", true},  {"a.ply", false}, {"b.ply", true},
                                                            {"b.ply", false}, {"c.ply", true},  {"c.ply", false},
                                                            {"d.ply", true},  {"a.ply", true}};
  std::size_t uploads = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::string path = (dir / frames[f].first).string();
    const double frame = 1.0 + static_cast<double>(f % 6);
    const auto ours = open_point_file(path), theirs = open_point_file(path);
    (void)deformer.deform(*ours, deformer.plan(*ours, path), frame, path, sequence, nullptr, {}, &kept);
    (void)deformer.deform(*theirs, deformer.plan(*theirs, path), frame, path, fresh_backend.value());
    const std::vector<double> a = positions_of(*ours), b = positions_of(*theirs);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0) << "frame " << f << ", " << path;
    const gpu::GpuTimings& t = sequence.gpu()->timings();
    EXPECT_EQ(t.rest_uploads - uploads, frames[f].second ? 1u : 0u) << "frame " << f << ", " << path;
    uploads = t.rest_uploads;
  }
  EXPECT_EQ(fresh_backend.value().gpu()->timings().rest_kept, 0u);
}

}  // namespace
}  // namespace probedeform
