// `farm slurm`: the job scripts it writes, and what it refuses before writing any.
#include <gtest/gtest.h>

#include <string>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

// Four frames of a small cloud, in.0001.ply to in.0004.ply, and an out/ folder.
fs::path sequence_dir(const std::string& name) {
  const fs::path dir = scratch(name);
  for (int f = 1; f <= 4; ++f) fs::copy_file(asset("pillar.ply"), dir / ("in.000" + std::to_string(f) + ".ply"));
  fs::create_directories(dir / "out");
  return dir;
}

std::string farm(const fs::path& dir, const std::string& extra) {
  return "farm slurm " + asset("rigs/pillar_twist.json") + " " + (dir / "in.####.ply").string() + " -o " +
         (dir / "out/o.####.ply").string() + " " + extra;
}

TEST(FarmSlurm, WritesAnArrayOfChunkedSkippingTasksAndACheck) {
  const fs::path dir = sequence_dir("farm_scripts");
  const auto r = run(farm(dir, "--frames 1-4 --tasks 3 --partition short --cpus 2 --mem 4G"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string array = read_file(dir / "out/farm/array.sbatch");
  const std::string check = read_file(dir / "out/farm/check.sbatch");
  // Array ids 0 to N-1, each passed to --chunk as it is.
  EXPECT_NE(array.find("#SBATCH --array=0-2\n"), std::string::npos) << array;
  EXPECT_NE(array.find("--chunk \"$SLURM_ARRAY_TASK_ID/3\" --skip-existing --manifest"), std::string::npos) << array;
  EXPECT_NE(array.find("#SBATCH --partition=short\n"), std::string::npos) << array;
  EXPECT_NE(array.find("#SBATCH --cpus-per-task=2\n"), std::string::npos) << array;
  EXPECT_NE(array.find("#SBATCH --mem=4G\n"), std::string::npos) << array;
  EXPECT_NE(array.find(" deform "), std::string::npos) << array;
  EXPECT_NE(array.find("--frames '1-4'"), std::string::npos) << array;
  EXPECT_NE(check.find(" manifest merge "), std::string::npos) << check;
  EXPECT_NE(check.find(" manifest check "), std::string::npos) << check;
  EXPECT_NE(check.find("#SBATCH --partition=short\n"), std::string::npos) << check;
  // The check job runs the same executable that wrote it.
  EXPECT_NE(check.find(std::string("'") + PROBEDEFORM_EXE + "' manifest check"), std::string::npos) << check;
  EXPECT_TRUE(fs::is_directory(dir / "out/farm/manifests"));
  EXPECT_TRUE(fs::is_directory(dir / "out/farm/logs"));
  EXPECT_NE(r.out.find("sbatch --dependency=afterany:$jid"), std::string::npos) << r.out;
}

TEST(FarmSlurm, RefusesBeforeWritingAnything) {
  const fs::path dir = sequence_dir("farm_refusals");
  expect_one_error_line(run(farm(dir, "--frames 1-5 --tasks 2"), dir), "in.0005.ply");  // a frame missing
  expect_one_error_line(run(farm(dir, "--frames 4-1 --tasks 2"), dir), "--frames");
  expect_one_error_line(run(farm(dir, "--frames 1-4 --tasks 0"), dir), "--tasks");
  const auto single = run("farm slurm " + asset("rigs/pillar_twist.json") + " " + asset("pillar.ply") + " -o " +
                              (dir / "out/o.####.ply").string() + " --frames 1-4 --tasks 2",
                          dir);
  expect_one_error_line(single, "sequence");
  EXPECT_FALSE(fs::exists(dir / "out/farm"));
}

// Where there is no Slurm, --submit is a fault of the environment (3), not of the request.
TEST(FarmSlurm, SubmitWithoutSbatchIsAnEnvironmentFault) {
  const fs::path dir = sequence_dir("farm_no_sbatch");
  const auto r = run(farm(dir, "--frames 1-4 --tasks 2 --submit"), dir, "PATH=/nonexistent");
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("sbatch"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace probedeform
