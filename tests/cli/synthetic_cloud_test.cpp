// The bench's synthetic clouds (src/cli/synthetic_cloud.cpp): seeded and deterministic, each
// point its own stream, every shape where it says, and the reach radius's promise of about
// k probes within reach of a point.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli/synthetic_cloud.hpp"

namespace probedeform {
namespace {

constexpr CloudShape kShapes[] = {CloudShape::Uniform, CloudShape::Sphere, CloudShape::Clustered};

std::vector<double> cloud(CloudShape shape, std::uint64_t seed, std::uint64_t first, std::size_t n) {
  std::vector<double> xyz(3 * n);
  synthetic_cloud(shape, seed, first, xyz);
  return xyz;
}

TEST(SyntheticCloud, NamesRoundTrip) {
  for (CloudShape shape : kShapes) EXPECT_EQ(parse_cloud_shape(cloud_shape_name(shape)), shape);
  EXPECT_FALSE(parse_cloud_shape("torus"));
}

// Point i depends on the seed and i alone: a later range is the tail of a longer one, and
// the same call gives the same bytes (whatever TBB's threads do).
TEST(SyntheticCloud, DeterministicPointByPoint) {
  for (CloudShape shape : kShapes) {
    const auto whole = cloud(shape, 7, 0, 50'000);
    EXPECT_EQ(whole, cloud(shape, 7, 0, 50'000));
    const auto tail = cloud(shape, 7, 40'000, 10'000);
    EXPECT_TRUE(std::equal(tail.begin(), tail.end(), whole.begin() + 3 * 40'000));
    EXPECT_NE(whole, cloud(shape, 8, 0, 50'000));
  }
}

TEST(SyntheticCloud, EveryShapeWhereItSays) {
  const auto box = cloud(CloudShape::Uniform, 1, 0, 20'000);
  for (double v : box) EXPECT_TRUE(v >= -1.0 && v < 1.0);
  const auto shell = cloud(CloudShape::Sphere, 1, 0, 20'000);
  for (std::size_t i = 0; i < shell.size(); i += 3) {
    const double r = std::sqrt(shell[i] * shell[i] + shell[i + 1] * shell[i + 1] + shell[i + 2] * shell[i + 2]);
    EXPECT_TRUE(r >= kShellInner - 1e-12 && r <= 1.0 + 1e-12) << r;
  }
  // Blobs of σ <= 0.12 about centres in [-0.8, 0.8]³: within 6σ of the box, all of them.
  const auto blobs = cloud(CloudShape::Clustered, 1, 0, 20'000);
  for (double v : blobs) EXPECT_LT(std::abs(v), 0.8 + 6 * 0.12);
}

TEST(SyntheticCloud, VolumeOfTheUniformShapes) {
  EXPECT_DOUBLE_EQ(cloud_volume(CloudShape::Uniform, 1), 8.0);
  EXPECT_NEAR(cloud_volume(CloudShape::Sphere, 1), 4.0 / 3.0 * std::numbers::pi * (1 - 0.729), 1e-12);
}

// With probe centres drawn from the cloud, a point has about k of them within the reach
// radius (fewer near a boundary, where part of its ball is empty: hence the loose bounds).
TEST(SyntheticCloud, ReachRadiusPutsAboutEightProbesInReach) {
  constexpr std::size_t kProbes = 2000, kPoints = 2000;
  for (CloudShape shape : kShapes) {
    SCOPED_TRACE(std::string(cloud_shape_name(shape)));
    const double r = reach_radius(shape, 3, kProbes, 8.0);
    const auto probes = cloud(shape, 3, kProbeStream, kProbes);
    const auto points = cloud(shape, 3, 0, kPoints);
    std::size_t in_reach = 0;
    for (std::size_t i = 0; i < points.size(); i += 3) {
      for (std::size_t j = 0; j < probes.size(); j += 3) {
        double d2 = 0.0;
        for (int k = 0; k < 3; ++k) d2 += (points[i + k] - probes[j + k]) * (points[i + k] - probes[j + k]);
        in_reach += d2 < r * r;
      }
    }
    const double mean = static_cast<double>(in_reach) / kPoints;
    EXPECT_GT(mean, 4.0);
    EXPECT_LT(mean, 12.0);
    std::printf("%s: %.2f probes in reach on average\n", std::string(cloud_shape_name(shape)).c_str(), mean);
  }
}

}  // namespace
}  // namespace probedeform
