// `probedeform bench` (src/cli/bench/command.cpp): every cloud, the phases, the limits and
// the machine in --json and in the table, and one error line per bad option. Small clouds,
// one repeat: these test the report, not the speed.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::expect_one_error_line;
using testing::run;
using testing::scratch;

constexpr const char* kSmall = "bench --points 3000 --probes 8 --repeats 1";

nlohmann::json bench_json(const std::string& args, const std::filesystem::path& dir) {
  const auto r = run(std::string(kSmall) + " --json " + args, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

// Points per second is the points over the seconds, for every phase that took any.
void expect_rate(const nlohmann::json& timing, double points) {
  ASSERT_TRUE(timing.is_object()) << timing;
  const double seconds = timing["seconds"].get<double>();
  EXPECT_GT(seconds, 0.0);
  EXPECT_NEAR(timing["points_per_second"].get<double>(), points / seconds, 1e-9 * points / seconds);
}

TEST(Bench, JsonHasEveryPhaseTheLimitsAndTheMachine) {
  const auto dir = scratch("bench_json");
  const auto report = bench_json("--backend cpu", dir);
  EXPECT_EQ(report["backend"], "cpu");
  EXPECT_EQ(report["cloud"], "uniform");
  EXPECT_EQ(report["blend"], "lie");
  EXPECT_EQ(report["weights"], "inverse");
  EXPECT_EQ(report["points"], 3000);
  EXPECT_EQ(report["probes"], 8);
  EXPECT_EQ(report["io"], "ply");
  expect_rate(report, 3000.0);

  const auto& phases = report["phases"];
  for (const char* phase : {"weights", "dispatch", "deform", "io", "total"}) {
    SCOPED_TRACE(phase);
    expect_rate(phases[phase], 3000.0);
  }
  // The CPU reads the caller's doubles where they are: no copies to name.
  EXPECT_TRUE(phases["copy_in"].is_null());
  EXPECT_TRUE(phases["startup"].is_null());  // nothing to start on the CPU
  EXPECT_TRUE(phases["copy_out"].is_null());
  EXPECT_DOUBLE_EQ(phases["deform"]["seconds"].get<double>(), report["seconds"].get<double>());
  EXPECT_NEAR(phases["io"]["seconds"].get<double>(),
              phases["io"]["write_seconds"].get<double>() + phases["io"]["read_seconds"].get<double>(), 1e-12);
  // The total is the sum of its parts.
  EXPECT_NEAR(phases["total"]["seconds"].get<double>(),
              phases["weights"]["seconds"].get<double>() + phases["deform"]["seconds"].get<double>() +
                  phases["io"]["seconds"].get<double>(),
              1e-12);

  const auto& floor = report["limits"]["floor"];
  EXPECT_EQ(floor["points"], 3000);
  expect_rate(floor, 3000.0);
  // 48 bytes a point: three doubles read, three written.
  EXPECT_NEAR(floor["bytes_per_second"].get<double>(), 48.0 * floor["points_per_second"].get<double>(),
              1e-9 * floor["bytes_per_second"].get<double>());
  EXPECT_NEAR(floor["deform_over_floor"].get<double>(),
              report["seconds"].get<double>() / floor["seconds"].get<double>(), 1e-9);
  const auto& copy = report["limits"]["copy"];
  expect_rate(copy, copy["points"].get<double>());
  EXPECT_NEAR(copy["bytes_per_second"].get<double>(), 24.0 * copy["points_per_second"].get<double>(),
              1e-9 * copy["bytes_per_second"].get<double>());

  const auto& machine = report["machine"];
  EXPECT_FALSE(machine["cpu"].get<std::string>().empty());
  EXPECT_GE(machine["hardware_threads"].get<int>(), 1);
  EXPECT_GE(machine["tbb_concurrency"].get<int>(), 1);
  EXPECT_GT(machine["memory_bytes"].get<double>(), 0.0);
  EXPECT_FALSE(machine["build_type"].get<std::string>().empty());
  EXPECT_TRUE(machine["vulkan_device"].is_null());
}

TEST(Bench, EveryCloudAndFalloffRuns) {
  const auto dir = scratch("bench_clouds");
  for (const char* cloud : {"uniform", "sphere", "clustered"}) {
    for (const char* weights : {"inverse", "cutoff", "curve"}) {
      SCOPED_TRACE(std::string(cloud) + " " + weights);
      const auto report =
          bench_json(std::string("--backend cpu --io none --cloud ") + cloud + " --weights " + weights, dir);
      EXPECT_EQ(report["cloud"], cloud);
      EXPECT_EQ(report["weights"], weights);
      EXPECT_TRUE(report["phases"]["io"].is_null());
      expect_rate(report, 3000.0);
    }
  }
}

// About 8 probes reach a point whatever M: the radius shrinks as M^(-1/3).
TEST(Bench, ReachRadiusShrinksWithTheProbeCount) {
  const auto dir = scratch("bench_radius");
  const auto eight = bench_json("--backend cpu --io none --weights cutoff", dir);
  const auto r =
      run("bench --points 3000 --probes 64 --repeats 1 --json --backend cpu --io none --weights cutoff", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto many = nlohmann::json::parse(r.out);
  EXPECT_NEAR(many["reach_radius"].get<double>() / eight["reach_radius"].get<double>(), 0.5, 1e-12);
  // 8 probes in a box of volume 8: (4/3) π r³ = 8, the ball holds the box's volume.
  EXPECT_NEAR(eight["reach_radius"].get<double>(), std::cbrt(6.0 / 3.14159265358979323846), 1e-12);
}

TEST(Bench, VdbRoundTripIsTimed) {
  const auto dir = scratch("bench_vdb");
  const auto report = bench_json("--backend cpu --io vdb", dir);
  EXPECT_EQ(report["io"], "vdb");
  expect_rate(report["phases"]["io"], 3000.0);
}

TEST(Bench, TableNamesThePhasesTheLimitsAndTheMachine) {
  const auto dir = scratch("bench_table");
  const auto r = run(std::string(kSmall) + " --backend cpu --cloud clustered", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* text :
       {"3000 points (clustered cloud)", "machine: ", "hardware threads", "GiB", "backend: cpu", "weights", "copy-in",
        "dispatch", "copy-out", "deform call", "I/O (ply)", "total", "floor", "roofline", "GB/s"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << " in\n" << r.out;
  }
}

// On a Vulkan device the copies are phases of their own, and the device is named.
TEST(Bench, VulkanNamesTheDeviceAndTheCopies) {
  const auto dir = scratch("bench_vulkan");
  const auto r = run(std::string(kSmall) + " --json --backend vulkan --io none", dir);
  if (r.status != 0) GTEST_SKIP() << "no Vulkan device: " << r.err;
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_EQ(report["backend"], "vulkan");
  for (const char* phase : {"weights", "copy_in", "dispatch", "copy_out", "deform", "total"}) {
    SCOPED_TRACE(phase);
    expect_rate(report["phases"][phase], 3000.0);
  }
  EXPECT_FALSE(report["machine"]["vulkan_device"].get<std::string>().empty());
  EXPECT_TRUE(report["machine"]["vulkan_driver"].is_string());
  // Start-up, once for the run: instance, device and the one pipeline, which add up to it.
  const auto& startup = report["phases"]["startup"];
  EXPECT_EQ(startup["pipelines"], 1);
  EXPECT_GT(startup["pipeline_seconds"].get<double>(), 0.0);
  EXPECT_NEAR(startup["seconds"].get<double>(),
              startup["instance_seconds"].get<double>() + startup["device_seconds"].get<double>() +
                  startup["pipeline_seconds"].get<double>(),
              1e-9);
  // The device's own floor: the cloud fits one chunk, so all 3000 points.
  const auto& floor = report["limits"]["device_floor"];
  EXPECT_EQ(floor["points"], 3000);
  expect_rate(floor, 3000.0);
  EXPECT_NEAR(
      floor["dispatch_over_floor"].get<double>(),
      floor["points_per_second"].get<double>() / report["phases"]["dispatch"]["points_per_second"].get<double>(),
      1e-9 * floor["dispatch_over_floor"].get<double>());
}

TEST(Bench, EachBadOptionIsOneErrorLine) {
  const auto dir = scratch("bench_errors");
  expect_one_error_line(run("bench --cloud torus", dir), "--cloud");
  expect_one_error_line(run("bench --io tape", dir), "--io");
  expect_one_error_line(run("bench --blend nope", dir), "--blend");
  expect_one_error_line(run("bench --weights harmonic", dir), "--weights");
  expect_one_error_line(run("bench --points 0", dir), "--points");
  expect_one_error_line(run("bench --points many", dir), "--points");
  expect_one_error_line(run("bench --probes 0", dir), "--probes");
  expect_one_error_line(run("bench --repeats 0", dir), "--repeats");
  expect_one_error_line(run("bench --backend abacus", dir), "--backend");
  // A cloud larger than the machine's memory is refused before anything is allocated.
  expect_one_error_line(run("bench --points 100000000000000", dir), "--points");
}

}  // namespace
}  // namespace probedeform
