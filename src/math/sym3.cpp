#include "math/sym3.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "math/sym3_closed_form.hpp"

namespace probedeform {

namespace {

// log: f[a, b] = log1p((a - b) / b) / (a - b), exact to rounding for a >= b > 0.
double log_difference(double a, double b) {
  const double h = a - b;
  return h == 0.0 ? 1.0 / a : std::log1p(h / b) / h;
}

detail::DividedDifferences<double> log_differences(const std::array<double, 3>& l) {
  detail::DividedDifferences<double> d{std::log(l[0]), log_difference(l[0], l[1]), 0.0};
  const double spread = l[0] - l[2];
  const double mean = (l[0] + l[1] + l[2]) / 3.0;
  if (spread < detail::kConfluentSpread * mean) {
    d.d2 = -0.5 / (mean * mean);  // f''/2 of log
  } else {
    d.d2 = (d.d1 - log_difference(l[1], l[2])) / spread;
  }
  return d;
}

}  // namespace

std::array<double, 3> eigenvalues_sym(const Mat3& y) { return detail::eigenvalues_sym3(to_sym3(y)); }

Mat3 exp_sym(const Mat3& y) { return to_mat3(detail::exp_sym3(to_sym3(y))); }

Mat3 log_sym(const Mat3& s_in) {
  const Sym3 s = to_sym3(s_in);
  // The trigonometric eigenvalues lose accuracy as sqrt(eps)·spread at a near-double
  // eigenvalue; exp forgives that (its error scales with the tiny gap) but log does not at
  // a small eigenvalue beside a large one (found by fuzzing rigs: diag(1e8, 1, 1) gave an
  // error of 0.06). log_sym runs once per probe per frame, not per point, so it takes
  // Eigen's backward-stable QL eigenvalues (absolute error eps·|S|), then the same closed
  // form.
  const Vec3 ascending = Eigen::SelfAdjointEigenSolver<Mat3>(to_mat3(s), Eigen::EigenvaluesOnly).eigenvalues();
  std::array<double, 3> l = {ascending[2], ascending[1], ascending[0]};
  for (double& value : l) value = std::max(value, std::numeric_limits<double>::min());
  return to_mat3(detail::spectral_function(s, l, log_differences(l)));
}

}  // namespace probedeform
