// The installed library's facade (include/probedeform/probedeform.hpp), through its public
// header only, as a program linking libprobedeform sees it.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "probedeform/probedeform.hpp"
#include "support/masked_cloud.hpp"

namespace pd = probedeform::api;
using probedeform::testing::write_masked_cloud;

namespace {

const std::string kAssets = PROBEDEFORM_ASSETS;

// A folder of this test's own (ctest runs tests at once).
std::filesystem::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::path(PROBEDEFORM_TEST_TMP) / "api" / info->name();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Two probes that move together: still at frame 1, translated by `kMove` at frame 3, so
// that every point moves by exactly (frame - 1) / 2 * kMove.
constexpr std::array<double, 3> kMove = {2.0, -4.0, 1.0};
constexpr double kOneFloatStep = 1.2e-7;

std::string write_translation_rig(const std::filesystem::path& dir, const std::string& extra = "") {
  const std::string path = (dir / "move.json").string();
  std::ofstream(path) << R"({ "version": 1, )" << extra << R"( "probes": [
    { "name": "a", "rest": { "position": [0, 0, 0] },
      "keys": [ { "frame": 1, "pose": { "translate": [0, 0, 0] } },
                { "frame": 3, "pose": { "translate": [2, -4, 1] } } ] },
    { "name": "b", "rest": { "position": [0.4, 0, 3] },
      "keys": [ { "frame": 1, "pose": { "translate": [0, 0, 0] } },
                { "frame": 3, "pose": { "translate": [2, -4, 1] } } ] } ] })";
  return path;
}

// The largest difference of a coordinate of `deformed` from its rest value moved by
// `fraction` of kMove and stored as a float (as PLY and XYZ files hold these), relative to
// the coordinate where that is above 1. A double-precision result is within one float step
// (1.2e-7 relative) of it: the exact sum often lies half-way between two floats, where the
// deformation's last bit of double rounding picks the side.
double largest_error(const std::vector<double>& rest, const std::vector<double>& deformed, double fraction) {
  double largest = 0.0;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const double expected = static_cast<float>(rest[i] + fraction * kMove[i % 3]);
    largest = std::max(largest, std::abs(deformed[i] - expected) / std::max(1.0, std::abs(expected)));
  }
  return largest;
}

std::string bytes_of(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool has_line_starting(const std::vector<std::string>& lines, const std::string& prefix) {
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.rfind(prefix, 0) == 0; });
}

}  // namespace

TEST(ApiDeformer, TranslationMovesEveryPointByTheVectorOnEachBackend) {
  const auto dir = scratch();
  const pd::Rig rig = pd::load_rig(write_translation_rig(dir));
  EXPECT_EQ(rig.probe_count(), 2u);
  const std::vector<double> rest = pd::load_points(kAssets + "/tentacle.ply").positions();
  ASSERT_GT(rest.size(), 300u);
  for (const std::string backend : {"cpu", "simd", "auto"}) {
    SCOPED_TRACE(backend);
    pd::Points points = pd::load_points(kAssets + "/tentacle.ply");
    pd::DeformerOptions options;
    options.backend = backend;
    pd::Deformer deformer(rig, options);
    deformer.deform(points, 2.0);
    // cpu is double precision; simd and a GPU compute in float (the tentacle is 3 long).
    EXPECT_LT(largest_error(rest, points.positions(), 0.5), backend == "cpu" ? kOneFloatStep : 1e-5);
    EXPECT_GT(largest_error(rest, points.positions(), 0.0), 1.0);  // it moved at all
    if (backend == "auto") {
      EXPECT_TRUE(deformer.backend().rfind("vulkan", 0) == 0 || deformer.backend().rfind("simd", 0) == 0)
          << deformer.backend();
      EXPECT_TRUE(has_line_starting(deformer.notes(), "probedeform: backend: ")) << deformer.notes().size();
    } else {
      EXPECT_EQ(deformer.backend().substr(0, backend.size()), backend);
      EXPECT_FALSE(has_line_starting(deformer.notes(), "probedeform: backend: "));
    }
  }
}

// The command line and the library run the same per-file code: the same bytes, for a
// sequence's frame with vectors, and for Gaussian splats (typed attributes that follow J
// and R_J), on the double reference and on simd.
TEST(ApiDeformer, SameBytesAsTheCommandLine) {
  const auto dir = scratch();
  struct Case {
    std::string rig, input;
    double frame;
  };
  for (const Case& c :
       {Case{"rigs/tentacle_swirl.json", "tentacle.ply", 7.0}, Case{"rigs/particles_six.json", "particles.ply", 3.0},
        Case{"rigs/splats_twist.json", "splats.ply", 1.0}}) {
    for (const std::string backend : {"cpu", "simd"}) {
      SCOPED_TRACE(c.input + " " + backend);
      const std::string rig = kAssets + "/" + c.rig, input = kAssets + "/" + c.input;
      const auto cli = dir / ("cli-" + backend + "-" + c.input), api = dir / ("api-" + backend + "-" + c.input);
      char frame[32];
      std::snprintf(frame, sizeof frame, "%g", c.frame);
      const std::string command = std::string(PROBEDEFORM_EXE) + " deform " + rig + " " + input + " -o " +
                                  cli.string() + " --frame " + frame + " --backend " + backend + " --quiet";
      ASSERT_EQ(std::system(command.c_str()), 0) << command;
      pd::DeformerOptions options;
      options.backend = backend;
      pd::Deformer deformer(pd::load_rig(rig), options);
      pd::Points points = pd::load_points(input);
      deformer.deform(points, c.frame);
      pd::save_points(points, api.string());
      const std::string cli_bytes = bytes_of(cli);
      EXPECT_GT(cli_bytes.size(), 1000u);
      EXPECT_TRUE(cli_bytes == bytes_of(api));
      EXPECT_FALSE(cli_bytes == bytes_of(input));  // the rig moved something
    }
  }
}

TEST(ApiDeformer, EveryFormatInAndOutKeepsTheAttributes) {
  const auto dir = scratch();
  const pd::Rig rig = pd::load_rig(write_translation_rig(dir));
  pd::DeformerOptions options;
  options.backend = "cpu";
  pd::Deformer deformer(rig, options);
  pd::Points particles = pd::load_points(kAssets + "/particles.ply");
  const std::vector<double> rest = particles.positions();
  const std::vector<double> ids = particles.attribute("id");
  const std::vector<double> vx = particles.attribute("vx");
  deformer.deform(particles, 3.0);
  EXPECT_LT(largest_error(rest, particles.positions(), 1.0), kOneFloatStep);
  // A translation leaves vectors as they were.
  EXPECT_EQ(particles.attribute("vx"), vx);
  pd::save_points(particles, (dir / "moved.ply").string());
  pd::save_points(particles, (dir / "moved.vdb").string());
  const pd::Points ply = pd::load_points((dir / "moved.ply").string());
  EXPECT_EQ(ply.format(), "ply");
  EXPECT_EQ(ply.attribute_names(), particles.attribute_names());
  EXPECT_EQ(ply.positions(), particles.positions());
  const pd::Points vdb = pd::load_points((dir / "moved.vdb").string());
  EXPECT_EQ(vdb.format(), "vdb");
  ASSERT_EQ(vdb.point_count(), particles.point_count());
  // Points are stored by voxel, so compare as sets: the ids, and the positions to the codec's precision.
  std::vector<double> vdb_ids = vdb.attribute("id"), sorted_ids = ids;
  std::sort(vdb_ids.begin(), vdb_ids.end());
  std::sort(sorted_ids.begin(), sorted_ids.end());
  EXPECT_EQ(vdb_ids, sorted_ids);
  const std::vector<double> back = vdb.positions();
  double low_x = 1e300, ply_low_x = 1e300;
  for (std::size_t i = 0; i < back.size(); i += 3) low_x = std::min(low_x, back[i]);
  const std::vector<double> deformed = particles.positions();
  for (std::size_t i = 0; i < deformed.size(); i += 3) ply_low_x = std::min(ply_low_x, deformed[i]);
  EXPECT_NEAR(low_x, ply_low_x, 1e-3);
  // VDB in, PLY out: a conversion, every scalar attribute kept.
  pd::save_points(vdb, (dir / "back.ply").string());
  const pd::Points again = pd::load_points((dir / "back.ply").string());
  EXPECT_EQ(again.point_count(), particles.point_count());
  for (const std::string name : {"id", "red"}) {
    const auto names = again.attribute_names();
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  }
  // XYZ in and out, and a mesh format only from a mesh file.
  pd::Points sphere = pd::load_points(kAssets + "/sphere.xyz");
  deformer.deform(sphere, 3.0);
  pd::save_points(sphere, (dir / "sphere.xyz").string());
  EXPECT_EQ(pd::load_points((dir / "sphere.xyz").string()).positions(), sphere.positions());
  EXPECT_THROW(pd::save_points(sphere, (dir / "sphere.obj").string()), probedeform::InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "sphere.obj"));
  EXPECT_THROW(pd::save_points(particles, (dir / "particles.xyz").string()), probedeform::InputError);
}

TEST(ApiDeformer, SequenceWritesEveryFrameOnOneBackend) {
  const auto dir = scratch();
  const pd::Rig rig = pd::load_rig(write_translation_rig(dir));
  const std::string input = kAssets + "/tentacle.ply";
  std::vector<pd::SequenceFrame> frames;
  for (int f = 1; f <= 3; ++f)
    frames.push_back({double(f), input, (dir / ("out." + std::to_string(f) + ".ply")).string()});
  pd::DeformerOptions options;
  options.backend = "cpu";
  const pd::SequenceSummary summary = pd::deform_sequence(rig, frames, options);
  EXPECT_EQ(summary.frames, 3u);
  EXPECT_EQ(summary.backend, "cpu");
  EXPECT_EQ(summary.gpu_chunks + summary.rest_uploads + summary.rest_kept, 0u);  // no device
  const std::vector<double> rest = pd::load_points(input).positions();
  EXPECT_EQ(summary.points, 3 * rest.size() / 3);
  for (int f = 1; f <= 3; ++f) {
    const auto deformed = pd::load_points(frames[f - 1].output).positions();
    EXPECT_LT(largest_error(rest, deformed, (f - 1) / 2.0), kOneFloatStep) << f;
  }
  // A missing input stops the sequence before anything is written.
  frames.push_back({4.0, (dir / "missing.ply").string(), (dir / "out.4.ply").string()});
  frames[0].output = (dir / "first.ply").string();
  EXPECT_THROW(pd::deform_sequence(rig, frames, options), probedeform::IoError);
  EXPECT_FALSE(std::filesystem::exists(dir / "first.ply"));
}

pd::DeformerOptions vulkan() {
  pd::DeformerOptions options;
  options.backend = "vulkan";
  return options;
}

// deform_sequence on the Vulkan backend (lavapipe counts), or none where this machine has
// no Vulkan device.
std::optional<pd::SequenceSummary> vulkan_sequence(const pd::Rig& rig, const std::vector<pd::SequenceFrame>& frames) {
  try {
    return pd::deform_sequence(rig, frames, vulkan());
  } catch (const probedeform::UnsupportedError&) {
    return std::nullopt;
  }
}

// `frames` deformed one by one on a Deformer of their own, into "alone.N.ply": the bytes
// each frame gives when it sends its points to the device.
std::vector<std::string> deformed_alone(const pd::Rig& rig, const std::vector<pd::SequenceFrame>& frames,
                                        const std::filesystem::path& dir) {
  pd::Deformer deformer(rig, vulkan());
  std::vector<std::string> bytes;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    pd::Points points = pd::load_points(frames[k].input);
    deformer.deform(points, frames[k].frame);
    const auto path = dir / ("alone." + std::to_string(k) + ".ply");
    pd::save_points(points, path.string());
    bytes.push_back(bytes_of(path));
  }
  return bytes;
}

// One input at every frame: its rest positions go to the device with the first frame only,
// as deform --frames sends them, and every frame comes out as when it is deformed alone.
TEST(ApiDeformer, VulkanSequenceOfOneInputSendsItOnceWithTheBytesOfEachFrameAlone) {
  const auto dir = scratch();
  const pd::Rig rig = pd::load_rig(kAssets + "/rigs/tentacle_swirl.json");
  constexpr int kFrames = 6;
  const std::vector<pd::SequenceFrame> frames =
      pd::sequence_frames(kAssets + "/tentacle.ply", (dir / "kept.####.ply").string(), "1-" + std::to_string(kFrames));
  ASSERT_EQ(frames.size(), std::size_t{kFrames});
  const std::optional<pd::SequenceSummary> sequence = vulkan_sequence(rig, frames);
  if (!sequence) GTEST_SKIP() << "no Vulkan device on this machine";
  const pd::SequenceSummary& summary = *sequence;
  EXPECT_EQ(summary.frames, std::size_t{kFrames});
  EXPECT_EQ(summary.backend.rfind("vulkan", 0), 0u) << summary.backend;
  // The tentacle is one chunk a frame.
  EXPECT_EQ(summary.gpu_chunks, std::size_t{kFrames});
  EXPECT_EQ(summary.rest_uploads, 1u);
  EXPECT_EQ(summary.rest_kept, std::size_t{kFrames - 1});
  const std::vector<std::string> alone = deformed_alone(rig, frames, dir);
  for (int k = 0; k < kFrames; ++k) {
    const std::string bytes = bytes_of(frames[k].output);
    ASSERT_FALSE(bytes.empty()) << frames[k].output;
    EXPECT_TRUE(bytes == alone[k]) << "frame " << frames[k].frame;
  }
  // The rig moves: the frames differ, so equal bytes say something.
  EXPECT_NE(alone.front(), alone.back());
}

// Inputs that change from frame to frame: a frame sends its rest positions and mask where
// they differ from the frame before's, bit for bit (another file of the same points finds
// them on the device), and every frame has the bytes it has deformed alone.
TEST(ApiDeformer, VulkanSequenceSendsThePointsAgainWhereTheyChange) {
  const auto dir = scratch();
  const pd::Rig rig = pd::parse_rig(R"({ "version": 1, "blend": "lie",
    "weights": { "mode": "inverse", "power": 2, "mask": "m" },
    "probes": [
      { "name": "still", "rest": { "position": [-1, 0, 0] } },
      { "name": "turn", "rest": { "position": [1, 0, 0] },
        "keys": [ { "frame": 1, "pose": { "rotate": { "axis": [0, 0, 1], "degrees": 0 } } },
                  { "frame": 6, "pose": { "rotate": { "axis": [0, 0, 1], "degrees": 90 } } } ] } ] })",
                                    "masked.json");
  constexpr std::size_t kPoints = 3000;
  write_masked_cloud(dir / "a.ply", kPoints, 0.0, 1.0);
  write_masked_cloud(dir / "b.ply", kPoints, 0.01, 1.0);      // moved
  write_masked_cloud(dir / "b_too.ply", kPoints, 0.01, 1.0);  // b's bytes in another file
  write_masked_cloud(dir / "c.ply", kPoints, 0.01, 0.5);      // b's positions, another mask
  write_masked_cloud(dir / "d.ply", kPoints + 1, 0.0, 1.0);   // a point more
  // Each frame's input, and whether its rest positions and mask go to the device.
  const std::vector<std::pair<std::string, bool>> inputs = {{"a.ply", true},      {"a.ply", false}, {"b.ply", true},
                                                            {"b_too.ply", false}, {"c.ply", true},  {"c.ply", false},
                                                            {"d.ply", true},      {"a.ply", true}};
  std::vector<pd::SequenceFrame> frames;
  std::size_t uploads = 0;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    frames.push_back({1.0 + static_cast<double>(k % 6), (dir / inputs[k].first).string(),
                      (dir / ("seq." + std::to_string(k) + ".ply")).string()});
    uploads += inputs[k].second ? 1 : 0;
  }
  const std::optional<pd::SequenceSummary> sequence = vulkan_sequence(rig, frames);
  if (!sequence) GTEST_SKIP() << "no Vulkan device on this machine";
  const pd::SequenceSummary& summary = *sequence;
  EXPECT_EQ(summary.gpu_chunks, inputs.size());
  EXPECT_EQ(summary.rest_uploads, uploads);
  EXPECT_EQ(summary.rest_kept, inputs.size() - uploads);
  const std::vector<std::string> alone = deformed_alone(rig, frames, dir);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_TRUE(bytes_of(frames[k].output) == alone[k]) << "frame " << k << ", " << inputs[k].first;
  }
  EXPECT_NE(alone[0], alone[1]);  // the rig moves from frame to frame
}

// Paths with frame tokens and a range, as the command line takes them: every token
// replaced, the step kept, a still input read at every frame; malformed ones refused.
TEST(ApiDeformer, SequenceFramesFromPatterns) {
  const std::vector<pd::SequenceFrame> frames = pd::sequence_frames("in.$F4.ply", "out/${F}_$F3.vdb", "2-7:2");
  ASSERT_EQ(frames.size(), 3u);
  const char* expected[][2] = {
      {"in.0002.ply", "out/2_002.vdb"}, {"in.0004.ply", "out/4_004.vdb"}, {"in.0006.ply", "out/6_006.vdb"}};
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].frame, 2.0 + 2.0 * double(k));
    EXPECT_EQ(frames[k].input, expected[k][0]);
    EXPECT_EQ(frames[k].output, expected[k][1]);
  }
  const auto still = pd::sequence_frames("rest.ply", "cache.####.ply", "9-10");
  ASSERT_EQ(still.size(), 2u);
  EXPECT_EQ(still[0].input, "rest.ply");
  EXPECT_EQ(still[1].output, "cache.0010.ply");
  EXPECT_THROW(pd::sequence_frames("rest.ply", "still.ply", "1-2"), probedeform::InputError);
  EXPECT_THROW(pd::sequence_frames("in.${F.ply", "out.$F.ply", "1"), probedeform::InputError);
  EXPECT_THROW(pd::sequence_frames("in.$F.ply", "out.$F.ply", "3-1"), probedeform::InputError);
}

TEST(ApiDeformer, WrittenAttributesAndTheirErrors) {
  const auto dir = scratch();
  const pd::Rig rig = pd::load_rig(write_translation_rig(dir));
  pd::DeformerOptions options;
  options.backend = "cpu";
  options.velocity_from_motion = true;
  options.write_jacobian = "J";
  pd::Deformer deformer(rig, options);
  pd::Points points = pd::load_points(kAssets + "/tentacle.ply");
  deformer.deform(points, 2.0);
  // The velocity of a translation by kMove over two frames at 24 fps; J is the identity.
  const std::vector<double> vy = points.attribute("vy");
  for (double v : vy) EXPECT_NEAR(v, kMove[1] / 2.0 * rig.fps(), 1e-9);
  const auto names = points.attribute_names();
  std::vector<std::string> jacobian;
  for (const std::string& name : names) {
    if (name.rfind("J", 0) == 0) jacobian.push_back(name);
  }
  ASSERT_EQ(jacobian.size(), 9u);
  for (std::size_t k = 0; k < 9; ++k) {
    for (double j : points.attribute(jacobian[k])) EXPECT_NEAR(j, k % 4 == 0 ? 1.0 : 0.0, 1e-12) << jacobian[k];
  }
  // What the options name and the file lacks is an InputError naming the file.
  pd::DeformerOptions vectors;
  vectors.vectors = {"nosuch"};
  pd::Deformer strict(rig, vectors);
  pd::Points tentacle = pd::load_points(kAssets + "/tentacle.ply");
  try {
    strict.deform(tentacle, 1.0);
    FAIL() << "no error";
  } catch (const probedeform::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("tentacle.ply"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("nosuch"), std::string::npos) << error.what();
  }
}

TEST(ApiDeformer, RefusalsAreTheLibrarysErrorTypes) {
  const auto dir = scratch();
  const pd::Rig rig = pd::load_rig(write_translation_rig(dir));
  pd::DeformerOptions unknown;
  unknown.backend = "metal";
  EXPECT_THROW(pd::Deformer(rig, unknown), probedeform::InputError);
  EXPECT_THROW(pd::load_points((dir / "none.ply").string()), probedeform::Error);
  EXPECT_THROW(pd::load_points((dir / "none.abc").string()), probedeform::InputError);
  EXPECT_THROW(pd::load_rig((dir / "none.json").string()), probedeform::IoError);
  const pd::Rig harmonic = pd::load_rig(write_translation_rig(dir, R"("weights": { "mode": "harmonic" },)"));
  EXPECT_THROW(pd::Deformer{harmonic}, probedeform::UnsupportedError);
  EXPECT_FALSE(pd::version().empty());
}
