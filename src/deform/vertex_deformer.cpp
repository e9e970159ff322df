#include "deform/vertex_deformer.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace probedeform {

namespace {

// Points per TBB task: large enough that scheduling costs nothing next to ~1 µs of blend
// per point, small enough to balance two to a few dozen cores.
constexpr std::size_t kGrainPoints = 4096;

// Per-task scratch for the weights of one point: squared distances and three components.
struct WeightScratch {
  explicit WeightScratch(std::size_t probes)
      : distances(probes), rotation(probes), stretch(probes), translation(probes) {}
  std::vector<double> distances, rotation, stretch, translation;
};

Vec3 load(std::span<const double> xyz, std::size_t i) {
  return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
}

void store(std::span<double> xyz, std::size_t i, const Vec3& v) {
  xyz[3 * i] = v.x();
  xyz[3 * i + 1] = v.y();
  xyz[3 * i + 2] = v.z();
}

// The blended map at x: weights per component (one shared vector when the rig's three
// ramps are the same), then the blend.
Affine blended_map(const DeformFrame& frame, const Vec3& x, double scale, WeightScratch& s) {
  const WeightConfig& config = frame.weights;
  point_weights(config.rotation, frame.weight_probes, x, scale, s.distances, s.rotation);
  BlendWeights weights{s.rotation, s.rotation, s.rotation};
  if (!config.components_equal()) {
    point_weights(config.stretch, frame.weight_probes, x, scale, s.distances, s.stretch);
    point_weights(config.translation, frame.weight_probes, x, scale, s.distances, s.translation);
    weights.stretch = s.stretch;
    weights.translation = s.translation;
  }
  return blend(frame.blend, frame.probes, weights);
}

double point_scale(const DeformFrame& frame, std::span<const double> mask, std::size_t i) {
  const double m = mask.empty() ? 1.0 : std::clamp(mask[i], 0.0, 1.0);
  return m * frame.weights.envelope;
}

// J^-T n renormalised: the cofactor matrix is det(J) J^-T, so only det's sign matters.
Vec3 transform_normal(const Mat3& j, const Vec3& n) {
  Mat3 cofactor;
  cofactor.col(0) = j.col(1).cross(j.col(2));
  cofactor.col(1) = j.col(2).cross(j.col(0));
  cofactor.col(2) = j.col(0).cross(j.col(1));
  Vec3 result = cofactor * n;
  if (j.determinant() < 0.0) result = -result;
  const double length = result.norm();
  return length > 0.0 ? Vec3(result / length) : result;
}

}  // namespace

void deform_points(const DeformFrame& frame, const PointBuffers& points) {
  const std::size_t n = points.rest.size() / 3;
  assert(points.deformed.size() == 3 * n);
  assert(points.mask.empty() || points.mask.size() == n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
    WeightScratch scratch(frame.probes.size());
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Vec3 x = load(points.rest, i);
      const Affine map = blended_map(frame, x, point_scale(frame, points.mask, i), scratch);
      store(points.deformed, i, map.apply(x));
      for (const auto& vectors : points.vectors) store(vectors, i, map.linear * load(vectors, i));
      for (const auto& normals : points.normals) {
        store(normals, i, transform_normal(map.linear, load(normals, i)));
      }
    }
  });
}

void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                         std::span<const double> rest, std::span<const double> mask,
                         std::span<double> velocity) {
  const std::size_t n = rest.size() / 3;
  assert(velocity.size() == 3 * n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
    WeightScratch scratch(before.probes.size());
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Vec3 x = load(rest, i);
      const Vec3 x0 = blended_map(before, x, point_scale(before, mask, i), scratch).apply(x);
      const Vec3 x1 = blended_map(after, x, point_scale(after, mask, i), scratch).apply(x);
      store(velocity, i, load(velocity, i) + (x1 - x0) * fps);
    }
  });
}

}  // namespace probedeform
