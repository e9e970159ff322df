// Frames split into parts ('*' in the file name): each part a job of its own, chunked, skipped,
// recorded and checked on its own, and frames with different parts refused before any work.
#include "cli/frame_parts.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "cli/manifest.hpp"
#include "util/error.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

const std::vector<std::string> kParts = {"0", "1", "2", "10"};

std::string part_name(const std::string& stem, int frame, const std::string& part) {
  char name[64];
  std::snprintf(name, sizeof name, "%s.%04d.part%s.ply", stem.c_str(), frame, part.c_str());
  return name;
}

// A small ASCII PLY whose points say which frame and part it is, so that parts mixed up show.
std::string part_ply(int frame, std::size_t part) {
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property int id\nend_header\n";
  for (int i = 0; i < 4; ++i) {
    text += std::to_string(0.1 * i + 0.01 * frame) + " " + std::to_string(0.2 * static_cast<double>(part)) + " 0.5 " +
            std::to_string(i) + "\n";
  }
  return text;
}

// Frames 1-3 in DIR/in, each in parts 0, 1, 2 and 10, and the reference in DIR/ref: the whole
// split sequence deformed in one run.
fs::path split_dir(const std::string& name) {
  const fs::path dir = scratch(name);
  for (const char* sub : {"in", "ref", "out"}) fs::create_directories(dir / sub);
  for (int f = 1; f <= 3; ++f) {
    for (std::size_t k = 0; k < kParts.size(); ++k)
      write_text(dir / "in" / part_name("p", f, kParts[k]), part_ply(f, k));
  }
  const auto r = run("deform " + asset("rigs/pillar_twist.json") + " '" + (dir / "in/p.####.part*.ply").string() +
                         "' -o '" + (dir / "ref/p.####.part*.ply").string() + "' --frames 1-3 --backend cpu --quiet",
                     dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return dir;
}

testing::RunResult deform(const fs::path& dir, const std::string& extra) {
  return run("deform " + asset("rigs/pillar_twist.json") + " '" + (dir / "in/p.####.part*.ply").string() + "' -o '" +
                 (dir / "out/p.####.part*.ply").string() + "' --frames 1-3 --backend cpu --quiet " + extra,
             dir);
}

// The outputs in DIR/out, as "frame.part" names in natural order ("1.0 1.1 1.2 1.10 2.0 ...").
std::string outputs(const fs::path& dir) {
  std::string list;
  for (int f = 1; f <= 3; ++f) {
    for (const std::string& part : kParts) {
      if (fs::exists(dir / "out" / part_name("p", f, part))) {
        list += (list.empty() ? "" : " ") + std::to_string(f) + "." + part;
      }
    }
  }
  return list;
}

bool same_as_reference(const fs::path& dir, int frame, const std::string& part) {
  return read_file(dir / "out" / part_name("p", frame, part)) == read_file(dir / "ref" / part_name("p", frame, part));
}

TEST(FrameParts, NaturalOrder) {
  EXPECT_TRUE(natural_less("part2", "part10"));
  EXPECT_FALSE(natural_less("part10", "part2"));
  EXPECT_TRUE(natural_less("a", "b"));
  EXPECT_TRUE(natural_less("a", "a1"));
  EXPECT_FALSE(natural_less("x", "x"));
  EXPECT_TRUE(natural_less("1", "01"));  // equal numbers: an order all the same, and a strict one
  EXPECT_FALSE(natural_less("01", "1"));
  EXPECT_TRUE(natural_less("wedge_a", "wedge_b"));
}

TEST(FrameParts, AFrameIsTheFilesItsNameMatches) {
  const fs::path dir = scratch("frame_parts_match");
  for (const char* name : {"c.0001.part10.ply", "c.0001.part2.ply", "c.0001.partA.ply", "c.0001.part.ply",
                           "c.0001.part3.ply.tmp", "c.0002.part1.ply", "c.00010.part1.ply"}) {
    write_text(dir / name, "x");
  }
  fs::create_directories(dir / "c.0001.partdir.ply");  // a folder is not a part
  const FramePattern pattern((dir / "c.####.part*.ply").string());
  EXPECT_TRUE(pattern.has_part());
  EXPECT_EQ(frame_parts(pattern, 1), (std::vector<std::string>{"2", "10", "A"}));
  EXPECT_EQ(frame_parts(pattern, 2), (std::vector<std::string>{"1"}));
  EXPECT_TRUE(frame_parts(pattern, 3).empty());
  EXPECT_EQ(pattern.path_for(1, "7"), (dir / "c.0001.part7.ply").string());
  EXPECT_EQ(pattern.path_for(1), (dir / "c.0001.part*.ply").string());
  EXPECT_THROW(FramePattern("c.####.*.part*.ply"), InputError);  // one '*' only
  EXPECT_FALSE(FramePattern("in*/c.####.ply").has_part());       // a folder's '*' is its name
}

TEST(FrameParts, FramesMustHaveTheSameParts) {
  const fs::path dir = scratch("frame_parts_common");
  for (const char* name : {"c.0001.part0.ply", "c.0001.part1.ply", "c.0002.part0.ply", "c.0002.part1.ply",
                           "c.0003.part0.ply", "c.0004.part0.ply", "c.0004.part1.ply", "c.0004.part2.ply"}) {
    write_text(dir / name, "x");
  }
  const FramePattern pattern((dir / "c.####.part*.ply").string());
  EXPECT_EQ(common_parts(pattern, {1, 2}), (std::vector<std::string>{"0", "1"}));
  try {
    common_parts(pattern, {1, 2, 3});
    ADD_FAILURE() << "frame 3 lacks part 1";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3 has no part '1'"), std::string::npos) << e.what();
  }
  try {
    common_parts(pattern, {1, 4});
    ADD_FAILURE() << "frame 4 has a part 2 more";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 4 has a part '2'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(common_parts(pattern, {1, 5}), IoError);  // no part at all: a missing frame
}

// The 12 parts of frames 1-3 in 3 chunks of 4 parts each (not of frames): chunk 1 is frame 2's
// parts, and the three chunks together give each part as deforming it alone does.
TEST(FrameParts, ChunksSplitThePartsAndOutputsKeepThePartName) {
  const fs::path dir = split_dir("frame_parts_chunks");
  auto r = deform(dir, "--chunk 1/3");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(outputs(dir), "2.0 2.1 2.2 2.10");
  r = deform(dir, "--chunk-size 5 --chunk 0");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(outputs(dir), "1.0 1.1 1.2 1.10 2.0 2.1 2.2 2.10");
  r = deform(dir, "--chunk 2/3");
  ASSERT_EQ(r.status, 0) << r.err;
  for (int f = 1; f <= 3; ++f) {
    for (const std::string& part : kParts) EXPECT_TRUE(same_as_reference(dir, f, part)) << f << "." << part;
  }
  // And a part is what deforming its file alone, at its frame, gives.
  const fs::path alone = dir / "alone.ply";
  r = run("deform " + asset("rigs/pillar_twist.json") + " " + (dir / "in" / part_name("p", 2, "10")).string() + " -o " +
              alone.string() + " --frame 2 --backend cpu --quiet",
          dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_file(alone), read_file(dir / "out" / part_name("p", 2, "10")));
  EXPECT_NE(read_file(alone), read_file(dir / "out" / part_name("p", 2, "2")));
}

// A part missing from one frame, or '*' in one path only: one line, exit 2, nothing written.
TEST(FrameParts, InconsistentPartsAreRefusedBeforeAnyWork) {
  const fs::path dir = split_dir("frame_parts_refused");
  fs::remove(dir / "in" / part_name("p", 3, "2"));
  expect_one_error_line(deform(dir, ""), "frame 3 has no part '2'");
  expect_one_error_line(deform(dir, "--chunk 0/3"), "frame 3 has no part '2'");  // every task sees it
  EXPECT_EQ(outputs(dir), "");
  const auto one_sided =
      run("deform " + asset("rigs/pillar_twist.json") + " '" + (dir / "in/p.####.part*.ply").string() + "' -o " +
              (dir / "out/p.####.ply").string() + " --frames 1-2 --backend cpu",
          dir);
  expect_one_error_line(one_sided, "needs a '*' where the part goes");
  const auto other_side = run("deform " + asset("rigs/pillar_twist.json") + " " + asset("pillar.ply") + " -o '" +
                                  (dir / "out/q.part*.ply").string() + "' --backend cpu",
                              dir);
  expect_one_error_line(other_side, "'*' stands for the part");
  EXPECT_EQ(outputs(dir), "");
}

// The manifest knows the job's parts: a frame is complete only when every part is, the check
// names the frame and the part, and --skip-existing redoes only the parts that are missing or bad.
TEST(FrameParts, ManifestCheckNamesThePartAndSkipRedoesOnlyIt) {
  const fs::path dir = split_dir("frame_parts_manifest");
  const fs::path farm = dir / "farm";
  fs::create_directories(farm);
  for (int task = 0; task < 2; ++task) {
    const auto r = deform(dir, "--chunk " + std::to_string(task) + "/2 --skip-existing --manifest " +
                                   (farm / ("task-" + std::to_string(task) + ".json")).string());
    ASSERT_EQ(r.status, 0) << r.err;
  }
  const std::string merged = (farm / "manifest.json").string();
  const std::string merge =
      "manifest merge " + merged + " " + (farm / "task-0.json").string() + " " + (farm / "task-1.json").string();
  ASSERT_EQ(run(merge, dir).status, 0);
  const Manifest m = load_manifest(merged);
  ASSERT_TRUE(m.sequence.has_value());
  EXPECT_EQ(m.sequence->parts, kParts);
  ASSERT_EQ(m.frames.size(), 12u);
  EXPECT_EQ(m.frames[3].frame, 1);
  EXPECT_EQ(m.frames[3].part, "10");  // natural order within a frame
  EXPECT_EQ(m.frames[3].output.path, (dir / "out" / part_name("p", 1, "10")).string());
  const auto whole = run("manifest check " + merged, dir);
  ASSERT_EQ(whole.status, 0) << whole.err;
  EXPECT_NE(whole.out.find("complete: 3 frames (12 parts)"), std::string::npos) << whole.out;

  // Part 1 of frame 2 (in task 0's chunk: 1.0 to 2.1) and part 1 of frame 3 (task 1's: 2.2 to
  // 3.10) gone, part 0 of frame 3 another file: each named by frame and part.
  fs::remove(dir / "out" / part_name("p", 2, "1"));
  fs::remove(dir / "out" / part_name("p", 3, "1"));
  fs::copy_file(dir / "ref" / part_name("p", 3, "2"), dir / "out" / part_name("p", 3, "0"),
                fs::copy_options::overwrite_existing);
  const auto broken = run("manifest check " + merged, dir);
  expect_one_error_line(broken, "frame 2 part 1: ");
  EXPECT_NE(broken.err.find(part_name("p", 2, "1")), std::string::npos) << broken.err;
  EXPECT_NE(broken.err.find("2 other parts incomplete too"), std::string::npos) << broken.err;
  expect_one_error_line(run("manifest check " + merged + " --frames 3", dir), "frame 3 part 0: ");

  // The re-queued tasks redo those three parts, and nothing else (the records of the others keep
  // their times).
  for (int task = 0; task < 2; ++task) {
    const auto r = run(
        "deform " + asset("rigs/pillar_twist.json") + " '" + (dir / "in/p.####.part*.ply").string() + "' -o '" +
            (dir / "out/p.####.part*.ply").string() + "' --frames 1-3 --backend cpu --chunk " + std::to_string(task) +
            "/2 --skip-existing --manifest " + (farm / ("task-" + std::to_string(task) + ".json")).string(),
        dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(
        r.err.find(task == 0 ? "5 of 6 frame parts already complete, left alone: 1 (parts 0, 1, 2, 10); 2 (part 0)"
                             : "4 of 6 frame parts already complete, left alone: 2 (parts 2, 10); 3 (parts 2, 10)"),
        std::string::npos)
        << r.err;
  }
  ASSERT_EQ(run(merge, dir).status, 0);
  ASSERT_EQ(run("manifest check " + merged, dir).status, 0);
  const Manifest again = load_manifest(merged);
  ASSERT_EQ(again.frames.size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    const FrameRecord& r = again.frames[i];
    const bool redone = (r.frame == 2 && r.part == "1") || (r.frame == 3 && (r.part == "0" || r.part == "1"));
    if (redone) {
      EXPECT_GT(r.finished, m.frames[i].finished) << r.frame << "." << r.part;
    } else {
      EXPECT_EQ(r.finished, m.frames[i].finished) << r.frame << "." << r.part << " was computed again";
    }
    EXPECT_TRUE(same_as_reference(dir, static_cast<int>(r.frame), r.part)) << r.frame << "." << r.part;
  }
}

// `farm slurm` chunks the parts too, and refuses a job whose frames differ in their parts.
TEST(FrameParts, FarmSlurmCountsThePartsAndRefusesMissingOnes) {
  const fs::path dir = split_dir("frame_parts_farm");
  const std::string command = "farm slurm " + asset("rigs/pillar_twist.json") + " '" +
                              (dir / "in/p.####.part*.ply").string() + "' -o '" +
                              (dir / "out/p.####.part*.ply").string() + "' --frames 1-3 --tasks 5";
  const auto r = run(command, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("(5 tasks, 12 frame parts)"), std::string::npos) << r.out;
  EXPECT_NE(read_file(dir / "out/farm/array.sbatch").find("'" + (dir / "in/p.####.part*.ply").string() + "'"),
            std::string::npos);
  fs::remove(dir / "in" / part_name("p", 2, "0"));
  fs::remove_all(dir / "out/farm");
  expect_one_error_line(run(command, dir), "frame 2 has no part '0'");
  EXPECT_FALSE(fs::exists(dir / "out/farm"));
}

// Tasks that saw different parts (the input changed between them) are not one job's: merge
// refuses them, saying so.
TEST(FrameParts, MergeRefusesTasksThatSawOtherParts) {
  const fs::path dir = scratch("frame_parts_merge");
  Manifest a, b;
  a.sequence = ManifestSequence{1, 3, 1, "in.####.part*.ply", "out.####.part*.ply", {"0", "1"}};
  b.sequence = ManifestSequence{1, 3, 1, "in.####.part*.ply", "out.####.part*.ply", {"0", "1", "2"}};
  save_manifest(dir / "a.json", a);
  save_manifest(dir / "b.json", b);
  EXPECT_EQ(load_manifest(dir / "b.json").sequence, b.sequence);
  const auto r = run(
      "manifest merge " + (dir / "m.json").string() + " " + (dir / "a.json").string() + " " + (dir / "b.json").string(),
      dir);
  expect_one_error_line(r, "b.json: records other parts of the frames");
  EXPECT_FALSE(fs::exists(dir / "m.json"));
}

}  // namespace
}  // namespace probedeform
