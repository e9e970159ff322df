// deform's farm options: --chunk, --chunk-size, --skip-existing and --manifest.
#include <gtest/gtest.h>

#include <string>

#include "cli/cli_support.hpp"
#include "cli/manifest.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

std::string frame_name(const std::string& stem, int frame) {
  char name[64];
  std::snprintf(name, sizeof name, "%s.%04d.ply", stem.c_str(), frame);
  return name;
}

// Five frames of the pillar in DIR/in, and the reference: all five deformed in one run, in DIR/ref.
fs::path sequence_dir(const std::string& name) {
  const fs::path dir = scratch(name);
  fs::create_directories(dir / "in");
  fs::create_directories(dir / "ref");
  fs::create_directories(dir / "out");
  for (int f = 1; f <= 5; ++f) fs::copy_file(asset("pillar.ply"), dir / "in" / frame_name("p", f));
  const auto r = run(std::string("deform ") + asset("rigs/pillar_twist.json") + " " + (dir / "in/p.####.ply").string() +
                         " -o " + (dir / "ref/p.####.ply").string() + " --frames 1-5 --backend cpu --quiet",
                     dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return dir;
}

testing::RunResult deform(const fs::path& dir, const std::string& extra) {
  return run(std::string("deform ") + asset("rigs/pillar_twist.json") + " " + (dir / "in/p.####.ply").string() +
                 " -o " + (dir / "out/p.####.ply").string() + " --frames 1-5 --backend cpu " + extra,
             dir);
}

// Which of frames 1-5 are in DIR/out, as a string of digits ("125").
std::string outputs(const fs::path& dir) {
  std::string frames;
  for (int f = 1; f <= 5; ++f) {
    if (fs::exists(dir / "out" / frame_name("p", f))) frames += std::to_string(f);
  }
  return frames;
}

bool same_as_reference(const fs::path& dir, int frame) {
  return read_file(dir / "out" / frame_name("p", frame)) == read_file(dir / "ref" / frame_name("p", frame));
}

// The two chunks of 1-5 are 1-2 and 3-5, and together the one run's frames, byte for byte.
TEST(FarmTask, ChunksDeformTheirFramesOnly) {
  const fs::path dir = sequence_dir("farm_task_chunks");
  auto r = deform(dir, "--chunk 0/2");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(outputs(dir), "12");
  r = deform(dir, "--chunk 1/2");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(outputs(dir), "12345");
  for (int f = 1; f <= 5; ++f) EXPECT_TRUE(same_as_reference(dir, f)) << "frame " << f;
}

TEST(FarmTask, ChunkSizeAndEmptyChunks) {
  const fs::path dir = sequence_dir("farm_task_chunk_size");
  auto r = deform(dir, "--chunk-size 2 --chunk 2");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(outputs(dir), "5");
  // Chunk 0 of 8 over 5 frames is empty: done, said, and its manifest written with no frame.
  r = deform(dir, "--chunk 0/8 --manifest " + (dir / "empty.json").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("no frames in this chunk"), std::string::npos) << r.err;
  EXPECT_EQ(outputs(dir), "5");
  const Manifest empty = load_manifest(dir / "empty.json");
  EXPECT_TRUE(empty.frames.empty());
  ASSERT_TRUE(empty.sequence.has_value());
  EXPECT_EQ(empty.sequence->last, 5);
}

TEST(FarmTask, BadChunksAreOneLine) {
  const fs::path dir = sequence_dir("farm_task_bad_chunks");
  expect_one_error_line(deform(dir, "--chunk 2/2"), "--chunk");  // 0-based: 2/2 does not exist
  expect_one_error_line(deform(dir, "--chunk 1"), "--chunk");
  expect_one_error_line(deform(dir, "--chunk-size 2"), "--chunk-size");
  expect_one_error_line(deform(dir, "--chunk 0/2 --chunk-size 2"), "--chunk-size");
  EXPECT_EQ(outputs(dir), "");
}

// Without a manifest, a complete output is one whose header reads (and, where its rows have a
// fixed size, whose length the header's): a whole but foreign file is left alone (the user said
// so), one cut inside its header is computed again. (The pillar has faces, rows of lists, so
// only its header can be checked.)
TEST(FarmTask, SkipExistingByHeader) {
  const fs::path dir = sequence_dir("farm_task_skip_header");
  ASSERT_EQ(deform(dir, "--quiet").status, 0);
  fs::copy_file(asset("pillar.ply"), dir / "out" / frame_name("p", 1), fs::copy_options::overwrite_existing);
  const std::string whole = read_file(dir / "ref" / frame_name("p", 3));
  write_text(dir / "out" / frame_name("p", 3), whole.substr(0, 40));
  fs::remove(dir / "out" / frame_name("p", 4));
  const auto r = deform(dir, "--skip-existing");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("3 of 5 frames already complete, left alone: 1-2, 5"), std::string::npos) << r.err;
  EXPECT_EQ(read_file(dir / "out" / frame_name("p", 1)), read_file(asset("pillar.ply")));  // left alone
  for (int f : {2, 3, 4, 5}) EXPECT_TRUE(same_as_reference(dir, f)) << "frame " << f;
}

// With a manifest, only a recorded output with its recorded checksum is complete.
TEST(FarmTask, SkipExistingByManifest) {
  const fs::path dir = sequence_dir("farm_task_skip_manifest");
  const std::string manifest = (dir / "task.json").string();
  auto r = deform(dir, "--chunk 0/1 --skip-existing --manifest " + manifest);
  ASSERT_EQ(r.status, 0) << r.err;
  const Manifest first = load_manifest(manifest);
  ASSERT_EQ(first.frames.size(), 5u);
  // Frame 2's output replaced by another whole file: its checksum is not the record's.
  fs::copy_file(asset("pillar.ply"), dir / "out" / frame_name("p", 2), fs::copy_options::overwrite_existing);
  r = deform(dir, "--chunk 0/1 --skip-existing --manifest " + manifest);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("4 of 5 frames already complete, left alone: 1, 3-5"), std::string::npos) << r.err;
  EXPECT_TRUE(same_as_reference(dir, 2));
  const Manifest second = load_manifest(manifest);
  ASSERT_EQ(second.frames.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    if (i == 1) {
      EXPECT_GT(second.frames[i].finished, first.frames[i].finished);
    } else {
      EXPECT_EQ(second.frames[i].finished, first.frames[i].finished) << "frame " << i + 1 << " was computed again";
    }
  }
  EXPECT_EQ(run("manifest check " + manifest, dir).status, 0);
}

TEST(FarmTask, ManifestRecordsEachFrame) {
  const fs::path dir = sequence_dir("farm_task_manifest");
  const std::string manifest = (dir / "task.json").string();
  const auto r = deform(dir, "--manifest " + manifest);
  ASSERT_EQ(r.status, 0) << r.err;
  const Manifest m = load_manifest(manifest);
  ASSERT_EQ(m.frames.size(), 5u);
  for (int f = 1; f <= 5; ++f) {
    const FrameRecord& record = m.frames[f - 1];
    EXPECT_EQ(record.frame, f);
    EXPECT_EQ(record.input.path, (dir / "in" / frame_name("p", f)).string());
    EXPECT_EQ(record.output.path, (dir / "out" / frame_name("p", f)).string());
    EXPECT_EQ(record.output.checksum, file_checksum(record.output.path));
    EXPECT_EQ(record.output.bytes, fs::file_size(record.output.path));
    EXPECT_EQ(record.input.checksum, file_checksum(asset("pillar.ply")));
    EXPECT_EQ(record.points, 986u);
    EXPECT_EQ(record.attributes, (std::vector<std::string>{"x", "y", "z", "stiffness"}));
    EXPECT_NE(record.backend.find("cpu"), std::string::npos) << record.backend;
    EXPECT_FALSE(record.machine.empty());
    EXPECT_LE(record.started, record.finished);
    EXPECT_GE(record.seconds, 0.0);
  }
  EXPECT_EQ(run("manifest check " + manifest, dir).status, 0);
}

// A frame that is not a point file stops its task before anything is written (exit 2), and the
// manifest says which frame, so that the check can.
TEST(FarmTask, BadFrameIsRecordedAsTheTasksFailure) {
  const fs::path dir = sequence_dir("farm_task_bad_frame");
  write_text(dir / "in" / frame_name("p", 4),
             "ply\nformat binary_little_endian 1.0\nelement vertex 9\nproperty float x\nend_header\n");
  const std::string manifest = (dir / "task.json").string();
  const auto r = deform(dir, "--chunk 1/2 --manifest " + manifest);
  expect_one_error_line(r, "p.0004.ply");
  EXPECT_EQ(outputs(dir), "");
  const Manifest m = load_manifest(manifest);
  ASSERT_EQ(m.failures.size(), 1u);
  EXPECT_EQ(m.failures[0].frame, 4);
  EXPECT_EQ(m.failures[0].status, 2);
  const auto check = run("manifest check " + manifest + " --frames 3-5", dir);
  expect_one_error_line(check, "frame 3: not recorded");
  const auto check4 = run("manifest check " + manifest + " --frames 4", dir);
  expect_one_error_line(check4, "frame 4: failed on ");
}

}  // namespace
}  // namespace probedeform
