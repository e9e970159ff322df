#include "math/sym3.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace probedeform {

namespace {

// Below this eigenvalue spread (relative, for exp additively since exp(Y + cI) = e^c exp(Y))
// the second divided difference is replaced by f''(mean)/2. Its error, O(spread) relative,
// multiplies (Y - λ1)(Y - λ2), whose norm is at most spread²: O(1e-18) in all.
constexpr double kConfluentSpread = 1e-6;

// f[λ1, λ2] and f[λ1, λ2, λ3] of a scalar function at eigenvalues λ1 >= λ2 >= λ3.
struct DividedDifferences {
  double f1;  // f(λ1)
  double d1;  // f[λ1, λ2]
  double d2;  // f[λ1, λ2, λ3]
};

// exp: f[a, b] = e^b expm1(a - b) / (a - b) is exact to rounding for every a >= b.
double exp_difference(double a, double b) {
  const double h = a - b;
  return h == 0.0 ? std::exp(a) : std::exp(b) * (std::expm1(h) / h);
}

DividedDifferences exp_differences(const std::array<double, 3>& l) {
  DividedDifferences d{std::exp(l[0]), exp_difference(l[0], l[1]), 0.0};
  const double spread = l[0] - l[2];
  if (spread < kConfluentSpread) {
    d.d2 = 0.5 * std::exp((l[0] + l[1] + l[2]) / 3.0);
  } else {
    d.d2 = (d.d1 - exp_difference(l[1], l[2])) / spread;
  }
  return d;
}

// log: f[a, b] = log1p((a - b) / b) / (a - b), exact to rounding for a >= b > 0.
double log_difference(double a, double b) {
  const double h = a - b;
  return h == 0.0 ? 1.0 / a : std::log1p(h / b) / h;
}

DividedDifferences log_differences(const std::array<double, 3>& l) {
  DividedDifferences d{std::log(l[0]), log_difference(l[0], l[1]), 0.0};
  const double spread = l[0] - l[2];
  const double mean = (l[0] + l[1] + l[2]) / 3.0;
  if (spread < kConfluentSpread * mean) {
    d.d2 = -0.5 / (mean * mean);  // f''/2 of log
  } else {
    d.d2 = (d.d1 - log_difference(l[1], l[2])) / spread;
  }
  return d;
}

// f(Y) = f(λ1) I + f[λ1,λ2] (Y - λ1 I) + f[λ1,λ2,λ3] (Y - λ1 I)(Y - λ2 I): Newton's form of
// the interpolating polynomial, which equals f(Y) for symmetric Y (Cayley-Hamilton).
Mat3 spectral_function(const Mat3& y, const std::array<double, 3>& l, const DividedDifferences& d) {
  const Mat3 a = y - l[0] * Mat3::Identity();
  const Mat3 b = y - l[1] * Mat3::Identity();
  Mat3 result = d.d1 * a + d.d2 * (a * b);
  result.diagonal().array() += d.f1;
  return 0.5 * (result + result.transpose());
}

Mat3 symmetrised(const Mat3& y) { return 0.5 * (y + y.transpose()); }

}  // namespace

std::array<double, 3> eigenvalues_sym(const Mat3& y_in) {
  // Smith (1961): the eigenvalues of B = (Y - qI)/p are 2 cos(φ + 2πk/3) with
  // cos 3φ = det(B)/2.
  const Mat3 y = symmetrised(y_in);
  const double q = y.trace() / 3.0;
  const double off = y(0, 1) * y(0, 1) + y(0, 2) * y(0, 2) + y(1, 2) * y(1, 2);
  const Vec3 diagonal = y.diagonal().array() - q;
  const double p2 = diagonal.squaredNorm() + 2.0 * off;
  if (p2 == 0.0) return {q, q, q};
  const double p = std::sqrt(p2 / 6.0);
  const Mat3 b = (y - q * Mat3::Identity()) / p;
  const double r = std::clamp(0.5 * b.determinant(), -1.0, 1.0);
  const double phi = std::acos(r) / 3.0;
  const double largest = q + 2.0 * p * std::cos(phi);
  const double smallest = q + 2.0 * p * std::cos(phi + 2.0 * std::numbers::pi / 3.0);
  const double middle = 3.0 * q - largest - smallest;
  // Rounding can put `middle` a hair outside [smallest, largest].
  return {largest, std::clamp(middle, smallest, largest), smallest};
}

Mat3 exp_sym(const Mat3& y_in) {
  const Mat3 y = symmetrised(y_in);
  const auto l = eigenvalues_sym(y);
  return spectral_function(y, l, exp_differences(l));
}

Mat3 log_sym(const Mat3& s_in) {
  const Mat3 s = symmetrised(s_in);
  auto l = eigenvalues_sym(s);
  for (double& value : l) value = std::max(value, std::numeric_limits<double>::min());
  return spectral_function(s, l, log_differences(l));
}

}  // namespace probedeform
