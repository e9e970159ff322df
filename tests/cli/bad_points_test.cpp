// Bad points through the real command (src/cli/deform_command.cpp deform_batch, backend.cpp;
// deform/point_isolation.hpp), on cpu, simd and vulkan (where there is a device): NaN, +Inf
// and -Inf points and a 1e308 one, first, first and in the middle of the simd backend's
// second chunk, and last, in a PLY of doubles with normals and velocities deformed with
// --velocity-from-motion. Each comes out as it went in (1e308: as the CPU reference deforms
// it), every other point as in the run without them, one warning line counts them; the
// same command gives the same bytes again; a point the rig deforms to a non-finite position
// stops the run with one line naming the file, the point and the probe.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::expect_only;
using testing::have_vulkan;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

constexpr std::size_t kValues = 9;  // x y z nx ny nz vx vy vz

std::string ply_of(const std::vector<std::vector<double>>& points) {
  std::string text = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(points.size()) + "\n";
  for (const char* name : {"x", "y", "z", "nx", "ny", "nz", "vx", "vy", "vz"}) {
    text += std::string("property double ") + name + "\n";
  }
  text += "end_header\n";
  char number[32];
  for (const auto& p : points) {
    for (std::size_t k = 0; k < kValues; ++k) {
      std::snprintf(number, sizeof number, "%.17g", p[k]);
      text += (k > 0 ? " " : "") + std::string(number);
    }
    text += "\n";
  }
  return text;
}

// The vertex lines of an ASCII PLY.
std::vector<std::string> vertex_lines(const fs::path& path) {
  std::istringstream in(read_file(path));
  std::vector<std::string> lines;
  std::string line;
  bool body = false;
  while (std::getline(in, line)) {
    if (body) lines.push_back(line);
    body = body || line == "end_header";
  }
  return lines;
}

std::vector<double> values_of(const std::string& line) {
  std::istringstream in(line);
  std::vector<double> values;
  std::string token;
  while (in >> token) values.push_back(std::strtod(token.c_str(), nullptr));
  return values;
}

bool same_values(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (!(a[k] == b[k] || (std::isnan(a[k]) && std::isnan(b[k])))) return false;
  }
  return true;
}

struct BadFile {
  std::vector<std::vector<double>> clean, bad;
  std::vector<std::size_t> places;  // of the bad points in `bad`, ascending
};

// 5000 points in [-2, 2]³; a NaN, +Inf, -Inf and 1e308 point inserted at 0, 4096, 4500 and
// at the end (the simd backend works in chunks of 4096).
BadFile bad_file() {
  testing::RandomGeometry random(42);
  BadFile file;
  for (int i = 0; i < 5000; ++i) {
    const Vec3 x = random.vector(2.0), n = random.unit_vector(), v = random.vector(1.0);
    file.clean.push_back({x.x(), x.y(), x.z(), n.x(), n.y(), n.z(), v.x(), v.y(), v.z()});
  }
  file.bad = file.clean;
  const std::vector<std::pair<std::size_t, double>> inserted = {
      {0, NAN}, {4096, INFINITY}, {4500, -INFINITY}, {5003, 1e308}};
  for (const auto& [at, value] : inserted) {
    std::vector<double> point = file.clean[at % file.clean.size()];
    point[at % 3] = value;
    file.bad.insert(file.bad.begin() + static_cast<std::ptrdiff_t>(at), point);
    file.places.push_back(at);
  }
  return file;
}

std::string deform_command(const fs::path& input, const fs::path& output, const std::string& backend) {
  return "deform " + asset("rigs/sphere_squash.json") + " " + input.string() + " -o " + output.string() +
         " --velocity-from-motion --backend " + backend;
}

TEST(BadPoints, EachPointStandsAloneOnEveryBackend) {
  const fs::path dir = scratch("bad_points");
  const BadFile file = bad_file();
  write_text(dir / "clean.ply", ply_of(file.clean));
  write_text(dir / "bad.ply", ply_of(file.bad));
  std::vector<std::string> backends = {"cpu", "simd"};
  if (have_vulkan(dir)) backends.push_back("vulkan");
  std::vector<std::string> reference;  // the CPU's lines of the bad file
  for (const std::string& backend : backends) {
    const auto clean = run(deform_command(dir / "clean.ply", dir / ("clean_" + backend + ".ply"), backend), dir);
    ASSERT_EQ(clean.status, 0) << backend << ": " << clean.err;
    const auto bad = run(deform_command(dir / "bad.ply", dir / ("bad_" + backend + ".ply"), backend), dir);
    ASSERT_EQ(bad.status, 0) << backend << ": " << bad.err;
    const std::string warning = "probedeform: warning: " + (dir / "bad.ply").string() +
                                ": 3 points with non-finite coordinates left unchanged" +
                                (backend == "cpu" ? ""
                                                  : "; 1 point with a coordinate beyond 1.2e18, too large for "
                                                    "float, computed in double") +
                                "\n";
    EXPECT_NE(bad.err.find(warning), std::string::npos) << backend << ": " << bad.err;
    EXPECT_EQ(bad.err.find("warning"), bad.err.rfind("warning")) << backend << ": one line";
    EXPECT_EQ(clean.err.find("warning"), std::string::npos) << backend << ": " << clean.err;

    const std::vector<std::string> with = vertex_lines(dir / ("bad_" + backend + ".ply"));
    const std::vector<std::string> without = vertex_lines(dir / ("clean_" + backend + ".ply"));
    ASSERT_EQ(with.size(), file.bad.size());
    ASSERT_EQ(without.size(), file.clean.size());
    if (backend == "cpu") reference = with;
    std::size_t differ = 0, skipped = 0;
    for (std::size_t i = 0; i < with.size(); ++i) {
      if (skipped < file.places.size() && file.places[skipped] == i) {
        ++skipped;
        const bool far = std::isfinite(file.bad[i][i % 3]);
        EXPECT_TRUE(same_values(values_of(with[i]), far ? values_of(reference[i]) : file.bad[i]))
            << backend << ", point " << i << ": " << with[i];
        continue;
      }
      differ += with[i] == without[i - skipped] ? 0 : 1;
    }
    EXPECT_EQ(differ, 0u) << backend << ": other points differ from the run without the bad ones";

    // The same command, the same bytes.
    const auto again = run(deform_command(dir / "bad.ply", dir / ("again_" + backend + ".ply"), backend), dir);
    ASSERT_EQ(again.status, 0) << again.err;
    EXPECT_EQ(read_file(dir / ("again_" + backend + ".ply")), read_file(dir / ("bad_" + backend + ".ply"))) << backend;
  }
}

// Strength 1e15, unnormalised, a stretch: exp(Ȳ) overflows at point 2 alone.
TEST(BadPoints, APointDeformedToNonFiniteStopsTheRun) {
  const fs::path dir = scratch("bad_points_overflow");
  write_text(dir / "tip.json", R"({ "version": 1, "blend": "lie",
    "weights": { "mode": "cutoff", "power": 2, "normalise": "none" },
    "probes": [
      { "name": "east", "radius": 3, "rest": { "position": [1.5, 0, 0] }, "pose": { "translate": [0.6, 0, 0.4] } },
      { "name": "tip", "radius": 0.5, "strength": 1e15, "rest": { "position": [10, 10, 10] },
        "pose": { "scale": [2, 2, 2] } } ] })");
  write_text(dir / "in.xyz", "0 0 0\n1 0 0\n10.1 10.1 10.1\n0 1 0\n");
  std::vector<std::string> backends = {"cpu", "simd"};
  if (have_vulkan(dir)) backends.push_back("vulkan");
  for (const std::string& backend : backends) {
    const auto r = run("deform " + (dir / "tip.json").string() + " " + (dir / "in.xyz").string() + " -o " +
                           (dir / "out.xyz").string() + " --backend " + backend,
                       dir);
    expect_one_error_line(r, (dir / "in.xyz").string() + ": point 2: deformed to a non-finite position (probe 'tip')");
    expect_only(dir, 2);  // no output, no temporary file
  }
}

}  // namespace
}  // namespace probedeform
