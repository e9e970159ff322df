// `--backend simd` from the command line (src/pipeline/backend.cpp, deform_command.cpp): the
// native float backend, close to the CPU reference on the assets, checked against it by
// --check, named in the unknown-backend error, the CPU reference for other blend modes
// (said once, on the log the backend was chosen with).
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"
#include "pipeline/backend.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::read_file;
using testing::run;
using testing::scratch;
namespace fs = std::filesystem;

std::string deform_args(const std::string& rig, const std::string& input, const fs::path& output) {
  return "deform " + asset("rigs/" + rig) + " " + asset(input) + " -o " + output.string();
}

// Float32: not the reference's bits, but within compare's default 1e-5 of the diagonal.
TEST(SimdBackend, OutputIsCloseToTheCpu) {
  const fs::path dir = scratch("simd_vs_cpu");
  const auto simd = run(deform_args("particles_six.json", "particles.ply", dir / "simd.ply") + " --backend simd", dir);
  ASSERT_EQ(simd.status, 0) << simd.err;
  ASSERT_EQ(run(deform_args("particles_six.json", "particles.ply", dir / "cpu.ply") + " --backend cpu", dir).status, 0);
  const auto r = run("compare " + (dir / "cpu.ply").string() + " " + (dir / "simd.ply").string() + " --json", dir);
  EXPECT_EQ(r.status, 0) << r.out;
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_GT(report["position"]["max"].get<double>(), 0.0);
}

// --check compares simd with the CPU reference: on the assets (every falloff they use,
// normalisations none and cap, a sequence, velocity from motion) within 1e-5.
TEST(SimdBackend, CheckPassesOnTheAssets) {
  const fs::path dir = scratch("simd_check");
  for (const auto& [rig, input] :
       {std::pair{"particles_six.json", "particles.ply"}, std::pair{"plate_bend.json", "plate.ply"},
        std::pair{"sphere_squash.json", "sphere.xyz"}}) {
    const auto r =
        run(deform_args(rig, input, dir / (std::string("out.") + fs::path(input).extension().string().substr(1))) +
                " --backend simd --check",
            dir);
    EXPECT_EQ(r.status, 0) << rig << ": " << r.err;
    EXPECT_NE(r.err.find("check passed"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("between simd ("), std::string::npos) << r.err;
  }
  const auto sequence = run("deform " + asset("rigs/tentacle_swirl.json") + " " + asset("tentacle.ply") + " -o " +
                                (dir / "t.####.ply").string() + " --frames 47-48 --backend simd --check",
                            dir);
  EXPECT_EQ(sequence.status, 0) << sequence.err;
  EXPECT_NE(sequence.err.find("check passed"), std::string::npos) << sequence.err;
  const auto motion = run(deform_args("particles_six.json", "particles.ply", dir / "m.ply") +
                              " --frame 2 --backend simd --check --velocity-from-motion",
                          dir);
  EXPECT_EQ(motion.status, 0) << motion.err;
  EXPECT_NE(motion.err.find("check passed"), std::string::npos) << motion.err;
}

// The error for an unknown backend lists every backend; --device is for Vulkan only.
TEST(SimdBackend, UnknownBackendListsSimd) {
  const fs::path dir = scratch("simd_unknown");
  const auto r = run(deform_args("plate_bend.json", "plate.ply", dir / "o.ply") + " --backend avx", dir);
  expect_one_error_line(r, "--backend");
  EXPECT_NE(r.err.find("vulkan, simd or cpu"), std::string::npos) << r.err;
  expect_one_error_line(
      run(deform_args("plate_bend.json", "plate.ply", dir / "o.ply") + " --backend simd --device 0", dir), "--device");
}

// A blend mode other than lie runs the CPU reference, said once: the CPU's bytes.
TEST(SimdBackend, OtherBlendModesTakeTheCpuReference) {
  const fs::path dir = scratch("simd_linear");
  const auto simd =
      run(deform_args("particles_six.json", "particles.ply", dir / "simd.ply") + " --backend simd --blend linear", dir);
  ASSERT_EQ(simd.status, 0) << simd.err;
  const std::string note = "runs on the CPU reference";
  const auto first = simd.err.find(note);
  ASSERT_NE(first, std::string::npos) << simd.err;
  EXPECT_EQ(simd.err.find(note, first + 1), std::string::npos) << simd.err;
  ASSERT_EQ(
      run(deform_args("particles_six.json", "particles.ply", dir / "cpu.ply") + " --backend cpu --blend linear", dir)
          .status,
      0);
  EXPECT_TRUE(read_file(dir / "simd.ply") == read_file(dir / "cpu.ply"));
}

// The note goes to the stream that Backend::choose was given (bench and deform pass their
// logs), not straight to stderr, and once however many calls need the reference.
TEST(SimdBackend, NotesTheCpuReferenceOnceOnItsLog) {
  std::ostringstream log;
  Backend backend = Backend::choose({"simd", std::nullopt}, log);
  ASSERT_TRUE(backend.is_simd());
  const std::vector<double> rest = {1.0, 2.0, 3.0};
  std::vector<double> deformed(rest.size()), velocity(rest.size());
  ::testing::internal::CaptureStderr();
  backend.deform_points(DeformFrame{}, {rest, deformed, {}, {}, {}});  // lie: nothing to say
  EXPECT_EQ(log.str(), "");
  DeformFrame linear;
  linear.blend = BlendMode::Linear;
  backend.deform_points(linear, {rest, deformed, {}, {}, {}});
  backend.deform_points(linear, {rest, deformed, {}, {}, {}});
  backend.add_motion_velocity(linear, linear, 24.0, rest, {}, velocity);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(log.str(), "probedeform: note: --backend simd blends lie only; linear runs on the CPU reference\n");
}

// The mesh deformer stays on the CPU, and says so, as for --backend vulkan.
TEST(SimdBackend, MeshDeformerNotesTheCpu) {
  const fs::path dir = scratch("simd_arap");
  const auto r = run(deform_args("pillar_twist.json", "pillar.ply", dir / "arap.ply") + " --arap --backend simd", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("the mesh deformer runs on the CPU"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace probedeform
