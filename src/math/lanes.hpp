#pragma once
// The closed forms of so3_closed_form.hpp and sym3_closed_form.hpp are templates on their
// number type T: `double` for the scalar API (exp_so3, exp_sym, log_sym, blend()) and
// `Lanes`, one value per point of a block, for the deformer's lie kernel, which so runs
// their arithmetic on whole SSE2 vectors. The same template, so the same operations in the
// same order: both agree to the last bit. These are the few operations that differ in
// spelling between the two.
#include <cmath>
#include <cstddef>
#include <type_traits>

#include <Eigen/Core>

namespace probedeform::detail {

// Points per block of the lie kernel. Measured on 1M points, 8 probes (bench/cpu_deform,
// best of 12-24 runs): 2 lanes 6.1M points/s, 4: 8.1M, 8: 8.6M, 16: 7.7M, 32: 7.3M. At 8 a
// sum over the probes keeps its 4 SSE2 registers of accumulators and the closed forms'
// intermediate blocks stay small; wider blocks cost more in memory traffic than they save
// in loop overhead.
inline constexpr std::size_t kLanes = 8;

// One double per point of a block. Eigen's fixed-size arrays are SSE2 packets, unrolled,
// with expression templates instead of temporaries.
using Lanes = Eigen::Array<double, static_cast<int>(kLanes), 1>;

template <class T>
inline constexpr std::size_t lane_count = std::is_same_v<T, double> ? 1 : kLanes;

// Lane k of x (x itself for a double).
inline double& lane(double& x, std::size_t) { return x; }
inline double lane(const double& x, std::size_t) { return x; }
inline double& lane(Lanes& x, std::size_t k) { return x[static_cast<Eigen::Index>(k)]; }
inline double lane(const Lanes& x, std::size_t k) { return x[static_cast<Eigen::Index>(k)]; }

// Whether any of the arguments is Lanes (then so is the result).
template <class... Ts>
inline constexpr bool any_lanes = (std::is_same_v<Ts, Lanes> || ...);

// x < y ? a : b and x == y ? a : b, lane by lane; a double argument counts for every lane.
// Both a and b are computed (a division by zero in the lane not taken is harmless:
// floating-point exceptions are not trapped). Plain loops, which GCC turns into SSE2
// compares and masks.
template <class X, class Y, class A, class B>
inline auto if_less(const X& x, const Y& y, const A& a, const B& b) {
  if constexpr (!any_lanes<X, Y, A, B>) {
    return x < y ? a : b;
  } else {
    Lanes result;
    for (std::size_t k = 0; k < kLanes; ++k) {
      // Every operand read first: then GCC vectorises the select (compare and masks).
      const double xk = lane(x, k), yk = lane(y, k), ak = lane(a, k), bk = lane(b, k);
      lane(result, k) = xk < yk ? ak : bk;
    }
    return result;
  }
}

template <class X, class Y, class A, class B>
inline auto if_equal(const X& x, const Y& y, const A& a, const B& b) {
  if constexpr (!any_lanes<X, Y, A, B>) {
    return x == y ? a : b;
  } else {
    Lanes result;
    for (std::size_t k = 0; k < kLanes; ++k) {
      // Every operand read first: then GCC vectorises the select (compare and masks).
      const double xk = lane(x, k), yk = lane(y, k), ak = lane(a, k), bk = lane(b, k);
      lane(result, k) = xk == yk ? ak : bk;
    }
    return result;
  }
}

// std::clamp(x, lo, hi), lane by lane: x < lo ? lo : (hi < x ? hi : x).
template <class X, class Lo, class Hi>
inline auto clamp(const X& x, const Lo& lo, const Hi& hi) {
  return if_less(x, lo, lo, if_less(hi, x, hi, x));
}

inline double sqrt(double x) { return std::sqrt(x); }
inline Lanes sqrt(const Lanes& x) { return x.sqrt(); }  // sqrtpd: correctly rounded, as sqrtsd

// A libm function lane by lane (scalar calls: glibc's results, not a vector library's).
template <class F>
inline double each(F f, double x) {
  return f(x);
}
template <class F>
inline Lanes each(F f, const Lanes& x) {
  Lanes result;
  for (std::size_t k = 0; k < kLanes; ++k) lane(result, k) = f(lane(x, k));
  return result;
}

// sin x and cos x, lane by lane, with one sincos each.
inline void sin_cos(double x, double& s, double& c) {
  s = std::sin(x);
  c = std::cos(x);
}
inline void sin_cos(const Lanes& x, Lanes& s, Lanes& c) {
  for (std::size_t k = 0; k < kLanes; ++k) sin_cos(lane(x, k), lane(s, k), lane(c, k));
}

}  // namespace probedeform::detail
