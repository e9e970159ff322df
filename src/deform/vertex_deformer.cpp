#include "deform/vertex_deformer.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "deform/lie_kernel.hpp"
#include "deform/point_scale.hpp"
#include "math/attribute_rules.hpp"
#include "math/lanes.hpp"
#include "math/polar.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform {

namespace {

// Points per TBB task: large enough that scheduling costs nothing next to 0.1 to 1 µs of
// blend per point, small enough to balance two to a few dozen cores. A multiple of
// detail::kLieBlock, so that the lie kernel's blocks are whole but for the last.
constexpr std::size_t kGrainPoints = 4096;
static_assert(kGrainPoints % detail::kLieBlock == 0);

// Where a probe counts as near a point with a grid: see lie_kernel.cpp's kNearSlack.
constexpr double kNearSlack = 1e-9;
// With a grid, the generic path gathers the probes near this many consecutive points (in
// grid order) at a time: the union of their cells' lists and the test of each listed probe's
// reach against all of the group's points at once (a bit mask a probe) are shared by the
// group; each point then weighs and blends only the probes whose reach holds it (the sparse
// blend(), no copy of their blend data). 16 was measured when blend() ran over the whole
// group's probes (many_probes/linear/grid/probes:10000, 200k points, best of 4: 16 points
// 1.21M points/s, 32: 1.07M; 8 slower than 32 before the per-point masks).
constexpr std::size_t kGenericGroup = 16;
constexpr std::size_t kGroupBlocks = kGenericGroup / detail::kLanes;
static_assert(kGenericGroup % detail::kLanes == 0);
using GroupMask = std::uint32_t;  // one bit a point of a group
static_assert(kGenericGroup <= 32);

Vec3 load(std::span<const double> xyz, std::size_t i) { return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}; }

void store(std::span<double> xyz, std::size_t i, const Vec3& v) {
  xyz[3 * i] = v.x();
  xyz[3 * i + 1] = v.y();
  xyz[3 * i + 2] = v.z();
}

// The generic path's blended map at a point for one frame: weights per component (one
// shared vector when the rig's three ramps are the same), then blend(). Over every probe;
// or, with a grid, over the probes near the point: gather() lists the probes near a group of
// points (the union of their cells' lists, less those whose sphere of reach, grown by
// kNearSlack, holds none of them) with a bit mask a probe of the points whose reach holds
// it; a point's weights come from point_weights over the ones of its bit, in the order of
// the list, and the sparse blend() runs over those alone. Every probe left out has weight
// exactly 0 at the point and the order is kept, so every sum of blend() is the same, and so
// is quat's and dq's first weighted probe (math/blend.hpp).
class GenericBlend {
 public:
  GenericBlend(const DeformFrame& frame, const ProbeGrid* grid) : frame_(frame), grid_(grid) {
    if (grid_ == nullptr) return;
    const double factor = reach_factor(frame.weights).value();
    reach2_.resize(frame.weight_probes.size());
    for (std::size_t i = 0; i < reach2_.size(); ++i) {
      const double reach = (1.0 + kNearSlack) * factor * frame.weight_probes[i].radius;
      reach2_[i] = reach * reach;
    }
  }

  // Per-task scratch, sized to the probes (brute force) or to the longest union of a
  // group's cells' lists.
  struct Scratch {
    explicit Scratch(const GenericBlend& blend) {
      const std::size_t probes = blend.frame_.probes.size();
      const std::size_t n =
          blend.grid_ == nullptr
              ? probes
              : std::max<std::size_t>(1, std::min(probes, kGenericGroup * blend.grid_->max_cell_probes()));
      for (auto* column : {&distances, &rotation, &stretch, &translation}) column->resize(n);
      if (blend.grid_ == nullptr) return;
      for (auto* list : {&union_probes, &merged, &near}) list->reserve(n);
      near_points.reserve(n);
      point_indices.resize(n);
      point_probes.resize(n);
    }
    std::vector<double> distances, rotation, stretch, translation;
    // With a grid: the union, a merge buffer, the probes near the group and which of its
    // points each reaches; the ones that reach the point, and their weight data.
    std::vector<std::uint32_t> union_probes, merged, near;
    std::vector<GroupMask> near_points;  // per near probe: bit k for the group's point k
    std::vector<std::uint32_t> point_indices;
    std::vector<WeightProbe> point_probes;
  };

  // With a grid: the probes near points rest[3 group[k] ..]; then operator() serves those
  // points (and blends over these probes alone).
  void gather(std::span<const double> rest, std::span<const std::size_t> group, Scratch& s) const {
    if (grid_ == nullptr) return;
    // The group's points as blocks of Lanes (the last point repeated to fill them).
    std::array<std::int64_t, kGenericGroup> cells{};
    std::array<detail::Lanes, kGroupBlocks> x, y, z;
    for (std::size_t k = 0; k < kGenericGroup; ++k) {
      const Vec3 p = load(rest, group[std::min(k, group.size() - 1)]);
      if (k < group.size()) cells[k] = grid_->cell_of(p);
      const auto lane = static_cast<Eigen::Index>(k % detail::kLanes);
      x[k / detail::kLanes][lane] = p.x();
      y[k / detail::kLanes][lane] = p.y();
      z[k / detail::kLanes][lane] = p.z();
    }
    const std::span<const std::uint32_t> candidates =
        grid_->union_of_cells(std::span(cells).first(group.size()), s.union_probes, s.merged);
    // Near: in the grown reach of some point of the group; bit k for the group's point k.
    s.near.resize(candidates.size());
    s.near_points.resize(candidates.size());
    std::size_t near = 0;
    for (const std::uint32_t i : candidates) {
      const Vec3& c = frame_.weight_probes[i].centre;
      GroupMask points = 0;
      for (std::size_t b = 0; b < kGroupBlocks; ++b) {
        const auto inside = ((x[b] - c.x()).square() + (y[b] - c.y()).square() + (z[b] - c.z()).square()) < reach2_[i];
        for (std::size_t lane = 0; lane < detail::kLanes; ++lane) {
          points |= GroupMask{inside[static_cast<Eigen::Index>(lane)]} << (b * detail::kLanes + lane);
        }
      }
      s.near[near] = i;  // branch-free, as in operator()
      s.near_points[near] = points;
      near += points != 0 ? 1 : 0;
    }
    s.near.resize(near);
    s.near_points.resize(near);
  }

  // The map at x, the group's point `k` (any k without a grid).
  Affine operator()(std::size_t k, const Vec3& x, double scale, Scratch& s) const {
    if (grid_ == nullptr) {
      return blend(frame_.blend, frame_.probes, weigh(frame_.weight_probes, x, scale, s));
    }
    // The near probes whose reach holds x, in the order of the list. Branch-free: which
    // probes reach which point is as good as random to the predictor.
    std::size_t m = 0;
    for (std::size_t j = 0; j < s.near.size(); ++j) {
      s.point_indices[m] = s.near[j];
      m += s.near_points[j] >> k & 1u;
    }
    const std::span<const std::uint32_t> indices = std::span(s.point_indices).first(m);
    for (std::size_t j = 0; j < m; ++j) s.point_probes[j] = frame_.weight_probes[indices[j]];
    return blend(frame_.blend, frame_.probes, indices, weigh(std::span(s.point_probes).first(m), x, scale, s));
  }

 private:
  // The weights at x of `probes` (every probe, or the ones that reach x), one entry a probe
  // in each component, in s's columns.
  BlendWeights weigh(std::span<const WeightProbe> probes, const Vec3& x, double scale, Scratch& s) const {
    const std::size_t n = probes.size();
    const std::span<double> distances = std::span(s.distances).first(n);
    const std::span<double> rotation = std::span(s.rotation).first(n);
    const WeightConfig& config = frame_.weights;
    point_weights(config.rotation, probes, x, scale, distances, rotation);
    BlendWeights weights{rotation, rotation, rotation};
    if (!config.components_equal()) {
      const std::span<double> stretch = std::span(s.stretch).first(n);
      const std::span<double> translation = std::span(s.translation).first(n);
      point_weights(config.stretch, probes, x, scale, distances, stretch);
      point_weights(config.translation, probes, x, scale, distances, translation);
      weights.stretch = stretch;
      weights.translation = translation;
    }
    return weights;
  }

  const DeformFrame& frame_;
  const ProbeGrid* grid_;
  std::vector<double> reach2_;  // with a grid: the squared reach, grown by kNearSlack
};

void store_rows(std::span<double> rows, std::size_t i, const Mat3& m) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) rows[9 * i + static_cast<std::size_t>(3 * r + c)] = m(r, c);
  }
}

// x', J v and J^-T n of point i, at x = its rest position; J and R_J where asked for. By
// math/attribute_rules.hpp's rules, so that where J is exactly the identity every value keeps
// its bits (-0 included).
// `rotation`: R_J where the blend knows it (lie), else nullptr (the polar factor of J).
void apply_map(const Affine& map, const Vec3& x, const PointBuffers& points, std::size_t i,
               const Mat3* rotation = nullptr) {
  store(points.deformed, i, deform_point(map, x));
  for (const auto& vectors : points.vectors) store(vectors, i, deform_vector(map.linear, load(vectors, i)));
  for (const auto& normals : points.normals) {
    store(normals, i, transform_normal(map.linear, load(normals, i)));
  }
  if (!points.linear_maps.empty()) store_rows(points.linear_maps, i, map.linear);
  if (!points.rotations.empty()) {
    store_rows(points.rotations, i, rotation != nullptr ? *rotation : polar_decompose(map.linear).rotation);
  }
}

// The grid for one call, or none (brute force): see detail::ProbeSearch.
std::optional<ProbeGrid> make_grid(const DeformFrame& frame, detail::ProbeSearch search, std::size_t points) {
  const std::optional<double> factor = grid_reach_factor(frame, search, points, detail::kGridMinProbes);
  if (!factor) return {};
  return ProbeGrid(frame.weight_probes, *factor);
}

const ProbeGrid* pointer(const std::optional<ProbeGrid>& grid) { return grid ? &*grid : nullptr; }

// The order a call visits the points in (grid order, or memory order without a grid: an
// empty `order`), and the prefetch of the arrays it reads and writes in that order.
struct VisitOrder {
  VisitOrder(const ProbeGrid* grid, std::span<const double> rest, std::vector<const double*> xyz,
             std::span<const double> mask)
      : order(grid == nullptr ? HugePageVector<std::uint32_t>{} : point_grid_order(*grid, rest).order),
        prefetch(order, std::move(xyz), mask.empty() ? nullptr : mask.data()) {}
  VisitOrder(const VisitOrder&) = delete;
  VisitOrder& operator=(const VisitOrder&) = delete;

  HugePageVector<std::uint32_t> order;
  PointPrefetch prefetch;  // reads `order`
};

// The deform path's: the points' every array.
VisitOrder deform_order(const ProbeGrid* grid, const PointBuffers& points) {
  std::vector<const double*> xyz = {points.rest.data(), points.deformed.data()};
  for (const auto& v : points.vectors) xyz.push_back(v.data());
  for (const auto& n : points.normals) xyz.push_back(n.data());
  return VisitOrder(grid, points.rest, std::move(xyz), points.mask);
}

// The velocity paths': sorted by the first frame's grid, or else the second's.
VisitOrder velocity_order(const ProbeGrid* grid_before, const ProbeGrid* grid_after, std::span<const double> rest,
                          std::span<const double> mask, std::span<double> velocity) {
  return VisitOrder(grid_before != nullptr ? grid_before : grid_after, rest, {rest.data(), velocity.data()}, mask);
}

// Calls body(indices, maps) for blocks of up to kLieBlock points at positions `range` of
// visit.order (or of 0, 1, 2, ... where it is empty), with the lie kernel's blended
// maps of those points.
// With `rotations`, the maps' rotations go there too.
template <class Body>
void for_each_lie_block(const detail::LieKernel& kernel, detail::LieKernel::Scratch& scratch,
                        const tbb::blocked_range<std::size_t>& range, std::span<const double> rest,
                        std::span<const double> mask, const VisitOrder& visit, Body body,
                        std::array<Mat3, detail::kLieBlock>* rotations = nullptr) {
  const std::span<const std::uint32_t> order = visit.order;
  std::array<Affine, detail::kLieBlock> maps;
  std::array<std::size_t, detail::kLieBlock> indices{};
  for (std::size_t first = range.begin(); first < range.end(); first += detail::kLieBlock) {
    const std::size_t count = std::min(detail::kLieBlock, range.end() - first);
    for (std::size_t b = 0; b < count; ++b) indices[b] = order.empty() ? first + b : order[first + b];
    visit.prefetch.ahead(first, count, range.end());
    const std::span<const std::size_t> block(indices.data(), count);
    kernel.blend_block(rest, mask, block, scratch, maps, rotations);
    body(block, maps);
  }
}

void deform_points_lie(const DeformFrame& frame, const ProbeGrid* grid, const PointBuffers& points, std::size_t n) {
  const detail::LieKernel kernel(frame, grid);
  const VisitOrder visit = deform_order(grid, points);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      detail::LieKernel::Scratch scratch(kernel);
                      std::array<Mat3, detail::kLieBlock> rotations;
                      const bool with_rotations = !points.rotations.empty();
                      for_each_lie_block(
                          kernel, scratch, range, points.rest, points.mask, visit,
                          [&](std::span<const std::size_t> indices, const auto& maps) {
                            for (std::size_t b = 0; b < indices.size(); ++b) {
                              apply_map(maps[b], load(points.rest, indices[b]), points, indices[b],
                                        with_rotations ? &rotations[b] : nullptr);
                            }
                          },
                          with_rotations ? &rotations : nullptr);
                    });
}

void add_motion_velocity_lie(const DeformFrame& before, const ProbeGrid* grid_before, const DeformFrame& after,
                             const ProbeGrid* grid_after, double fps, std::span<const double> rest,
                             std::span<const double> mask, std::span<double> velocity) {
  const std::size_t n = rest.size() / 3;
  const detail::LieKernel kernel_before(before, grid_before), kernel_after(after, grid_after);
  const VisitOrder visit = velocity_order(grid_before, grid_after, rest, mask, velocity);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      detail::LieKernel::Scratch scratch_before(kernel_before), scratch_after(kernel_after);
                      std::array<Affine, detail::kLieBlock> maps_after;
                      for_each_lie_block(kernel_before, scratch_before, range, rest, mask, visit,
                                         [&](std::span<const std::size_t> indices, const auto& maps_before) {
                                           kernel_after.blend_block(rest, mask, indices, scratch_after, maps_after);
                                           for (std::size_t b = 0; b < indices.size(); ++b) {
                                             const std::size_t i = indices[b];
                                             const Vec3 x = load(rest, i);
                                             const Vec3 x0 = maps_before[b].apply(x);
                                             const Vec3 x1 = maps_after[b].apply(x);
                                             store(velocity, i, load(velocity, i) + (x1 - x0) * fps);
                                           }
                                         });
                    });
}

// Calls body(first, indices) for groups of up to kGenericGroup points at positions
// first, first + 1, ... of `range` in visit.order (or of 0, 1, 2, ... where it is empty).
template <class Body>
void for_each_group(const tbb::blocked_range<std::size_t>& range, const VisitOrder& visit, Body body) {
  const std::span<const std::uint32_t> order = visit.order;
  std::array<std::size_t, kGenericGroup> indices{};
  for (std::size_t first = range.begin(); first < range.end(); first += kGenericGroup) {
    const std::size_t count = std::min(kGenericGroup, range.end() - first);
    for (std::size_t k = 0; k < count; ++k) indices[k] = order.empty() ? first + k : order[first + k];
    visit.prefetch.ahead(first, count, range.end());
    body(first, std::span<const std::size_t>(indices.data(), count));
  }
}

void deform_points_generic(const DeformFrame& frame, const ProbeGrid* grid, const PointBuffers& points) {
  const std::size_t n = points.rest.size() / 3;
  const GenericBlend blended_map(frame, grid);
  const VisitOrder visit = deform_order(grid, points);
  const std::span<const std::uint32_t> order = visit.order;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      GenericBlend::Scratch scratch(blended_map);
                      // With a grid, the task's rest positions copied in grid order first, so that the groups
                      // read them in sequence: read in grid order, each cost a cache miss that the prefetch
                      // did not hide (the load of `rest` was 44% of gather() in a profile of
                      // many_probes/linear/grid/probes:10000), while the copy's loads are independent and
                      // overlap. Per task, so the copy is small (kGrainPoints points) and stays in cache.
                      std::vector<double> sorted_rest;
                      std::array<std::size_t, kGenericGroup> positions{};
                      if (!order.empty()) {
                        sorted_rest.resize(3 * range.size());
                        for (std::size_t p = range.begin(); p != range.end(); ++p) {
                          store(sorted_rest, p - range.begin(), load(points.rest, order[p]));
                        }
                      }
                      for_each_group(range, visit, [&](std::size_t first, std::span<const std::size_t> group) {
                        // The group's points in `rest` (memory order) or in `sorted_rest` (grid order).
                        std::span<const double> rest = points.rest;
                        std::span<const std::size_t> at = group;
                        if (!order.empty()) {
                          for (std::size_t k = 0; k < group.size(); ++k) positions[k] = first - range.begin() + k;
                          rest = sorted_rest;
                          at = std::span(positions).first(group.size());
                        }
                        blended_map.gather(rest, at, scratch);
                        for (std::size_t k = 0; k < group.size(); ++k) {
                          const std::size_t i = group[k];
                          const Vec3 x = load(rest, at[k]);
                          apply_map(blended_map(k, x, point_scale(frame, points.mask, i), scratch), x, points, i);
                        }
                      });
                    });
}

void add_motion_velocity_generic(const DeformFrame& before, const ProbeGrid* grid_before, const DeformFrame& after,
                                 const ProbeGrid* grid_after, double fps, std::span<const double> rest,
                                 std::span<const double> mask, std::span<double> velocity) {
  const std::size_t n = rest.size() / 3;
  const GenericBlend map_before(before, grid_before), map_after(after, grid_after);
  const VisitOrder visit = velocity_order(grid_before, grid_after, rest, mask, velocity);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrainPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      GenericBlend::Scratch scratch_before(map_before), scratch_after(map_after);
                      for_each_group(range, visit, [&](std::size_t, std::span<const std::size_t> group) {
                        map_before.gather(rest, group, scratch_before);
                        map_after.gather(rest, group, scratch_after);
                        for (std::size_t k = 0; k < group.size(); ++k) {
                          const std::size_t i = group[k];
                          const Vec3 x = load(rest, i);
                          const Vec3 x0 = map_before(k, x, point_scale(before, mask, i), scratch_before).apply(x);
                          const Vec3 x1 = map_after(k, x, point_scale(after, mask, i), scratch_after).apply(x);
                          store(velocity, i, load(velocity, i) + (x1 - x0) * fps);
                        }
                      });
                    });
}

}  // namespace

Vec3 transform_normal(const Mat3& j, const Vec3& n) { return deform_normal(j, n); }

// The fast path and the plain path are chosen here, once: the lie kernel for the lie blend
// (deform/lie_kernel.hpp), the generic weights-then-blend() loop for every other mode; and
// for both, brute force or the probe grid (detail::ProbeSearch).
void deform_points(const DeformFrame& frame, const PointBuffers& points) {
  detail::deform_points(frame, points, detail::ProbeSearch::Automatic);
}

void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps, std::span<const double> rest,
                         std::span<const double> mask, std::span<double> velocity) {
  detail::add_motion_velocity(before, after, fps, rest, mask, velocity, detail::ProbeSearch::Automatic);
}

namespace detail {

void deform_points(const DeformFrame& frame, const PointBuffers& points, ProbeSearch search) {
  const std::size_t n = points.rest.size() / 3;
  assert(points.deformed.size() == 3 * n);
  assert(points.mask.empty() || points.mask.size() == n);
  const std::optional<ProbeGrid> grid = make_grid(frame, search, n);
  if (frame.blend == BlendMode::Lie) {
    deform_points_lie(frame, pointer(grid), points, n);
  } else {
    probedeform::deform_points_generic(frame, pointer(grid), points);
  }
}

void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps, std::span<const double> rest,
                         std::span<const double> mask, std::span<double> velocity, ProbeSearch search) {
  const std::size_t n = rest.size() / 3;
  assert(velocity.size() == 3 * n);
  assert(mask.empty() || mask.size() == n);
  const std::optional<ProbeGrid> grid_before = make_grid(before, search, n);
  const std::optional<ProbeGrid> grid_after = make_grid(after, search, n);
  if (before.blend == BlendMode::Lie && after.blend == BlendMode::Lie) {
    add_motion_velocity_lie(before, pointer(grid_before), after, pointer(grid_after), fps, rest, mask, velocity);
  } else {
    probedeform::add_motion_velocity_generic(before, pointer(grid_before), after, pointer(grid_after), fps, rest, mask,
                                             velocity);
  }
}

void deform_points_generic(const DeformFrame& frame, const PointBuffers& points) {
  assert(points.deformed.size() == points.rest.size());
  assert(points.mask.empty() || 3 * points.mask.size() == points.rest.size());
  probedeform::deform_points_generic(frame, nullptr, points);
}

void add_motion_velocity_generic(const DeformFrame& before, const DeformFrame& after, double fps,
                                 std::span<const double> rest, std::span<const double> mask,
                                 std::span<double> velocity) {
  assert(velocity.size() == rest.size());
  probedeform::add_motion_velocity_generic(before, nullptr, after, nullptr, fps, rest, mask, velocity);
}

}  // namespace detail

}  // namespace probedeform
