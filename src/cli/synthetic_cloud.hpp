#pragma once
// Seeded synthetic point clouds for `probedeform bench`, the same bytes on every machine
// and at every thread count: point i is drawn from its own counter-based random stream
// (splitmix64 of the seed and i), so the points can be generated in parallel.
//
//   uniform     uniform in the box [-1, 1]^3
//   sphere      uniform in the shell kShellInner <= |x| <= 1 about the origin
//   clustered   kClusters isotropic Gaussian blobs, centres uniform in [-0.8, 0.8]^3,
//               standard deviations uniform in [0.03, 0.12], each point in one blob
//
// And the probes' reach on such a cloud: with probe centres drawn from the cloud's own
// distribution p, a ball of radius r about a point x holds on average M ∫_ball p ≈
// M p(x) (4/3) π r³ probes. Averaged over the points that is M (4/3) π r³ / V, where
// V = 1 / E[p(x)] = 1 / ∫ p² is the cloud's volume (exactly its volume for the uniform
// shapes; (4π)^{3/2} σ³ for one Gaussian blob). So r = (3 V k / (4 π M))^{1/3} gives about
// k probes within reach of a point, whatever M.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace probedeform {

enum class CloudShape { Uniform, Sphere, Clustered };

std::optional<CloudShape> parse_cloud_shape(std::string_view name);  // uniform|sphere|clustered
std::string_view cloud_shape_name(CloudShape shape);

inline constexpr double kShellInner = 0.9;  // the sphere shell's inner radius (outer: 1)
inline constexpr int kClusters = 32;        // blobs of the clustered cloud

// Fills `xyz` (3N doubles, interleaved x0 y0 z0 x1 ...) with N points of `shape`: points
// first, first + 1, ... of the cloud of `seed` (the clustered cloud's blobs depend on the
// seed alone). Other ranges of the same seed are more points of the same distribution: the
// bench draws its probe centres from the range at kProbeStream.
void synthetic_cloud(CloudShape shape, std::uint64_t seed, std::uint64_t first, std::span<double> xyz);

inline constexpr std::uint64_t kProbeStream = std::uint64_t{1} << 62;

// V = 1 / ∫ p² of the cloud of `shape` drawn with `seed` (see above): 8 for the box,
// (4/3) π (1 - kShellInner³) for the shell; for the blobs, their overlaps neglected.
double cloud_volume(CloudShape shape, std::uint64_t seed);

// The radius r that puts about `in_reach` probe centres (drawn from the cloud) within r of
// a point of the cloud, for `probes` probes: r = (3 V in_reach / (4 π probes))^{1/3}.
double reach_radius(CloudShape shape, std::uint64_t seed, std::size_t probes, double in_reach);

}  // namespace probedeform
