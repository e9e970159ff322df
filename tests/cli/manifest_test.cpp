#include "cli/manifest.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "cli/manifest_command.hpp"
#include "cli/task_manifest.hpp"
#include "util/error.hpp"

namespace probedeform {
namespace {

using testing::expect_one_error_line;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

// A three-point ASCII PLY with an id, `shift` added to x so that frames differ.
std::string tiny_ply(int shift, bool with_id = true) {
  std::string text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  if (with_id) text += "property int id\n";
  text += "end_header\n";
  for (int i = 0; i < 3; ++i) {
    text += std::to_string(i + shift) + " 0 0" + (with_id ? " " + std::to_string(i) : "") + "\n";
  }
  return text;
}

// Frames first..last of in.NNNN.ply and out.NNNN.ply in `dir`, recorded as a task would.
Manifest recorded_sequence(const fs::path& dir, int first, int last) {
  Manifest manifest;
  manifest.sequence = ManifestSequence{first, last, 1, (dir / "in.####.ply").string(), (dir / "out.####.ply").string()};
  for (int f = first; f <= last; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "%04d.ply", f);
    write_text(dir / ("in." + std::string(name)), tiny_ply(f));
    write_text(dir / ("out." + std::string(name)), tiny_ply(f + 100));
    FrameRecord record =
        frame_record(f, (dir / ("in." + std::string(name))).string(), (dir / ("out." + std::string(name))).string(), 3,
                     {"x", "y", "z", "id"}, 0.5, "cpu", utc_timestamp());
    record.input = record_file(record.input.path);
    record.output = record_file(record.output.path);
    record.machine = "node1";
    record.finished = utc_timestamp();
    add_frame(manifest, record);
  }
  return manifest;
}

// A task's manifest: the records `indices` of `all`, of the same sequence.
Manifest task_of(const Manifest& all, const std::vector<std::size_t>& indices) {
  Manifest task;
  task.sequence = all.sequence;
  for (const std::size_t i : indices) task.frames.push_back(all.frames[i]);
  return task;
}

// The reference value of XXH3-64 for no input, from xxHash's own test vectors: a checksum
// that is not XXH3 (or not seeded 0) fails here.
TEST(Manifest, ChecksumIsXxh3OfTheBytes) {
  const fs::path dir = scratch("manifest_checksum");
  write_text(dir / "empty", "");
  EXPECT_EQ(file_checksum(dir / "empty"), "xxh3-64:2d06800538d394c2");
  write_text(dir / "a", "probedeform");
  write_text(dir / "b", "probedeforM");
  EXPECT_NE(file_checksum(dir / "a"), file_checksum(dir / "b"));
  EXPECT_EQ(record_file(dir / "a").bytes, 11u);
  EXPECT_THROW((void)file_checksum(dir / "missing"), IoError);
}

TEST(Manifest, SavedAndLoadedUnchanged) {
  const fs::path dir = scratch("manifest_round_trip");
  Manifest manifest = recorded_sequence(dir, 1, 2);
  add_failure(manifest, FrameFailure{3, "in.0003.ply", 2, "in.0003.ply: bad header", "node2", utc_timestamp()});
  save_manifest(dir / "m.json", manifest);
  const Manifest loaded = load_manifest(dir / "m.json");
  ASSERT_EQ(loaded.frames.size(), 2u);
  EXPECT_EQ(loaded.sequence, manifest.sequence);
  const FrameRecord& a = manifest.frames[1];
  const FrameRecord& b = loaded.frames[1];
  EXPECT_EQ(b.frame, a.frame);
  EXPECT_EQ(b.input.path, a.input.path);
  EXPECT_EQ(b.output.checksum, a.output.checksum);
  EXPECT_EQ(b.output.bytes, a.output.bytes);
  EXPECT_EQ(b.points, 3u);
  EXPECT_EQ(b.attributes, a.attributes);
  EXPECT_EQ(b.started, a.started);
  EXPECT_EQ(b.finished, a.finished);
  EXPECT_EQ(b.machine, "node1");
  ASSERT_EQ(loaded.failures.size(), 1u);
  EXPECT_EQ(loaded.failures[0].message, "in.0003.ply: bad header");
  EXPECT_EQ(loaded.failures[0].status, 2);
  // The atomic write leaves no temporary file beside it.
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 5u);  // 2 inputs, 2 outputs, m.json
}

TEST(Manifest, NotAManifestIsOneInputError) {
  const fs::path dir = scratch("manifest_foreign");
  write_text(dir / "x.json", "{\"frames\": []}");
  EXPECT_THROW((void)load_manifest(dir / "x.json"), InputError);
  write_text(dir / "y.json", "{\"probedeform_manifest\": 1, \"frames\": [{\"frame\": 1}], \"failures\": []}");
  EXPECT_THROW((void)load_manifest(dir / "y.json"), InputError);
}

// A frame recorded again (a re-run) replaces the old record and any failure of it; frames stay in order.
TEST(Manifest, AddFrameReplacesAndKeepsOrder) {
  const fs::path dir = scratch("manifest_add");
  Manifest manifest = recorded_sequence(dir, 1, 3);
  add_failure(manifest, FrameFailure{2, "in", 3, "disk full", "n", "t"});
  FrameRecord again = manifest.frames[1];
  again.finished = "later";
  add_frame(manifest, again);
  ASSERT_EQ(manifest.frames.size(), 3u);
  EXPECT_EQ(manifest.frames[0].frame, 1);
  EXPECT_EQ(manifest.frames[1].frame, 2);
  EXPECT_EQ(manifest.frames[1].finished, "later");
  EXPECT_EQ(manifest.frames[2].frame, 3);
  EXPECT_TRUE(manifest.failures.empty());
}

TEST(Manifest, MergeJoinsTasksAndKeepsTheLastRecordOfAFrame) {
  const fs::path dir = scratch("manifest_merge");
  const Manifest all = recorded_sequence(dir, 1, 4);
  Manifest a = task_of(all, {0, 1}), b = task_of(all, {2, 3});
  FrameRecord newer = all.frames[1];
  newer.finished = "9999-01-01T00:00:00.000Z";
  newer.machine = "node9";
  b.frames.insert(b.frames.begin(), newer);
  a.failures = {FrameFailure{2, "in", 3, "disk full", "node1", "t"}, FrameFailure{5, "in", 2, "bad", "node1", "t"}};
  const Manifest merged = merge_manifests({b, a}, {"b.json", "a.json"});
  ASSERT_EQ(merged.frames.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(merged.frames[i].frame, i + 1);
  EXPECT_EQ(merged.frames[1].machine, "node9");
  // The failure of frame 2 is stale (a task recorded it); that of frame 5 stands.
  ASSERT_EQ(merged.failures.size(), 1u);
  EXPECT_EQ(merged.failures[0].frame, 5);
  Manifest other = a;
  other.sequence->last = 48;
  try {
    (void)merge_manifests({a, other}, {"a.json", "other.json"});
    ADD_FAILURE() << "merged two jobs";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("other.json"), std::string::npos) << error.what();
  }
}

TEST(Manifest, CheckPassesAWholeSequence) {
  const fs::path dir = scratch("manifest_check_whole");
  const Manifest manifest = recorded_sequence(dir, 1, 4);
  EXPECT_EQ(check_manifest(manifest, std::nullopt), std::nullopt);
  EXPECT_EQ(check_manifest(manifest, std::vector<int>{2, 3}), std::nullopt);
  // A frame beyond the recorded ones is not whole.
  EXPECT_NE(check_manifest(manifest, std::vector<int>{4, 5}), std::nullopt);
}

// Each way a sequence can be incomplete names the frame, and counts the others.
TEST(Manifest, CheckNamesTheFirstFrameThatIsNotWhole) {
  const fs::path dir = scratch("manifest_check_broken");
  Manifest manifest = recorded_sequence(dir, 1, 6);
  const auto frames = manifest.frames;
  manifest.frames.erase(manifest.frames.begin() + 1);  // frame 2: no record
  write_text(frames[2].output.path, tiny_ply(999));    // frame 3: other bytes
  fs::remove(frames[3].output.path);                   // frame 4: gone
  manifest.frames[3].points = 4;                       // frame 5: claims another count
  manifest.frames[4].attributes.push_back("v");        // frame 6: claims an attribute
  const std::string problem = check_manifest(manifest, std::nullopt).value_or("");
  EXPECT_EQ(problem.rfind("frame 2: not recorded", 0), 0u) << problem;
  EXPECT_NE(problem.find("4 other frames incomplete"), std::string::npos) << problem;
  const auto only = [&](int f) { return check_manifest(manifest, std::vector<int>{f}).value_or(""); };
  EXPECT_EQ(only(1), "");
  EXPECT_NE(only(3).find(frames[2].output.path), std::string::npos) << only(3);
  EXPECT_EQ(only(3).rfind("frame 3: ", 0), 0u) << only(3);
  EXPECT_NE(only(4).find("missing"), std::string::npos) << only(4);
  EXPECT_NE(only(5).find("3 points, its input"), std::string::npos) << only(5);
  EXPECT_NE(only(6).find("lacks attribute 'v'"), std::string::npos) << only(6);
}

// Same size, other bytes: only the checksum can tell.
TEST(Manifest, CheckCatchesSameSizeOtherBytes) {
  const fs::path dir = scratch("manifest_check_checksum");
  Manifest manifest = recorded_sequence(dir, 1, 1);
  std::string bytes = read_file(manifest.frames[0].output.path);
  bytes[bytes.size() - 2] = bytes[bytes.size() - 2] == '0' ? '1' : '0';
  write_text(manifest.frames[0].output.path, bytes);
  const std::string problem = check_manifest(manifest, std::nullopt).value_or("");
  EXPECT_NE(problem.find("checksum"), std::string::npos) << problem;
}

TEST(Manifest, CheckReportsAFailedFrameWithItsMessage) {
  const fs::path dir = scratch("manifest_check_failed");
  Manifest manifest = recorded_sequence(dir, 1, 2);
  manifest.sequence->last = 3;
  add_failure(manifest, FrameFailure{3, "in.0003.ply", 2, "in.0003.ply: not a PLY file", "node7", "t"});
  const std::string problem = check_manifest(manifest, std::nullopt).value_or("");
  EXPECT_EQ(problem, "frame 3: failed on node7 (exit 2): in.0003.ply: not a PLY file");
}

// A task's manifest trusts a record only while its output is the file it recorded.
TEST(TaskManifest, CompleteRecordOnlyForTheRecordedBytes) {
  const fs::path dir = scratch("task_manifest_complete");
  const Manifest manifest = recorded_sequence(dir, 1, 2);
  save_manifest(dir / "task.json", manifest);
  const TaskManifest task(dir / "task.json", manifest.sequence);
  EXPECT_NE(task.complete_record(1, manifest.frames[0].output.path), nullptr);
  EXPECT_EQ(task.complete_record(1, manifest.frames[1].output.path), nullptr);  // another path
  EXPECT_EQ(task.complete_record(3, manifest.frames[0].output.path), nullptr);  // no record
  write_text(manifest.frames[1].output.path, tiny_ply(102 + 1));
  EXPECT_EQ(task.complete_record(2, manifest.frames[1].output.path), nullptr);  // changed
  // Another job's manifest is not this one's.
  ManifestSequence other = *manifest.sequence;
  other.step = 2;
  EXPECT_TRUE(TaskManifest(dir / "task.json", other).manifest().frames.empty());
}

TEST(ManifestCommand, MergeThenCheckOnTheCommandLine) {
  const fs::path dir = scratch("manifest_command");
  const Manifest all = recorded_sequence(dir, 1, 4);
  const Manifest a = task_of(all, {0, 1}), b = task_of(all, {2});
  save_manifest(dir / "a.json", a);
  save_manifest(dir / "b.json", b);
  const std::string merged = (dir / "merged.json").string();
  auto r = run("manifest merge " + merged + " " + (dir / "a.json").string() + " " + (dir / "b.json").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(load_manifest(merged).frames.size(), 3u);
  r = run("manifest check " + merged, dir);
  expect_one_error_line(r, "frame 4: not recorded");
  EXPECT_NE(r.err.find(merged), std::string::npos) << r.err;
  r = run("manifest check " + merged + " --frames 1-3", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("complete: 3 frames, 9 points"), std::string::npos) << r.out;
  r = run("manifest check " + merged + " --frames 1-4:3", dir);
  expect_one_error_line(r, "frame 4");
  // No manifest at all: the check's --frames still says what is missing.
  r = run("manifest merge " + (dir / "none.json").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run("manifest check " + (dir / "none.json").string() + " --frames 1-2", dir);
  expect_one_error_line(r, "frame 1: not recorded");
  EXPECT_NE(r.err.find("1 other frame incomplete"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace probedeform
