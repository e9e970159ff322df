#include "math/probe.hpp"

#include "math/polar.hpp"
#include "math/so3.hpp"
#include "math/sym3.hpp"

namespace probedeform {

Mat4 probe_transform(const Mat4& rest, const Mat4& pose) {
  // M0 is affine, so its inverse is [L0^-1, -L0^-1 T0]: no general 4x4 inverse needed.
  const Mat3 rest_inverse = linear_part(rest).inverse();
  const Mat3 linear = linear_part(pose) * rest_inverse;
  return make_affine(linear, translation_part(pose) - linear * translation_part(rest));
}

ProbeParameters parametrise(const Mat4& rest, const Mat4& pose, const std::optional<Vec3>& rotation_near) {
  // Axes left as they were are no turn and no stretch, exactly (L L^-1 is I only up to
  // rounding): a probe at rest is then the identity, bit for bit.
  const Mat3 linear =
      linear_part(pose) == linear_part(rest) ? Mat3::Identity() : Mat3(linear_part(pose) * linear_part(rest).inverse());
  const PolarDecomposition polar = polar_decompose(linear);
  ProbeParameters p;
  p.omega = rotation_near ? log_so3_near(polar.rotation, *rotation_near) : log_so3(polar.rotation);
  p.log_stretch = log_sym(polar.stretch);
  p.centre = translation_part(rest);
  p.displacement = translation_part(pose) - p.centre;
  return p;
}

Mat4 compose(const ProbeParameters& p) {
  const Mat3 linear = exp_so3(p.omega) * exp_sym(p.log_stretch);
  return make_affine(linear, p.centre + p.displacement - linear * p.centre);
}

}  // namespace probedeform
