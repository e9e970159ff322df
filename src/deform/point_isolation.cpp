#include "deform/point_isolation.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "deform/non_finite_point.hpp"

namespace probedeform {

namespace {

// Points per task of the classifying pass.
constexpr std::size_t kGrainPoints = std::size_t{1} << 14;

// Points with a NaN or infinite coordinate or a NaN mask value: a pass on every core.
std::size_t count_unchanged(std::span<const double> rest, std::span<const double> mask) {
  const std::size_t n = rest.size() / 3;
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, kGrainPoints), std::size_t{0},
      [&](const tbb::blocked_range<std::size_t>& range, std::size_t count) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          const double* x = rest.data() + 3 * i;
          const bool finite = std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]);
          count += !finite || (!mask.empty() && std::isnan(mask[i])) ? 1 : 0;
        }
        return count;
      },
      [](std::size_t a, std::size_t b) { return a + b; });
}

void count_kind(PointKind kind, IsolatedPoints& counts) {
  if (kind == PointKind::NonFinite) ++counts.non_finite;
  if (kind == PointKind::NanMask) ++counts.nan_mask;
  if (kind == PointKind::Far) ++counts.far;
}

// The points `chosen` (ascending indices) of a call, copied into arrays of their own.
struct Subset {
  std::vector<std::size_t> chosen;
  std::vector<double> rest, deformed, mask, linear_maps, rotations;
  std::vector<std::vector<double>> vectors, normals;

  static void gather(std::span<const double> from, std::size_t width, std::span<const std::size_t> chosen,
                     std::vector<double>& to) {
    to.resize(width * chosen.size());
    for (std::size_t j = 0; j < chosen.size(); ++j) {
      std::copy_n(from.begin() + static_cast<std::ptrdiff_t>(width * chosen[j]), width, to.begin() + width * j);
    }
  }
  static void scatter(std::span<const double> from, std::size_t width, std::span<const std::size_t> chosen,
                      std::span<double> to) {
    for (std::size_t j = 0; j < chosen.size(); ++j) {
      std::copy_n(from.begin() + static_cast<std::ptrdiff_t>(width * j), width,
                  to.begin() + static_cast<std::ptrdiff_t>(width * chosen[j]));
    }
  }

  // Rest and mask only (velocity), or every array of `points`.
  Subset(std::vector<std::size_t> indices, std::span<const double> all_rest, std::span<const double> all_mask)
      : chosen(std::move(indices)) {
    gather(all_rest, 3, chosen, rest);
    if (!all_mask.empty()) gather(all_mask, 1, chosen, mask);
  }
  Subset(std::vector<std::size_t> indices, const PointBuffers& points)
      : Subset(std::move(indices), points.rest, points.mask) {
    deformed.resize(rest.size());
    vectors.resize(points.vectors.size());
    normals.resize(points.normals.size());
    for (std::size_t a = 0; a < vectors.size(); ++a) gather(points.vectors[a], 3, chosen, vectors[a]);
    for (std::size_t a = 0; a < normals.size(); ++a) gather(points.normals[a], 3, chosen, normals[a]);
    if (!points.linear_maps.empty()) linear_maps.resize(9 * chosen.size());
    if (!points.rotations.empty()) rotations.resize(9 * chosen.size());
  }

  PointBuffers buffers() {
    PointBuffers points{rest, deformed, mask, {}, {}, linear_maps, rotations};
    for (auto& v : vectors) points.vectors.push_back(v);
    for (auto& v : normals) points.normals.push_back(v);
    return points;
  }
  // The results back into the call's arrays.
  void scatter_to(const PointBuffers& points) const {
    scatter(deformed, 3, chosen, points.deformed);
    for (std::size_t a = 0; a < vectors.size(); ++a) scatter(vectors[a], 3, chosen, points.vectors[a]);
    for (std::size_t a = 0; a < normals.size(); ++a) scatter(normals[a], 3, chosen, points.normals[a]);
    if (!linear_maps.empty()) scatter(linear_maps, 9, chosen, points.linear_maps);
    if (!rotations.empty()) scatter(rotations, 9, chosen, points.rotations);
  }
  // The lowest of these points whose result in `result` (3 a point, in the subset's order) is
  // not finite, as an index of the call.
  std::optional<std::size_t> first_non_finite_in(std::span<const double> result) const {
    const std::optional<std::size_t> j = first_non_finite(rest, mask, result);
    return j ? std::optional<std::size_t>(chosen[*j]) : std::nullopt;
  }
};

std::optional<std::size_t> lowest(std::optional<std::size_t> a, std::optional<std::size_t> b) {
  if (!a) return b;
  if (!b) return a;
  return std::min(*a, *b);
}

// The points that a call hands on: to the reference, every one it blends (ordinary and far);
// after a float backend, the far ones. Ascending; each point's kind counted in `counts`.
enum class HandedOn { Blended, Far };

std::vector<std::size_t> points_where(std::span<const double> rest, std::span<const double> mask, HandedOn which,
                                      IsolatedPoints& counts) {
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < rest.size() / 3; ++i) {
    const PointKind kind = point_kind(rest, mask, i);
    count_kind(kind, counts);
    const bool blended = kind == PointKind::Ordinary || kind == PointKind::Far;
    if (which == HandedOn::Far ? kind == PointKind::Far : blended) chosen.push_back(i);
  }
  return chosen;
}

// The points left unchanged: their rest positions, and the identity for J and R_J (so that
// whatever follows them stays too).
void leave_unchanged(const PointBuffers& points) {
  constexpr double kIdentity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (std::size_t i = 0; i < points.rest.size() / 3; ++i) {
    const PointKind kind = point_kind(points.rest, points.mask, i);
    if (kind != PointKind::NonFinite && kind != PointKind::NanMask) continue;
    std::copy_n(points.rest.begin() + static_cast<std::ptrdiff_t>(3 * i), 3,
                points.deformed.begin() + static_cast<std::ptrdiff_t>(3 * i));
    for (const std::span<double> maps : {points.linear_maps, points.rotations}) {
      if (!maps.empty()) std::copy_n(kIdentity, 9, maps.begin() + static_cast<std::ptrdiff_t>(9 * i));
    }
  }
}

std::string count_of(std::size_t n, std::string_view what) {
  return std::to_string(n) + (n == 1 ? " point " : " points ") + std::string(what);
}

}  // namespace

PointKind point_kind(std::span<const double> rest, std::span<const double> mask, std::size_t i) {
  const double* x = rest.data() + 3 * i;
  if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2])) return PointKind::NonFinite;
  if (!mask.empty() && std::isnan(mask[i])) return PointKind::NanMask;
  return float_special(x, nullptr) ? PointKind::Far : PointKind::Ordinary;
}

IsolatedPoints& IsolatedPoints::operator+=(const IsolatedPoints& other) {
  non_finite += other.non_finite;
  nan_mask += other.nan_mask;
  far += other.far;
  return *this;
}

std::string isolated_points_warning(std::string_view subject, const IsolatedPoints& points) {
  std::vector<std::string> parts;
  if (points.non_finite > 0) parts.push_back(count_of(points.non_finite, "with non-finite coordinates left unchanged"));
  if (points.nan_mask > 0) parts.push_back(count_of(points.nan_mask, "with a NaN mask left unchanged"));
  if (points.far > 0) {
    parts.push_back(count_of(points.far, "with a coordinate beyond 1.2e18, too large for float, computed in double"));
  }
  if (parts.empty()) return {};
  std::string line = std::string(subject) + ": ";
  for (std::size_t k = 0; k < parts.size(); ++k) line += (k > 0 ? "; " : "") + parts[k];
  return line;
}

IsolatedPoints deform_isolated(const DeformFrame& frame, const PointBuffers& points) {
  IsolatedPoints isolated;
  std::optional<std::size_t> failed;
  if (count_unchanged(points.rest, points.mask) == 0) {
    deform_points(frame, points);
    failed = first_non_finite(points.rest, points.mask, points.deformed);
  } else {
    // The others as a call of their own; the unchanged ones keep their rest position.
    Subset others(points_where(points.rest, points.mask, HandedOn::Blended, isolated), points);
    isolated.far = 0;  // the reference takes them as any other
    deform_points(frame, others.buffers());
    others.scatter_to(points);
    leave_unchanged(points);
    failed = others.first_non_finite_in(others.deformed);
  }
  const DeformFrame* const one[] = {&frame};
  if (failed) throw_non_finite(one, points.rest, points.mask, *failed, "position", false);
  return isolated;
}

IsolatedPoints add_motion_velocity_isolated(const DeformFrame& before, const DeformFrame& after, double fps,
                                            std::span<const double> rest, std::span<const double> mask,
                                            std::span<double> velocity) {
  // The increments into an array of their own, so that a non-finite one is told from a
  // non-finite velocity that was read.
  IsolatedPoints isolated;
  std::vector<std::size_t> chosen;
  const bool all = count_unchanged(rest, mask) == 0;
  if (!all) {
    chosen = points_where(rest, mask, HandedOn::Blended, isolated);
    isolated.far = 0;
  }
  Subset others(std::move(chosen), all ? std::span<const double>() : rest, all ? std::span<const double>() : mask);
  const std::span<const double> own_rest = all ? rest : std::span<const double>(others.rest);
  const std::span<const double> own_mask = all ? mask : std::span<const double>(others.mask);
  std::vector<double> increments(own_rest.size(), 0.0);
  add_motion_velocity(before, after, fps, own_rest, own_mask, increments);
  std::optional<std::size_t> failed = first_non_finite(own_rest, own_mask, increments);
  if (failed && !all) failed = others.chosen[*failed];
  const DeformFrame* const both[] = {&before, &after};
  if (failed) throw_non_finite(both, rest, mask, *failed, "velocity", false);
  for (std::size_t j = 0; j < own_rest.size() / 3; ++j) {
    const std::size_t i = all ? j : others.chosen[j];
    for (std::size_t k = 0; k < 3; ++k) velocity[3 * i + k] += increments[3 * j + k];
  }
  return isolated;
}

IsolatedPoints finish_float_deform(const DeformFrame& frame, const PointBuffers& points, const FloatCensus& census) {
  IsolatedPoints isolated;
  std::optional<std::size_t> failed;
  if (census.special > 0) {
    Subset far(points_where(points.rest, points.mask, HandedOn::Far, isolated), points);
    if (!far.chosen.empty()) {
      deform_points(frame, far.buffers());
      far.scatter_to(points);
      failed = far.first_non_finite_in(far.deformed);
    }
  }
  if (census.non_finite > 0) failed = lowest(failed, first_non_finite(points.rest, points.mask, points.deformed));
  const DeformFrame* const one[] = {&frame};
  if (failed) throw_non_finite(one, points.rest, points.mask, *failed, "position", true);
  return isolated;
}

IsolatedPoints finish_float_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                     std::span<const double> rest, std::span<const double> mask,
                                     std::span<double> velocity, const FloatCensus& census,
                                     const std::function<void(std::span<double>)>& increments) {
  IsolatedPoints isolated;
  std::optional<std::size_t> failed;
  if (census.special > 0) {
    Subset far(points_where(rest, mask, HandedOn::Far, isolated), rest, mask);
    if (!far.chosen.empty()) {
      std::vector<double> added(far.rest.size(), 0.0);
      add_motion_velocity(before, after, fps, far.rest, far.mask, added);
      failed = far.first_non_finite_in(added);
      for (std::size_t j = 0; j < far.chosen.size(); ++j) {
        for (std::size_t k = 0; k < 3; ++k) velocity[3 * far.chosen[j] + k] += added[3 * j + k];
      }
    }
  }
  if (census.non_finite > 0) {
    std::vector<double> zeroed(rest.size(), 0.0);
    increments(zeroed);
    failed = lowest(failed, first_non_finite(rest, mask, zeroed));
  }
  const DeformFrame* const both[] = {&before, &after};
  if (failed) throw_non_finite(both, rest, mask, *failed, "velocity", true);
  return isolated;
}

}  // namespace probedeform
