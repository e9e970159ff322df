// The posed frame a rig's pose describes, the rotation it states, and the check that a
// matrix is a probe frame (docs/rig.md "pose", docs/math.md "Conventions").
#include <Eigen/SVD>
#include <cmath>
#include <numbers>

#include "math/probe.hpp"
#include "math/so3.hpp"
#include "rig/rig.hpp"

namespace probedeform {
namespace {

// A frame whose axes span less than this fraction of the volume their lengths allow is
// treated as singular: its inverse (needed for A = M M0^-1) would lose about 12 of the
// 16 significant digits.
constexpr double singular_volume_ratio = 1e-12;

// The range of stretches a probe transform may have: far beyond any real deformation, and
// small enough that a point within 1e15 of the origin, stretched, stays far inside float's
// range (rig.hpp), as do S and its square (the eigenvalue formulas of log_sym work with
// squares) in the float backends.
constexpr double max_stretch = 1e15;
// The largest ratio of Â's singular values: the same 12 of 16 digits as for frames; past
// it, the smallest stretch is lost in the rounding of the largest.
constexpr double max_condition = 1e12;

double radians(double degrees) { return degrees * (std::numbers::pi / 180.0); }

}  // namespace

Mat4 pose_frame(const Mat4& rest, const PoseSpec& pose) {
  if (pose.matrix) return *pose.matrix;
  // Scale along the rest axes (columns of L(M0)), then rotate about the probe's centre
  // (which leaves T alone), then translate: L(M) = R L(M0) diag(s), T(M) = T(M0) + t.
  Mat3 linear = linear_part(rest) * pose.scale.asDiagonal();
  if (pose.rotate) linear = exp_so3(pose.rotate->axis * radians(pose.rotate->degrees)) * linear;
  return make_affine(linear, translation_part(rest) + pose.translate);
}

std::optional<Vec3> stated_rotation(const PoseSpec& pose) {
  // A matrix states no angle: its rotation's branch is the principal one (or the previous
  // key's), because 10 and 370 degrees give the same matrix.
  if (pose.matrix || !pose.rotate) return std::nullopt;
  return Vec3(pose.rotate->axis * radians(pose.rotate->degrees));
}

std::optional<FrameDefect> frame_defect(const Mat4& frame) {
  const Mat3 linear = linear_part(frame);
  const double det = linear.determinant();
  // stableNorm: an axis of length 1e200 is finite, its squared length is not.
  const double volume = linear.col(0).stableNorm() * linear.col(1).stableNorm() * linear.col(2).stableNorm();
  if (!frame.allFinite() || !std::isfinite(det) || !std::isfinite(volume)) {
    return FrameDefect::NotFinite;
  }
  // Hadamard: |det L| <= volume, so the ratio measures how far the axes are from
  // dependent, whatever the frame's overall size.
  if (det == 0.0 || std::abs(det) < singular_volume_ratio * volume) return FrameDefect::Singular;
  if (det < 0.0) return FrameDefect::Mirrored;
  return std::nullopt;
}

std::optional<TransformDefect> transform_defect(const Mat4& rest, const Mat4& pose) {
  // Â, T(A) and t = T(M) - T(M0): the transform and the displacement parametrise uses.
  const Mat4 transform = probe_transform(rest, pose);
  const Vec3 displacement = translation_part(pose) - translation_part(rest);
  if (!transform.allFinite() || !displacement.allFinite()) return TransformDefect::OutOfRange;
  // Jacobi SVD is accurate to rounding of the largest singular value, which is what the
  // condition test needs (and may report 0 for a smallest below that rounding).
  const Vec3 stretches = Eigen::JacobiSVD<Mat3>(linear_part(transform)).singularValues();
  const double largest = stretches.maxCoeff();
  const double smallest = stretches.minCoeff();
  if (!(largest <= max_stretch)) return TransformDefect::OutOfRange;
  if (!(largest <= max_condition * smallest)) return TransformDefect::IllConditioned;
  if (!(smallest >= 1.0 / max_stretch)) return TransformDefect::OutOfRange;
  return std::nullopt;
}

std::string_view transform_defect_message(TransformDefect defect) {
  switch (defect) {
    case TransformDefect::OutOfRange:
      return "probe transform out of range, a stretch beyond 1e15 either way or not finite";
    case TransformDefect::IllConditioned:
      return "probe transform ill-conditioned, its stretches differ by more than 1e12";
  }
  return "invalid probe transform";
}

std::string_view frame_defect_message(FrameDefect defect) {
  switch (defect) {
    case FrameDefect::NotFinite:
      return "frame not finite";
    case FrameDefect::Singular:
      return "singular frame";
    case FrameDefect::Mirrored:
      return "mirrored frame (det < 0)";
  }
  return "invalid frame";
}

}  // namespace probedeform
