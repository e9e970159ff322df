// The Vulkan backend's points that stand alone and its bytes (src/gpu/gpu_deformer.cpp;
// deform/point_isolation.hpp), in chunks of 256 points so that a few hundred points span
// several (lavapipe here: small and quick):
//  - NaN, +Inf, -Inf, 1e308 and -2^61 coordinates and a NaN mask, first, in the middle and
//    last of a chunk and of the call, by the straight-line shader and with the probe grid,
//    deforming and adding velocity: support/bad_points.hpp's checks;
//  - the same bytes in chunks of 256 as in one chunk, and from run to run;
//  - a point the rig deforms to a non-finite position stops the call, naming it and the probe.
#include <gtest/gtest.h>

#include <cstring>
#include <optional>

#include "deform/non_finite_point.hpp"
#include "gpu/gpu_deformer.hpp"
#include "support/bad_points.hpp"

namespace probedeform {
namespace {

using testing::BadCloud;
using testing::RandomGeometry;

constexpr std::size_t kChunk = 256;
const std::vector<std::size_t> kPlaces = {0, kChunk, kChunk + kChunk / 2 + 1, 2 * kChunk - 1, 3 * kChunk};

// Created once (pipelines take a while on lavapipe), destroyed before the driver unloads.
struct Deformers {
  std::optional<gpu::Result<gpu::GpuDeformer>> chunked, whole;
};

Deformers& deformers() {
  static Deformers shared;
  return shared;
}

class ReleaseDeformers : public ::testing::Environment {
 public:
  void TearDown() override {
    deformers().chunked.reset();
    deformers().whole.reset();
  }
};

[[maybe_unused]] ::testing::Environment* const kRelease = ::testing::AddGlobalTestEnvironment(new ReleaseDeformers);

class GpuBadPoints : public ::testing::Test {
 protected:
  void SetUp() override {
    Deformers& d = deformers();
    if (!d.chunked) {
      gpu::GpuOptions options;
      options.chunk_points = kChunk;
      d.chunked.emplace(gpu::GpuDeformer::create(options));
      d.whole.emplace(gpu::GpuDeformer::create());
    }
    if (!*d.chunked) GTEST_SKIP() << "no Vulkan device: " << d.chunked->reason();
  }

  static gpu::GpuDeformer& chunked() { return deformers().chunked->value(); }
  static gpu::GpuDeformer& whole() { return deformers().whole->value(); }

  static testing::DeformCall deform_on(gpu::GpuDeformer& deformer) {
    return [&deformer](const DeformFrame& frame, const PointBuffers& points) {
      (void)deformer.deform_points(frame, points);
    };
  }
  static testing::VelocityCall velocity_on(gpu::GpuDeformer& deformer) {
    return [&deformer](const DeformFrame& before, const DeformFrame& after, double fps, std::span<const double> rest,
                       std::span<const double> mask, std::span<double> velocity) {
      (void)deformer.add_motion_velocity(before, after, fps, rest, mask, velocity);
    };
  }
};

TEST_F(GpuBadPoints, EachPointStandsAlone) {
  RandomGeometry random(11);
  const DeformFrame probes = testing::lie_frame(random, 8);
  // 64 probes, cutoff weights: the shader's probe grid.
  const DeformFrame lattice = testing::lattice_frame(random, 4);
  const BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -1.5, 4.5);
  chunked().reset_timings();
  testing::expect_each_point_stands_alone(deform_on(chunked()), probes, cloud, kPlaces, "straight line");
  EXPECT_EQ(chunked().timings().grid_chunks, 0u);
  testing::expect_each_point_stands_alone(deform_on(chunked()), lattice, cloud, kPlaces, "grid");
  EXPECT_GT(chunked().timings().grid_chunks, 0u);
}

TEST_F(GpuBadPoints, EachVelocityStandsAlone) {
  RandomGeometry random(12);
  const DeformFrame probes = testing::lie_frame(random, 8);
  const BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -2.0, 2.0);
  testing::expect_each_velocity_stands_alone(velocity_on(chunked()), probes, testing::moved_frame(probes, random),
                                             cloud, kPlaces, "velocity");
}

// The origin is the rig's, the same for every chunk: 256 points a chunk give one chunk's
// bytes, run after run, and the grid's order of visit changes none.
TEST_F(GpuBadPoints, SameBytesInAnyChunksAndRun) {
  RandomGeometry random(13);
  const BadCloud cloud = testing::random_bad_cloud(random, 10 * kChunk + 3, -1.5, 4.5);
  for (const DeformFrame& frame : {testing::lie_frame(random, 8), testing::lattice_frame(random, 4)}) {
    const testing::BadResult one = testing::deform_cloud(deform_on(whole()), frame, cloud);
    for (int run = 0; run < 2; ++run) {
      const testing::BadResult many = testing::deform_cloud(deform_on(chunked()), frame, cloud);
      EXPECT_EQ(std::memcmp(many.positions.data(), one.positions.data(), one.positions.size() * sizeof(double)), 0);
      EXPECT_EQ(many.vectors, one.vectors);
      EXPECT_EQ(many.normals, one.normals);
    }
  }
}

TEST_F(GpuBadPoints, APointDeformedToNonFiniteIsNamed) {
  RandomGeometry random(14);
  const DeformFrame frame = testing::overflowing_frame(random, 8);
  BadCloud cloud = testing::random_bad_cloud(random, 2 * kChunk, -2.0, 2.0);
  const std::size_t k = kChunk + 5;
  testing::put_at_the_tip(cloud, k);
  try {
    (void)testing::deform_cloud(deform_on(chunked()), frame, cloud);
    ADD_FAILURE() << "no error";
  } catch (const NonFinitePointError& error) {
    EXPECT_EQ(std::string(error.what()),
              "point " + std::to_string(k) + ": deformed to a non-finite position (probe 'tip')");
  }
  try {
    (void)testing::velocity_of(velocity_on(chunked()), testing::lie_frame(random, 8), frame, cloud);
    ADD_FAILURE() << "no velocity error";
  } catch (const NonFinitePointError& error) {
    EXPECT_EQ(std::string(error.what()),
              "point " + std::to_string(k) + ": deformed to a non-finite velocity (probe 'tip')");
  }
}

}  // namespace
}  // namespace probedeform
