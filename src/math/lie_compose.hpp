#pragma once
// The lie blend's map from (blended) parameters, math.md "Blend modes", lie:
//
//   x -> exp([ω]x) exp(Y) (x - c) + c + t = J x + (c + t - J c),  J = exp([ω]x) exp(Y)
//
// inline, and a template on the number type T (double, or Lanes for a block of points; see
// math/lanes.hpp), so that blend()'s lie mode (the scalar reference) and the deformer's lie
// kernel (deform/lie_kernel.cpp) share one implementation and agree to the last bit.
#include <array>

#include "math/lanes.hpp"
#include "math/so3_closed_form.hpp"
#include "math/sym3_closed_form.hpp"
#include "math/types.hpp"

namespace probedeform::detail {

// x -> linear x + offset, with numbers of type T.
template <class T>
struct AffineOf {
  Mat3Of<T> linear;
  std::array<T, 3> offset;
};

template <class T>
inline AffineOf<T> compose_lie(const std::array<T, 3>& omega, const Sym3Of<T>& log_stretch,
                               const std::array<T, 3>& centre, const std::array<T, 3>& displacement) {
  const Mat3Of<T> r = exp_so3_closed_form(omega[0], omega[1], omega[2]);
  const Sym3Of<T> s = exp_sym3(log_stretch);
  AffineOf<T> map;
  for (int i = 0; i < 3; ++i) {
    // Row i of J = R S, S symmetric; then c + t - J c.
    const T& r0 = r[i][0];
    const T& r1 = r[i][1];
    const T& r2 = r[i][2];
    map.linear[i][0] = r0 * s.xx + r1 * s.xy + r2 * s.xz;
    map.linear[i][1] = r0 * s.xy + r1 * s.yy + r2 * s.yz;
    map.linear[i][2] = r0 * s.xz + r1 * s.yz + r2 * s.zz;
    map.offset[i] = (centre[i] + displacement[i]) -
                    (map.linear[i][0] * centre[0] + map.linear[i][1] * centre[1] + map.linear[i][2] * centre[2]);
  }
  return map;
}

inline Affine compose_lie(const Vec3& omega, const Sym3& log_stretch, const Vec3& centre, const Vec3& displacement) {
  const AffineOf<double> map =
      compose_lie<double>({omega.x(), omega.y(), omega.z()}, log_stretch, {centre.x(), centre.y(), centre.z()},
                          {displacement.x(), displacement.y(), displacement.z()});
  Affine result;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) result.linear(i, j) = map.linear[i][j];
    result.offset(i) = map.offset[i];
  }
  return result;
}

}  // namespace probedeform::detail
