#include "deform/vertex_deformer.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "deform/lie_kernel.hpp"

namespace probedeform {

namespace {

// Points per TBB task: large enough that scheduling costs nothing next to 0.1 to 1 µs of
// blend per point, small enough to balance two to a few dozen cores. A multiple of
// detail::kLieBlock, so that the lie kernel's blocks are whole but for the last.
constexpr std::size_t kGrainPoints = 4096;
static_assert(kGrainPoints % detail::kLieBlock == 0);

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

// x', J v and J^-T n of point i.
void apply_map(const Affine& map, const PointBuffers& points, std::size_t i) {
  const Vec3 x = load(points.rest, i);
  store(points.deformed, i, map.apply(x));
  for (const auto& vectors : points.vectors) store(vectors, i, map.linear * load(vectors, i));
  for (const auto& normals : points.normals) {
    store(normals, i, transform_normal(map.linear, load(normals, i)));
  }
}

// Calls body(first, count, maps) for blocks of up to kLieBlock points of `range`, with the
// lie kernel's blended maps of those points.
template <class Body>
void for_each_lie_block(const detail::LieKernel& kernel, detail::LieKernel::Scratch& scratch,
                        const tbb::blocked_range<std::size_t>& range,
                        std::span<const double> rest, std::span<const double> mask, Body body) {
  std::array<Affine, detail::kLieBlock> maps;
  for (std::size_t first = range.begin(); first < range.end(); first += detail::kLieBlock) {
    const std::size_t count = std::min(detail::kLieBlock, range.end() - first);
    kernel.blend_block(rest, mask, first, count, scratch, maps);
    body(first, count, maps);
  }
}

void deform_points_lie(const DeformFrame& frame, const PointBuffers& points, std::size_t n) {
  const detail::LieKernel kernel(frame);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
    detail::LieKernel::Scratch scratch(kernel);
    for_each_lie_block(kernel, scratch, range, points.rest, points.mask,
                       [&](std::size_t first, std::size_t count, const auto& maps) {
      for (std::size_t b = 0; b < count; ++b) apply_map(maps[b], points, first + b);
    });
  });
}

void add_motion_velocity_lie(const DeformFrame& before, const DeformFrame& after, double fps,
                             std::span<const double> rest, std::span<const double> mask,
                             std::span<double> velocity) {
  const std::size_t n = rest.size() / 3;
  const detail::LieKernel kernel_before(before), kernel_after(after);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
    detail::LieKernel::Scratch scratch_before(kernel_before), scratch_after(kernel_after);
    std::array<Affine, detail::kLieBlock> maps_after;
    for_each_lie_block(kernel_before, scratch_before, range, rest, mask,
                       [&](std::size_t first, std::size_t count, const auto& maps_before) {
      kernel_after.blend_block(rest, mask, first, count, scratch_after, maps_after);
      for (std::size_t b = 0; b < count; ++b) {
        const std::size_t i = first + b;
        const Vec3 x = load(rest, i);
        const Vec3 x0 = maps_before[b].apply(x);
        const Vec3 x1 = maps_after[b].apply(x);
        store(velocity, i, load(velocity, i) + (x1 - x0) * fps);
      }
    });
  });
}

}  // namespace

// The cofactor matrix is det(J) J^-T, so only det's sign matters.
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

// The fast path and the plain path are chosen here, once: the lie kernel for the lie blend
// (deform/lie_kernel.hpp), the generic weights-then-blend() loop for every other mode.
void deform_points(const DeformFrame& frame, const PointBuffers& points) {
  if (frame.blend == BlendMode::Lie) {
    const std::size_t n = points.rest.size() / 3;
    assert(points.deformed.size() == 3 * n);
    assert(points.mask.empty() || points.mask.size() == n);
    deform_points_lie(frame, points, n);
    return;
  }
  detail::deform_points_generic(frame, points);
}

void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                         std::span<const double> rest, std::span<const double> mask,
                         std::span<double> velocity) {
  if (before.blend == BlendMode::Lie && after.blend == BlendMode::Lie) {
    assert(velocity.size() == rest.size());
    add_motion_velocity_lie(before, after, fps, rest, mask, velocity);
    return;
  }
  detail::add_motion_velocity_generic(before, after, fps, rest, mask, velocity);
}

namespace detail {

void deform_points_generic(const DeformFrame& frame, const PointBuffers& points) {
  const std::size_t n = points.rest.size() / 3;
  assert(points.deformed.size() == 3 * n);
  assert(points.mask.empty() || points.mask.size() == n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
    WeightScratch scratch(frame.probes.size());
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Vec3 x = load(points.rest, i);
      apply_map(blended_map(frame, x, point_scale(frame, points.mask, i), scratch), points, i);
    }
  });
}

void add_motion_velocity_generic(const DeformFrame& before, const DeformFrame& after, double fps,
                                 std::span<const double> rest, std::span<const double> mask,
                                 std::span<double> velocity) {
  const std::size_t n = rest.size() / 3;
  assert(velocity.size() == 3 * n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
    WeightScratch scratch_before(before.probes.size()), scratch_after(after.probes.size());
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Vec3 x = load(rest, i);
      const Vec3 x0 = blended_map(before, x, point_scale(before, mask, i), scratch_before).apply(x);
      const Vec3 x1 = blended_map(after, x, point_scale(after, mask, i), scratch_after).apply(x);
      store(velocity, i, load(velocity, i) + (x1 - x0) * fps);
    }
  });
}

}  // namespace detail

}  // namespace probedeform
