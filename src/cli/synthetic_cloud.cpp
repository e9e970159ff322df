#include "cli/synthetic_cloud.hpp"

#include <array>
#include <cassert>
#include <cmath>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "util/seeded_random.hpp"

namespace probedeform {

namespace {

// Points per TBB task: a few hundred microseconds of work.
constexpr std::size_t kGrain = std::size_t{1} << 14;

struct Blob {
  std::array<double, 3> centre{};
  double sigma = 0.0;
};

// The clustered cloud's blobs, from the stream just below the points' (index 2^63 + k).
std::array<Blob, kClusters> blobs_of(std::uint64_t seed) {
  std::array<Blob, kClusters> blobs;
  for (int k = 0; k < kClusters; ++k) {
    SeededRandom random(seed, (std::uint64_t{1} << 63) + static_cast<std::uint64_t>(k));
    for (double& c : blobs[k].centre) c = random.uniform(-0.8, 0.8);
    blobs[k].sigma = random.uniform(0.03, 0.12);
  }
  return blobs;
}

}  // namespace

std::optional<CloudShape> parse_cloud_shape(std::string_view name) {
  if (name == "uniform") return CloudShape::Uniform;
  if (name == "sphere") return CloudShape::Sphere;
  if (name == "clustered") return CloudShape::Clustered;
  return std::nullopt;
}

std::string_view cloud_shape_name(CloudShape shape) {
  switch (shape) {
    case CloudShape::Uniform:
      return "uniform";
    case CloudShape::Sphere:
      return "sphere";
    case CloudShape::Clustered:
      return "clustered";
  }
  return "uniform";
}

void synthetic_cloud(CloudShape shape, std::uint64_t seed, std::uint64_t first, std::span<double> xyz) {
  assert(xyz.size() % 3 == 0);
  const std::size_t n = xyz.size() / 3;
  const std::array<Blob, kClusters> blobs = blobs_of(seed);
  constexpr double kInnerCubed = kShellInner * kShellInner * kShellInner;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      SeededRandom random(seed, first + i);
      double* p = &xyz[3 * i];
      switch (shape) {
        case CloudShape::Uniform:
          for (int k = 0; k < 3; ++k) p[k] = random.uniform(-1.0, 1.0);
          break;
        case CloudShape::Sphere: {
          // A direction (a normal vector, normalised), and the radius whose cube is
          // uniform in [inner³, 1]: uniform in the shell's volume.
          double d[3], length = 0.0;
          do {
            length = 0.0;
            for (double& c : d) {
              c = random.normal();
              length += c * c;
            }
          } while (length < 1e-24);
          const double radius = std::cbrt(kInnerCubed + (1.0 - kInnerCubed) * random.uniform());
          for (int k = 0; k < 3; ++k) p[k] = radius * d[k] / std::sqrt(length);
          break;
        }
        case CloudShape::Clustered: {
          const Blob& blob = blobs[static_cast<std::size_t>(random.uniform() * kClusters) % kClusters];
          for (int k = 0; k < 3; ++k) p[k] = blob.centre[k] + blob.sigma * random.normal();
          break;
        }
      }
    }
  });
}

double cloud_volume(CloudShape shape, std::uint64_t seed) {
  switch (shape) {
    case CloudShape::Uniform:
      return 8.0;
    case CloudShape::Sphere:
      return 4.0 / 3.0 * std::numbers::pi * (1.0 - kShellInner * kShellInner * kShellInner);
    case CloudShape::Clustered: {
      // ∫ p² of an equal mixture of K blobs that do not overlap: Σ_k (1/K)² / ((4π)^{3/2} σ_k³).
      double integral = 0.0;
      for (const Blob& blob : blobs_of(seed)) {
        integral += 1.0 / (kClusters * kClusters * std::pow(4.0 * std::numbers::pi, 1.5) * std::pow(blob.sigma, 3));
      }
      return 1.0 / integral;
    }
  }
  return 8.0;
}

double reach_radius(CloudShape shape, std::uint64_t seed, std::size_t probes, double in_reach) {
  return std::cbrt(3.0 * cloud_volume(shape, seed) * in_reach / (4.0 * std::numbers::pi * static_cast<double>(probes)));
}

}  // namespace probedeform
