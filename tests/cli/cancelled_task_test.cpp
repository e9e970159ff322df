// A farm task stopped by SIGTERM (scancel, a time limit, pre-emption) mid-sequence: it exits
// 143, leaves no temporary file, and its manifest records the frames it was working on as
// cancelled (neither done nor silently absent), so that the check names them and the task,
// run again with --skip-existing, redoes exactly those and the frames it had not reached.
#include <signal.h>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli_support.hpp"
#include "cli/manifest.hpp"
#include "util/error.hpp"

namespace probedeform {
namespace {

using testing::read_file;
using testing::run;
using testing::scratch;
using testing::spawn_quiet;
using testing::write_text;
namespace fs = std::filesystem;

constexpr const char* kRig = R"({"version": 1, "probes": [{"name": "p", "radius": 2,
  "rest": {"position": [0, 0, 0]},
  "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 30}, "translate": [0.5, 0, 0]}}]})";
constexpr int kFrames = 6;

// A binary PLY of `n` points on a spiral (x y z float), turned a little more each frame.
void write_points_ply(const fs::path& path, std::size_t n, int frame) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << n
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(n), a = 40 * t + 0.1 * frame;
    const float xyz[3] = {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)),
                          static_cast<float>(2 * t - 1)};
    out.write(reinterpret_cast<const char*>(xyz), sizeof xyz);
  }
}

std::string frame_name(const char* folder, int frame) {
  char name[64];
  std::snprintf(name, sizeof name, "%s/c.%04d.ply", folder, frame);
  return name;
}

std::vector<std::string> deform_arguments(const fs::path& dir, const std::string& output_folder) {
  return {PROBEDEFORM_EXE,
          "deform",
          (dir / "rig.json").string(),
          (dir / "in/c.####.ply").string(),
          "-o",
          (dir / output_folder / "c.####.ply").string(),
          "--frames",
          "1-" + std::to_string(kFrames),
          "--backend",
          "cpu",
          "--quiet"};
}

int run_to_end(const std::vector<std::string>& arguments) {
  const pid_t child = spawn_quiet(arguments);
  int status = 0;
  if (child <= 0 || ::waitpid(child, &status, 0) != child) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The records in `manifest` once it holds at least one, polling while `child` runs.
bool wait_for_a_record(const fs::path& manifest, pid_t child) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(child, nullptr, WNOHANG) != 0) return false;  // it ended (or is not ours)
    try {
      if (fs::exists(manifest) && !load_manifest(manifest).frames.empty()) return true;
    } catch (const Error&) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

std::size_t temporaries(const fs::path& folder) {
  std::size_t count = 0;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().filename().string().find(".probedeform-") != std::string::npos) ++count;
  }
  return count;
}

TEST(CancelledTask, SigtermRecordsTheFramesInProgressAndTheRetryRedoesThem) {
  const fs::path dir = scratch("cancelled_task");
  for (const char* folder : {"in", "ref", "out", "farm"}) fs::create_directories(dir / folder);
  write_text(dir / "rig.json", kRig);
  for (int f = 1; f <= kFrames; ++f) write_points_ply(dir / frame_name("in", f), 200000, f);
  ASSERT_EQ(run_to_end(deform_arguments(dir, "ref")), 0);

  const fs::path manifest = dir / "farm/task-0.json";
  std::vector<std::string> task = deform_arguments(dir, "out");
  for (const char* a : {"--chunk", "0/1", "--skip-existing", "--manifest"}) task.push_back(a);
  task.push_back(manifest.string());
  const pid_t child = spawn_quiet(task);
  ASSERT_GT(child, 0);  // never kill(-1, ...): that signals every process of the user
  // Once frame 1 is recorded the next is being deformed (it starts before the previous one is
  // recorded), until the last is recorded.
  ASSERT_TRUE(wait_for_a_record(manifest, child)) << "the task ended before it recorded a frame";
  ::kill(child, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 143) << "the task ended before the signal: make its frames bigger";

  EXPECT_EQ(temporaries(dir / "out"), 0u);
  EXPECT_EQ(temporaries(dir / "farm"), 0u);
  const Manifest stopped = load_manifest(manifest);
  ASSERT_FALSE(stopped.frames.empty());
  ASSERT_FALSE(stopped.failures.empty()) << read_file(manifest);
  std::vector<int> done, cancelled;
  for (const FrameRecord& r : stopped.frames) {
    done.push_back(static_cast<int>(r.frame));
    EXPECT_EQ(read_file(r.output.path), read_file(dir / frame_name("ref", static_cast<int>(r.frame))));
  }
  for (const FrameFailure& f : stopped.failures) {
    cancelled.push_back(static_cast<int>(f.frame));
    EXPECT_EQ(f.status, 143);
    EXPECT_NE(f.message.find("cancelled by SIGTERM"), std::string::npos) << f.message;
    EXPECT_EQ(find_frame(stopped, f.frame), nullptr) << "frame " << f.frame << " both done and cancelled";
    // Its output is absent, or (stopped between its rename and its record) whole.
    const fs::path output = dir / frame_name("out", static_cast<int>(f.frame));
    if (fs::exists(output)) {
      EXPECT_EQ(read_file(output), read_file(dir / frame_name("ref", static_cast<int>(f.frame))));
    }
  }
  // The frames in progress are those right after the last one done (one being deformed, at
  // most one more being written).
  EXPECT_LE(cancelled.size(), 2u);
  EXPECT_EQ(cancelled.front(), done.back() + 1);
  const auto check = run("manifest check " + manifest.string(), dir);
  EXPECT_EQ(check.status, 2);
  EXPECT_NE(check.err.find("frame " + std::to_string(cancelled.front()) + ": cancelled on "), std::string::npos)
      << check.err;
  EXPECT_NE(check.err.find("(exit 143)"), std::string::npos) << check.err;

  // The re-queued task: the frames done are left alone (their records unchanged), the others
  // computed, and the sequence whole.
  ASSERT_EQ(run_to_end(task), 0);
  const Manifest again = load_manifest(manifest);
  EXPECT_TRUE(again.failures.empty());
  ASSERT_EQ(again.frames.size(), static_cast<std::size_t>(kFrames));
  for (const FrameRecord& r : again.frames) {
    const FrameRecord* before = find_frame(stopped, r.frame);
    if (before) {
      EXPECT_EQ(r.finished, before->finished) << "frame " << r.frame << " was computed again";
    } else {
      EXPECT_GT(r.started, stopped.frames.back().finished) << "frame " << r.frame;
    }
    EXPECT_EQ(read_file(r.output.path), read_file(dir / frame_name("ref", static_cast<int>(r.frame))));
  }
  EXPECT_EQ(run("manifest check " + manifest.string(), dir).status, 0);
}

}  // namespace
}  // namespace probedeform
