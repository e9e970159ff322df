#include "math/splat_covariance.hpp"

namespace probedeform {

Mat3 splat_covariance(const SplatShape& splat) {
  const Mat3 r = detail::matrix_of(detail::rotation_of(
      detail::QuatOf<double>{splat.rotation[0], splat.rotation[1], splat.rotation[2], splat.rotation[3]}));
  const Vec3 variance = (2.0 * splat.log_scale).array().exp();
  return r * variance.asDiagonal() * r.transpose();
}

SplatShape deform_splat_shape(const Mat3& j, const SplatShape& splat) {
  const SplatShapeOf<double> in = {{splat.log_scale[0], splat.log_scale[1], splat.log_scale[2]},
                                   {splat.rotation[0], splat.rotation[1], splat.rotation[2], splat.rotation[3]}};
  const SplatShapeOf<double> out = deform_splat_shape(detail::rows_of(j), in);
  SplatShape result;
  result.log_scale = Vec3(out.log_scale[0], out.log_scale[1], out.log_scale[2]);
  result.rotation = Vec4(out.rotation.w, out.rotation.x, out.rotation.y, out.rotation.z);
  return result;
}

}  // namespace probedeform
