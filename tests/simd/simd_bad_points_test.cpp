// The simd backend's points that stand alone and its bytes (src/simd/simd_deformer.cpp,
// simd_kernel.inc; deform/point_isolation.hpp), for every instruction set this machine
// runs, by brute force and with the probe grid, deforming and adding velocity:
//  - NaN, +Inf, -Inf, 1e308 and -2^61 coordinates and a NaN mask, first, in the middle and
//    last of a task's chunk and of the call: support/bad_points.hpp's checks;
//  - the same bytes with one thread and with two, and from run to run, over many chunks;
//  - a point the rig deforms to a non-finite position stops the call, naming it and the probe.
#include <tbb/global_control.h>

#include <gtest/gtest.h>

#include "deform/non_finite_point.hpp"
#include "simd/simd_deformer.hpp"
#include "support/bad_points.hpp"

namespace probedeform {
namespace {

using simd::Isa;
using testing::BadCloud;
using testing::RandomGeometry;

constexpr std::size_t kChunk = 4096;  // simd_deformer.cpp's points a task
// Indices of the inserted point in a cloud of 3 chunks: first of the call, first, middle and
// last of the second chunk, last of the call.
const std::vector<std::size_t> kPlaces = {0, kChunk, kChunk + kChunk / 2 + 1, 2 * kChunk - 1, 3 * kChunk};

testing::DeformCall simd_deform(Isa isa, probedeform::detail::ProbeSearch search) {
  return [isa, search](const DeformFrame& frame, const PointBuffers& points) {
    (void)simd::SimdDeformer(isa, search).deform_points(frame, points);
  };
}

testing::VelocityCall simd_velocity(Isa isa, probedeform::detail::ProbeSearch search) {
  return [isa, search](const DeformFrame& before, const DeformFrame& after, double fps, std::span<const double> rest,
                       std::span<const double> mask, std::span<double> velocity) {
    (void)simd::SimdDeformer(isa, search).add_motion_velocity(before, after, fps, rest, mask, velocity);
  };
}

std::string name_of(Isa isa) { return std::string(simd::isa_name(isa)); }

class SimdBadPoints : public ::testing::TestWithParam<Isa> {};

TEST_P(SimdBadPoints, EachPointStandsAloneByBruteForce) {
  RandomGeometry random(1);
  const DeformFrame frame = testing::lie_frame(random, 8);
  const BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -2.0, 2.0);
  testing::expect_each_point_stands_alone(simd_deform(GetParam(), probedeform::detail::ProbeSearch::BruteForce), frame,
                                          cloud, kPlaces, name_of(GetParam()) + ", brute force");
}

// 125 probes with cutoff weights, the cloud partly outside their reach.
TEST_P(SimdBadPoints, EachPointStandsAloneWithTheGrid) {
  RandomGeometry random(2);
  const DeformFrame frame = testing::lattice_frame(random, 5);
  const BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -1.5, 5.5);
  testing::expect_each_point_stands_alone(simd_deform(GetParam(), probedeform::detail::ProbeSearch::Grid), frame, cloud,
                                          kPlaces, name_of(GetParam()) + ", grid");
}

TEST_P(SimdBadPoints, EachVelocityStandsAlone) {
  RandomGeometry random(3);
  const DeformFrame probes = testing::lie_frame(random, 8), lattice = testing::lattice_frame(random, 5);
  const BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -1.5, 4.5);
  const std::string isa = name_of(GetParam());
  testing::expect_each_velocity_stands_alone(simd_velocity(GetParam(), probedeform::detail::ProbeSearch::BruteForce),
                                             probes, testing::moved_frame(probes, random), cloud, kPlaces,
                                             isa + ", brute force");
  const auto grid = simd_velocity(GetParam(), probedeform::detail::ProbeSearch::Grid);
  testing::expect_each_velocity_stands_alone(grid, lattice, testing::moved_frame(lattice, random), cloud, kPlaces,
                                             isa + ", grid, spheres still");
  testing::expect_each_velocity_stands_alone(grid, lattice, testing::moved_frame(lattice, random, true), cloud, kPlaces,
                                             isa + ", grid, spheres moved");
}

// Every point left alone: nothing blended, nothing thrown.
TEST_P(SimdBadPoints, OnlyBadPoints) {
  RandomGeometry random(4);
  const DeformFrame frame = testing::lie_frame(random, 8);
  BadCloud cloud = testing::random_bad_cloud(random, 100, -2.0, 2.0);
  for (std::size_t i = 0; i < cloud.size(); ++i) cloud.rest[3 * i + i % 3] = testing::kBadCoordinates[i % 3];
  const testing::BadResult r =
      testing::deform_cloud(simd_deform(GetParam(), probedeform::detail::ProbeSearch::Automatic), frame, cloud);
  EXPECT_EQ(std::memcmp(r.positions.data(), cloud.rest.data(), cloud.rest.size() * sizeof(double)), 0);
  EXPECT_EQ(r.vectors, cloud.vectors);
  EXPECT_EQ(r.normals, cloud.normals);
}

// A point's local origin is the rig's, or its cell's: the bytes do not follow the threads,
// the chunks TBB cuts, or the run. 40 chunks.
TEST_P(SimdBadPoints, SameBytesOnEveryThreadCountAndRun) {
  RandomGeometry random(5);
  const DeformFrame probes = testing::lie_frame(random, 8), lattice = testing::lattice_frame(random, 6);
  const DeformFrame moved = testing::moved_frame(lattice, random, true);
  const BadCloud cloud = testing::random_bad_cloud(random, 40 * kChunk + 17, -1.0, 6.0);
  for (const auto search : {probedeform::detail::ProbeSearch::BruteForce, probedeform::detail::ProbeSearch::Grid}) {
    const DeformFrame& frame = search == probedeform::detail::ProbeSearch::Grid ? lattice : probes;
    const std::string what =
        name_of(GetParam()) + (search == probedeform::detail::ProbeSearch::Grid ? ", grid" : ", brute force");
    std::vector<testing::BadResult> deformed;
    std::vector<std::vector<double>> velocities;
    for (const int threads : {1, 2, 1, 2}) {
      const tbb::global_control control(tbb::global_control::max_allowed_parallelism,
                                        static_cast<std::size_t>(threads));
      deformed.push_back(testing::deform_cloud(simd_deform(GetParam(), search), frame, cloud));
      velocities.push_back(testing::velocity_of(simd_velocity(GetParam(), search), frame, moved, cloud));
    }
    for (std::size_t k = 1; k < deformed.size(); ++k) {
      EXPECT_EQ(std::memcmp(deformed[k].positions.data(), deformed[0].positions.data(),
                            deformed[0].positions.size() * sizeof(double)),
                0)
          << what << ", run " << k;
      EXPECT_EQ(deformed[k].vectors, deformed[0].vectors) << what << ", run " << k;
      EXPECT_EQ(deformed[k].normals, deformed[0].normals) << what << ", run " << k;
      EXPECT_EQ(velocities[k], velocities[0]) << what << ", velocity, run " << k;
    }
  }
}

// support/bad_points.hpp's overflowing_frame: the one point within its tip's reach is named,
// with the probe.
TEST_P(SimdBadPoints, APointDeformedToNonFiniteIsNamed) {
  RandomGeometry random(6);
  const DeformFrame frame = testing::overflowing_frame(random, 8);
  BadCloud cloud = testing::random_bad_cloud(random, 2 * kChunk, -2.0, 2.0);
  const std::size_t k = kChunk + 5;
  testing::put_at_the_tip(cloud, k);
  for (const auto search : {probedeform::detail::ProbeSearch::BruteForce, probedeform::detail::ProbeSearch::Grid}) {
    try {
      (void)testing::deform_cloud(simd_deform(GetParam(), search), frame, cloud);
      ADD_FAILURE() << name_of(GetParam()) << ": no error";
    } catch (const NonFinitePointError& error) {
      EXPECT_EQ(error.point(), k);
      EXPECT_EQ(error.probe(), "tip");
      EXPECT_EQ(std::string(error.what()),
                "point " + std::to_string(k) + ": deformed to a non-finite position (probe 'tip')");
    }
    try {
      (void)testing::velocity_of(simd_velocity(GetParam(), search), testing::lie_frame(random, 8), frame, cloud);
      ADD_FAILURE() << name_of(GetParam()) << ": no velocity error";
    } catch (const NonFinitePointError& error) {
      EXPECT_EQ(error.point(), k);
      EXPECT_EQ(error.result(), "velocity");
      EXPECT_EQ(error.probe(), "tip");
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SupportedIsas, SimdBadPoints,
                         ::testing::ValuesIn(simd::detail::supported_isas().begin(),
                                             simd::detail::supported_isas().end()),
                         [](const ::testing::TestParamInfo<Isa>& param) { return name_of(param.param); });

}  // namespace
}  // namespace probedeform
