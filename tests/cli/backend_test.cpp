// The backends from the command line (src/pipeline/backend.cpp, devices_command.cpp): auto by
// default (a Vulkan GPU, else simd), --check, --device and `devices`.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::expect_only;
using testing::have_vulkan;
using testing::read_file;
using testing::run;
using testing::scratch;
namespace fs = std::filesystem;

// The Vulkan loader finds no driver when pointed at a manifest that does not exist: this
// machine then has no Vulkan device, whatever is installed.
constexpr const char* kNoVulkan = "VK_ICD_FILENAMES=/nonexistent/icd.json VK_DRIVER_FILES=/nonexistent/icd.json";

std::string deform_args(const std::string& rig, const std::string& input, const fs::path& output) {
  return "deform " + asset("rigs/" + rig) + " " + asset(input) + " -o " + output.string();
}

TEST(Devices, ListsEveryDeviceAndExitsZero) {
  const fs::path dir = scratch("devices");
  const auto text = run("devices", dir);
  EXPECT_EQ(text.status, 0) << text.err;
  EXPECT_FALSE(text.out.empty());
  const auto json = run("devices --json", dir);
  ASSERT_EQ(json.status, 0) << json.err;
  const auto report = nlohmann::json::parse(json.out);
  for (const auto& device : report["devices"]) {
    // Every device passed over says why; the usable ones do not need to.
    EXPECT_EQ(device["usable"].get<bool>(), device["reason"].get<std::string>().empty()) << device.dump();
  }
  // With no driver there is nothing to list, and that is an answer, not an error.
  const auto none = run("devices --json", dir, kNoVulkan);
  EXPECT_EQ(none.status, 0) << none.err;
  const auto empty = nlohmann::json::parse(none.out);
  EXPECT_TRUE(empty["devices"].empty());
  EXPECT_TRUE(empty.contains("error"));
}

// auto, the default: with no Vulkan device, or only a CPU one (lavapipe), it says so once
// and runs on simd, with simd's bytes; the note follows the file's plan, so that a refused
// file prints its one error line alone.
TEST(Backend, AutoChoosesSimdWithoutAGpuAndSaysSoOnce) {
  const fs::path dir = scratch("fallback");
  for (const std::string& environment : {std::string(kNoVulkan), std::string()}) {
    SCOPED_TRACE(environment);
    const auto automatic = run(deform_args("particles_six.json", "particles.ply", dir / "auto.ply"), dir, environment);
    ASSERT_EQ(automatic.status, 0) << automatic.err;
    const std::string note = "probedeform: backend: ";
    const auto first = automatic.err.find(note);
    ASSERT_NE(first, std::string::npos) << automatic.err;
    EXPECT_EQ(automatic.err.find(note, first + 1), std::string::npos) << automatic.err;
    if (automatic.err.find("chosen by auto: a Vulkan GPU") != std::string::npos) continue;  // a real GPU here
    EXPECT_NE(automatic.err.find("backend: simd"), std::string::npos) << automatic.err;
    const auto simd =
        run(deform_args("particles_six.json", "particles.ply", dir / "simd.ply") + " --backend simd", dir);
    ASSERT_EQ(simd.status, 0) << simd.err;
    EXPECT_TRUE(read_file(dir / "auto.ply") == read_file(dir / "simd.ply"));
  }
  expect_one_error_line(
      run(deform_args("plate_bend.json", "plate.ply", dir / "o.ply") + " --vector nope", dir, kNoVulkan), "nope");
}

// Asked for by name, a missing Vulkan device is an error: exit 2, one line, no output.
TEST(Backend, ExplicitVulkanWithoutDeviceIsAnError) {
  const fs::path dir = scratch("explicit");
  expect_one_error_line(
      run(deform_args("plate_bend.json", "plate.ply", dir / "o.ply") + " --backend vulkan", dir, kNoVulkan),
      "--backend vulkan");
  expect_one_error_line(
      run(deform_args("plate_bend.json", "plate.ply", dir / "o.ply") + " --backend cpu --check", dir, kNoVulkan),
      "--check");
  expect_one_error_line(run(deform_args("plate_bend.json", "plate.ply", dir / "o.ply") + " --device no-such-gpu", dir),
                        "--device no-such-gpu");
  expect_one_error_line(
      run(deform_args("plate_bend.json", "plate.ply", dir / "o.ply") + " --backend cpu --device 0", dir), "--device");
  expect_only(dir, 0);
}

// --check deforms on both backends: on the assets they agree to 1e-5 of the diagonal.
TEST(Backend, CheckPassesOnTheAssets) {
  const fs::path dir = scratch("check");
  if (!have_vulkan(dir)) GTEST_SKIP() << "no Vulkan device on this machine";
  for (const auto& [rig, input] :
       {std::pair{"particles_six.json", "particles.ply"}, std::pair{"plate_bend.json", "plate.ply"},
        std::pair{"sphere_squash.json", "sphere.xyz"}}) {
    const auto r =
        run(deform_args(rig, input, dir / (std::string("out.") + fs::path(input).extension().string().substr(1))) +
                " --check",
            dir);
    EXPECT_EQ(r.status, 0) << rig << ": " << r.err;
    EXPECT_NE(r.err.find("check passed"), std::string::npos) << r.err;
  }
  const auto sequence = run("deform " + asset("rigs/tentacle_swirl.json") + " " + asset("tentacle.ply") + " -o " +
                                (dir / "t.####.ply").string() + " --frames 46-48 --check",
                            dir);
  EXPECT_EQ(sequence.status, 0) << sequence.err;
}

// The Vulkan output and the CPU reference, compared by `compare` (matched by id).
TEST(Backend, VulkanOutputMatchesTheCpuUnderCompare) {
  const fs::path dir = scratch("vulkan_vs_cpu");
  if (!have_vulkan(dir)) GTEST_SKIP() << "no Vulkan device on this machine";
  ASSERT_EQ(
      run(deform_args("particles_six.json", "particles.ply", dir / "gpu.ply") + " --backend vulkan --device 0", dir)
          .status,
      0);
  ASSERT_EQ(run(deform_args("particles_six.json", "particles.ply", dir / "cpu.ply") + " --backend cpu", dir).status, 0);
  const auto r = run("compare " + (dir / "cpu.ply").string() + " " + (dir / "gpu.ply").string() + " --json", dir);
  EXPECT_EQ(r.status, 0) << r.out;
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_GT(report["position"]["max"].get<double>(), 0.0);  // float32: not the same bits
}

}  // namespace
}  // namespace probedeform
