// A still rig (every probe in its rest pose) gives the input file back byte for byte, on
// every backend: a binary PLY of doubles with normals, as Debian's CGAL data has them
// (hippo1.ply: x y z nx ny nz double, normals of length 1 up to rounding). Renormalised
// normals moved 1910 of hippo1.ply's 6104 normals by an ulp; x + 0 turns -0.0 into +0.0;
// and a float backend must give back the doubles it did not change.
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"
#include "io/ply.hpp"
#include "util/seeded_random.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::have_vulkan;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

// `values` as the little-endian bytes of doubles.
void append_doubles(std::string& bytes, const std::vector<double>& values) {
  for (const double v : values) {
    auto bits = std::bit_cast<std::uint64_t>(v);
    for (int b = 0; b < 8; ++b, bits >>= 8) bytes.push_back(static_cast<char>(bits & 0xffu));
  }
}

// n points in [-1, 1]³ (some coordinates -0.0) with normals in random directions, normalised
// in double (so of length 1 up to rounding, and no float holds them); every 500th normal is
// zero, as (-0, +0, -0).
std::string hippo_like_ply(std::size_t n) {
  SeededRandom engine(1910);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::string ply = "ply\nformat binary_little_endian 1.0\ncomment still rig test\nelement vertex " +
                    std::to_string(n) +
                    "\nproperty double x\nproperty double y\nproperty double z\n"
                    "property double nx\nproperty double ny\nproperty double nz\nend_header\n";
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> p = {uniform(engine), uniform(engine), uniform(engine)};
    if (i % 9 == 4) p[1] = -0.0;
    std::vector<double> normal;
    do {
      normal = {uniform(engine), uniform(engine), uniform(engine)};
    } while (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2] < 0.01);
    const double length = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
    for (double& c : normal) c /= length;
    if (i % 500 == 7) normal = {-0.0, 0.0, -0.0};
    append_doubles(ply, p);
    append_doubles(ply, normal);
  }
  return ply;
}

// Two still rigs: one probe at rest weighing every point (inverse weights), and two probes
// with turned and stretched rest axes and bounded reach (cutoff), some points beyond both.
TEST(StillRig, GivesABinaryDoublePlyWithNormalsBackByteForByteOnEveryBackend) {
  const fs::path dir = scratch("still_rig");
  write_text(dir / "in.ply", hippo_like_ply(6104));
  write_text(dir / "one.json", R"({"version": 1, "probes": [{"rest": {"position": [0.3, 0, 0]}}]})");
  write_text(dir / "two.json", R"({"version": 1, "weights": {"mode": "cutoff"}, "probes": [
      {"radius": 0.8, "rest": {"position": [0.2, -0.1, 0.3],
                               "axes": [[0.8, 0.6, 0], [-0.6, 0.8, 0], [0, 0, 1.5]]}},
      {"radius": 0.5, "rest": {"position": [-0.4, 0.2, -0.2]}}]})");
  const std::string input = read_file(dir / "in.ply");
  std::vector<std::string> backends = {"cpu", "simd"};
  if (have_vulkan(dir)) backends.push_back("vulkan");
  for (const std::string& backend : backends) {
    for (const char* rig : {"one.json", "two.json"}) {
      const fs::path output = dir / ("out_" + backend + ".ply");
      const auto r = run("deform " + (dir / rig).string() + " " + (dir / "in.ply").string() + " -o " + output.string() +
                             " --backend " + backend + " --quiet",
                         dir);
      ASSERT_EQ(r.status, 0) << backend << ", " << rig << ": " << r.err;
      const std::string out = read_file(output);
      ASSERT_EQ(out.size(), input.size()) << backend << ", " << rig;
      std::size_t differing = 0;
      for (std::size_t i = 0; i < out.size(); ++i) differing += out[i] != input[i] ? 1 : 0;
      EXPECT_EQ(differing, 0u) << backend << ", " << rig << ": bytes that differ";
    }
  }
}

// The bundled 3DGS splat file (62 floats a splat, SH degree 3), in both byte orders: a
// still rig gives it back byte for byte with its splats deformed (their covariances and
// colours follow J and R_J, here the identity), and so does a plain read and write
// (convert). Its rows are read whole and written whole; the deform changes their values
// in place.
TEST(StillRig, GivesASplatPlyBackByteForByteInBothByteOrders) {
  const fs::path dir = scratch("still_rig_splats");
  write_text(dir / "still.json", R"({"version": 1, "blend": "lie", "probes": [
      {"radius": 2, "rest": {"position": [-1.5, 0, 0]}},
      {"radius": 2, "rest": {"position": [1.5, 0.5, 0], "axes": [[0.8, 0.6, 0], [-0.6, 0.8, 0], [0, 0, 1]]}}]})");
  io::PlyFile big = io::PlyFile::load(asset("splats.ply"));
  big.set_encoding(io::PlyEncoding::BinaryBigEndian);
  big.save(dir / "big.ply");
  for (const fs::path& input : {fs::path(asset("splats.ply")), dir / "big.ply"}) {
    const std::string bytes = read_file(input);
    const fs::path copy = dir / "copy.ply";
    const auto converted = run("convert " + input.string() + " " + copy.string(), dir);
    ASSERT_EQ(converted.status, 0) << converted.err;
    EXPECT_TRUE(read_file(copy) == bytes) << input << ": convert";
    for (const std::string backend : {"cpu", "simd"}) {
      const fs::path output = dir / ("out_" + backend + ".ply");
      const auto r = run("deform " + (dir / "still.json").string() + " " + input.string() + " -o " + output.string() +
                             " --backend " + backend,
                         dir);
      ASSERT_EQ(r.status, 0) << backend << ": " << r.err;
      EXPECT_NE(r.err.find("Gaussian splats, SH degree 3"), std::string::npos) << r.err;  // deformed, not carried
      EXPECT_TRUE(read_file(output) == bytes) << input << ", " << backend;
    }
  }
}

}  // namespace
}  // namespace probedeform
