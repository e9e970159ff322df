// What `deform --stats` and `--json` say of the Vulkan backend's run (src/cli/run_stats.hpp,
// run_summary.hpp): where each chunk's shader read the probe records.
#include "cli/run_stats.hpp"

#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

namespace fs = std::filesystem;
using testing::asset;
using testing::run;
using testing::scratch;

TEST(GpuStatsLine, SaysWhereTheChunksReadTheirProbeRecords) {
  gpu::GpuTimings timings;
  timings.chunks = 10;
  timings.rest_uploads = 1;
  timings.rest_kept = 9;
  timings.uniform_chunks = 6;
  timings.texel_chunks = 3;  // the tenth read the storage buffer
  timings.dispatch = 0.25;
  EXPECT_EQ(timings.storage_chunks(), 1u);
  EXPECT_EQ(gpu_stats_line(timings),
            "probedeform: stats: vulkan: rest positions sent with 1 of 10 chunks (9 found on the device), probe "
            "records read from the uniform block by 6, the storage buffer by 1, texel views by 3, upload 0.000 s, "
            "dispatch 0.250 s, download 0.000 s");
}

// PROBEDEFORM_GPU_PROBE_RECORDS forces the uniform block or the storage buffer for every
// chunk (the tentacle's two probes fit the block): --json and --stats count them there.
TEST(GpuStatsLine, CountsTheChunksOfTheProbeRecordsForcedByTheEnvironment) {
  const fs::path dir = scratch("gpu_stats_probe_records");
  if (!testing::have_vulkan(dir)) GTEST_SKIP() << "no Vulkan device on this machine";
  constexpr int kFrames = 3;
  for (const std::string read : {"uniform", "storage"}) {
    const testing::RunResult r =
        run("deform " + asset("rigs/tentacle_swirl.json") + " " + asset("tentacle.ply") + " -o " +
                (dir / (read + ".####.ply")).string() + " --frames 1-3 --backend vulkan --json --stats",
            dir, "PROBEDEFORM_GPU_PROBE_RECORDS=" + read);
    ASSERT_EQ(r.status, 0) << r.err;
    const nlohmann::json gpu = nlohmann::json::parse(r.out)["gpu"];
    ASSERT_TRUE(gpu.is_object()) << r.out;
    EXPECT_EQ(gpu["chunks"], kFrames) << read;
    EXPECT_EQ(gpu["uniform_chunks"], read == "uniform" ? kFrames : 0) << read;
    EXPECT_EQ(gpu["storage_chunks"], read == "storage" ? kFrames : 0) << read;
    EXPECT_EQ(gpu["texel_chunks"], 0) << read;
    const std::string counts = read == "uniform" ? "uniform block by 3, the storage buffer by 0, texel views by 0"
                                                 : "uniform block by 0, the storage buffer by 3, texel views by 0";
    EXPECT_NE(r.err.find("probe records read from the " + counts), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace probedeform
