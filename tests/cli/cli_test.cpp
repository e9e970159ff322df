// The command line end to end: the executable run as a user would, on the bundled assets.
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"
#include "io/ply.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::expect_only;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

TEST(Cli, DeformsThePlateAndKeepsItsFaces) {
  const fs::path dir = scratch("plate");
  const auto r = run(
      "deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " + (dir / "bent.ply").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("1681 points, 1 frame"), std::string::npos) << r.err;  // the summary
  const auto input = io::PlyFile::load(asset("plate.ply"));
  const auto output = io::PlyFile::load(dir / "bent.ply");
  EXPECT_NE(input.read_scalar("z"), output.read_scalar("z"));  // it moved
  const auto* in_faces = input.find_element("face");
  const auto* out_faces = output.find_element("face");
  ASSERT_TRUE(in_faces && out_faces);
  EXPECT_EQ(in_faces->count(), out_faces->count());
  EXPECT_EQ(input.comments(), output.comments());
}

// A rig whose only probe does not move leaves every byte of a binary file as it was:
// positions go through double and back without change, the rest is carried.
TEST(Cli, StillRigIsTheIdentityByteForByte) {
  const fs::path dir = scratch("still");
  write_text(dir / "still.json", R"({"version": 1, "probes": [{"rest": {"position": [0.3, 0, 0]}}]})");
  const auto r = run(
      "deform " + (dir / "still.json").string() + " " + asset("particles.ply") + " -o " + (dir / "out.ply").string(),
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(read_file(dir / "out.ply") == read_file(asset("particles.ply")));
}

// Every attribute comes out in its own type: ids and colours bit for bit, v turned by J.
TEST(Cli, CarriesEveryAttribute) {
  const fs::path dir = scratch("attributes");
  const auto r = run(
      "deform " + asset("rigs/particles_six.json") + " " + asset("particles.ply") + " -o " + (dir / "out.ply").string(),
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto input = io::PlyFile::load(asset("particles.ply"));
  const auto output = io::PlyFile::load(dir / "out.ply");
  ASSERT_EQ(input.attributes().size(), output.attributes().size());
  for (std::size_t i = 0; i < input.attributes().size(); ++i) {
    EXPECT_EQ(input.attributes()[i].name, output.attributes()[i].name);
    EXPECT_EQ(input.attributes()[i].type, output.attributes()[i].type);
  }
  for (const char* kept : {"id", "red", "green", "blue"})
    EXPECT_EQ(input.read_scalar(kept), output.read_scalar(kept)) << kept;
  EXPECT_NE(input.read_scalar("vx"), output.read_scalar("vx"));
}

TEST(Cli, BadRigIsOneLineAndNoOutput) {
  const fs::path dir = scratch("bad_rig");
  write_text(dir / "typo.json", R"({"version": 1, "probes": [{"radius": 1, "rest": {"positon": [0, 0, 0]}}]})");
  const auto r = run(
      "deform " + (dir / "typo.json").string() + " " + asset("plate.ply") + " -o " + (dir / "out.ply").string(), dir);
  expect_one_error_line(r, "probes[0].rest.positon");
  expect_only(dir, 1);
}

TEST(Cli, TruncatedInputIsOneLineAndNoOutput) {
  const fs::path dir = scratch("bad_input");
  const std::string bytes = read_file(asset("plate.ply"));
  write_text(dir / "cut.ply", bytes.substr(0, bytes.size() / 2));
  const auto r = run("deform " + asset("rigs/plate_bend.json") + " " + (dir / "cut.ply").string() + " -o " +
                         (dir / "out.ply").string(),
                     dir);
  expect_one_error_line(r, "cut.ply");
  expect_only(dir, 1);
}

TEST(Cli, UnwritableOutputIsOneLineAndLeavesNothing) {
  const fs::path dir = scratch("unwritable");
  const auto missing_folder = run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " +
                                      (dir / "no/such/folder/out.ply").string(),
                                  dir);
  expect_one_error_line(missing_folder, "out.ply");
  fs::create_directories(dir / "locked");
  fs::permissions(dir / "locked", fs::perms::owner_read | fs::perms::owner_exec);
  const auto locked = run(
      "deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " + (dir / "locked/out.ply").string(),
      dir);
  fs::permissions(dir / "locked", fs::perms::owner_all);
  if (::geteuid() != 0) {  // root writes anywhere: the permission case only means something for users
    expect_one_error_line(locked, "out.ply");
  }
  expect_only(dir / "locked", locked.status == 0 ? 1 : 0);
}

TEST(Cli, MissingInputAndBadOptions) {
  const fs::path dir = scratch("bad_options");
  expect_one_error_line(
      run("deform " + asset("rigs/plate_bend.json") + " nowhere.ply -o " + (dir / "o.ply").string(), dir),
      "nowhere.ply");
  expect_one_error_line(run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " +
                                (dir / "o.ply").string() + " --blend slerp",
                            dir),
                        "--blend");
  expect_one_error_line(run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " +
                                (dir / "o.ply").string() + " --backend metal",
                            dir),
                        "--backend");
  expect_one_error_line(run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " +
                                (dir / "o.ply").string() + " --frames 1-3",
                            dir),
                        "frame token");
  expect_one_error_line(
      run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " + (dir / "o.off").string(),
          dir),
      "-o");  // a mesh format from its own only
  expect_one_error_line(run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " +
                                (dir / "o.ply").string() + " --no-such-flag",
                            dir),
                        "--no-such-flag");
  expect_only(dir, 0);
}

// Frames are independent: frame 3 deformed alone gives the same bytes as frame 3 of a
// sequence, and a fractional frame works on a single file.
TEST(Cli, AnyFrameAloneEqualsItWithinTheSequence) {
  const fs::path dir = scratch("sequence");
  const std::string rig = asset("rigs/tentacle_swirl.json"), input = asset("tentacle.ply");
  ASSERT_EQ(run("deform " + rig + " " + input + " -o " + (dir / "seq.####.ply").string() + " --frames 1-5", dir).status,
            0);
  ASSERT_EQ(run("deform " + rig + " " + input + " -o " + (dir / "alone.ply").string() + " --frame 3", dir).status, 0);
  EXPECT_TRUE(fs::exists(dir / "seq.0005.ply"));
  EXPECT_TRUE(read_file(dir / "seq.0003.ply") == read_file(dir / "alone.ply"));
  EXPECT_FALSE(read_file(dir / "seq.0002.ply") == read_file(dir / "alone.ply"));
  EXPECT_EQ(run("deform " + rig + " " + input + " -o " + (dir / "half.ply").string() + " --frame 2.5", dir).status, 0);
}

TEST(Cli, SequenceInputWithHoudiniToken) {
  const fs::path dir = scratch("houdini");
  for (int f = 1; f <= 2; ++f) fs::copy_file(asset("sphere.xyz"), dir / ("in." + std::to_string(f) + ".xyz"));
  // Single quotes keep the shell from expanding $F.
  const auto r = run("deform " + asset("rigs/sphere_squash.json") + " '" + (dir / "in.$F.xyz").string() + "' -o '" +
                         (dir / "out.$F4.xyz").string() + "' --frames 1-2",
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "out.0001.xyz") && fs::exists(dir / "out.0002.xyz"));
}

TEST(Cli, CompareReportsMatchAndMismatch) {
  const fs::path dir = scratch("compare");
  EXPECT_EQ(run("compare " + asset("particles.ply") + " " + asset("particles.ply"), dir).status, 0);
  ASSERT_EQ(run("deform " + asset("rigs/particles_six.json") + " " + asset("particles.ply") + " -o " +
                    (dir / "moved.ply").string(),
                dir)
                .status,
            0);
  const auto r = run("compare " + asset("particles.ply") + " " + (dir / "moved.ply").string() + " --json", dir);
  EXPECT_EQ(r.status, 1);
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_EQ(report["points"]["matched_by"], "id");
  EXPECT_GT(report["position"]["max"].get<double>(), 0.1);
  EXPECT_FALSE(report["match"].get<bool>());
  // The velocities turned with the points; the ids and colours did not change.
  for (const auto& attribute : report["attributes"]) {
    const std::string name = attribute["name"];
    EXPECT_EQ(attribute["differs"].get<bool>(), name[0] == 'v') << name;
  }
  EXPECT_EQ(
      run("compare " + asset("particles.ply") + " " + (dir / "moved.ply").string() + " --tolerance 1e9", dir).status,
      0);
}

TEST(Cli, InfoJson) {
  const fs::path dir = scratch("info");
  const auto r = run("info " + asset("particles.ply") + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_EQ(report["points"], 100000);
  EXPECT_EQ(report["attributes"].size(), 10u);
}

// The committed assets are exactly what the generator makes.
TEST(Assets, AreTheGeneratorsOutput) {
  const fs::path dir = scratch("assets");
  const std::string command = std::string(PROBEDEFORM_MAKE_ASSETS) + " " + dir.string() + " >/dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0);
  for (const char* name : {"plate.ply", "pillar.ply", "tentacle.ply", "particles.ply", "sphere.xyz", "splats.ply"}) {
    EXPECT_TRUE(read_file(dir / name) == read_file(asset(name))) << name;
  }
}

}  // namespace
}  // namespace probedeform
