// A sequence of one input on the Vulkan backend (pipeline/file_deformer.hpp, KeptInput):
// the rest positions and mask go to the device once and stay there, and the frames come
// out byte for byte as when every frame sends them again.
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

namespace probedeform {
namespace {

namespace fs = std::filesystem;
using testing::asset;
using testing::have_vulkan;
using testing::read_file;
using testing::run;
using testing::scratch;

constexpr int kFrames = 6;

std::string frames_args(const std::string& input, const fs::path& output, const std::string& backend = "vulkan") {
  return "deform " + asset("rigs/tentacle_swirl.json") + " " + input + " -o " + output.string() + " --frames 1-" +
         std::to_string(kFrames) + " --backend " + backend + " --json --stats";
}

TEST(VulkanSequence, OneInputGoesToTheDeviceOnceAndGivesTheFramesOfEveryFrameSendingIt) {
  const fs::path dir = scratch("kept_input_cli");
  if (!have_vulkan(dir)) GTEST_SKIP() << "no Vulkan device on this machine";
  // The per-frame path: a file of its own for every frame (the same bytes), which the
  // sequence cannot take for one input.
  for (int f = 1; f <= kFrames; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "in.%04d.ply", f);
    fs::copy_file(asset("tentacle.ply"), dir / name);
  }
  const testing::RunResult kept = run(frames_args(asset("tentacle.ply"), dir / "kept.####.ply"), dir);
  ASSERT_EQ(kept.status, 0) << kept.err;
  const testing::RunResult each = run(frames_args((dir / "in.####.ply").string(), dir / "each.####.ply"), dir);
  ASSERT_EQ(each.status, 0) << each.err;

  const auto kept_report = nlohmann::json::parse(kept.out), each_report = nlohmann::json::parse(each.out);
  ASSERT_TRUE(kept_report["gpu"].is_object()) << kept.out;
  // The tentacle is one chunk a frame: its rest positions went up with the first only.
  EXPECT_EQ(kept_report["gpu"]["chunks"], kFrames);
  EXPECT_EQ(kept_report["gpu"]["rest_uploads"], 1);
  EXPECT_EQ(kept_report["gpu"]["rest_kept"], kFrames - 1);
  EXPECT_EQ(each_report["gpu"]["rest_uploads"], kFrames);
  EXPECT_EQ(each_report["gpu"]["rest_kept"], 0);
  EXPECT_NE(kept.err.find("probedeform: stats: vulkan: rest positions sent with 1 of 6 chunks (5 found on the device)"),
            std::string::npos)
      << kept.err;

  std::string first;
  for (int f = 1; f <= kFrames; ++f) {
    char kept_name[32], each_name[32];
    std::snprintf(kept_name, sizeof kept_name, "kept.%04d.ply", f);
    std::snprintf(each_name, sizeof each_name, "each.%04d.ply", f);
    const std::string bytes = read_file(dir / kept_name);
    ASSERT_FALSE(bytes.empty()) << kept_name;
    EXPECT_EQ(bytes, read_file(dir / each_name)) << "frame " << f;
    if (f == 1) first = bytes;
  }
  // The rig moves: the frames differ, so equal bytes say something.
  EXPECT_NE(read_file(dir / "kept.0006.ply"), first);
}

TEST(VulkanSequence, NotAVulkanRunHasNoGpuReport) {
  const fs::path dir = scratch("kept_input_cpu");
  const testing::RunResult r = run(frames_args(asset("tentacle.ply"), dir / "o.####.ply", "cpu"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["gpu"].is_null()) << r.out;
  EXPECT_EQ(r.err.find("stats: vulkan"), std::string::npos) << r.err;
}

// A cloud of `n` points on a line through the probe's reach, moved by `shift`, with mask m.
void write_cloud(const fs::path& path, std::size_t n, double shift, double mask) {
  std::ostringstream text;
  text << "ply\nformat ascii 1.0\nelement vertex " << n
       << "\nproperty double x\nproperty double y\nproperty double z\nproperty double m\nend_header\n";
  text.precision(17);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(n);
    text << 2.0 * t - 1.0 + shift << ' ' << 0.3 * t << ' ' << 0.5 - t << ' ' << mask * t << '\n';
  }
  testing::write_text(path, text.str());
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
  write_cloud(dir / "a.ply", kPoints, 0.0, 1.0);
  write_cloud(dir / "b.ply", kPoints, 0.01, 1.0);     // moved
  write_cloud(dir / "c.ply", kPoints, 0.01, 0.5);     // b's positions, another mask
  write_cloud(dir / "d.ply", kPoints + 1, 0.0, 1.0);  // a point more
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
