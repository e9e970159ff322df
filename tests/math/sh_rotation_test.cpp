#include "math/sh_rotation.hpp"

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "math/rotation_quaternion.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;

// The colour of one channel seen from unit direction d, written out literally from the 3DGS
// reference code's eval_sh (utils/sh_utils.py), independently of sh_rotation.hpp: sh[0] is
// the degree-0 coefficient, sh[1..15] those of degree 1..3.
double eval_sh(int deg, const std::array<double, 16>& sh, const Vec3& d) {
  const double c0 = 0.28209479177387814;
  const double c1 = 0.4886025119029199;
  const double c2[] = {1.0925484305920792, -1.0925484305920792, 0.31539156525252005, -1.0925484305920792,
                       0.5462742152960396};
  const double c3[] = {-0.5900435899266435, 2.890611442640554, -0.4570457994644658, 0.3731763325901154,
                       -0.4570457994644658, 1.445305721320277, -0.5900435899266435};
  double result = c0 * sh[0];
  if (deg > 0) {
    const double x = d.x(), y = d.y(), z = d.z();
    result = result - c1 * y * sh[1] + c1 * z * sh[2] - c1 * x * sh[3];
    if (deg > 1) {
      const double xx = x * x, yy = y * y, zz = z * z;
      const double xy = x * y, yz = y * z, xz = x * z;
      result = result + c2[0] * xy * sh[4] + c2[1] * yz * sh[5] + c2[2] * (2.0 * zz - xx - yy) * sh[6] +
               c2[3] * xz * sh[7] + c2[4] * (xx - yy) * sh[8];
      if (deg > 2) {
        result = result + c3[0] * y * (3 * xx - yy) * sh[9] + c3[1] * xy * z * sh[10] +
                 c3[2] * y * (4 * zz - xx - yy) * sh[11] + c3[3] * z * (2 * zz - 3 * xx - 3 * yy) * sh[12] +
                 c3[4] * x * (4 * zz - xx - yy) * sh[13] + c3[5] * z * (xx - yy) * sh[14] +
                 c3[6] * x * (xx - 3 * yy) * sh[15];
      }
    }
  }
  return result;
}

std::array<double, 16> random_coefficients(RandomGeometry& random) {
  std::array<double, 16> sh;
  for (double& c : sh) c = random.uniform(-1.0, 1.0);
  return sh;
}

// The rotated coefficients: sh[1..] rotated by rotate_sh_channel, sh[0] kept.
std::array<double, 16> rotated(const ShRotation& d, std::array<double, 16> sh) {
  rotate_sh_channel(d, sh.data() + 1);
  return sh;
}

// One band's D_l as a matrix.
Eigen::MatrixXd band(const ShRotation& d, int l) {
  const int n = 2 * l + 1;
  const double* data = l == 1 ? d.band1.data() : l == 2 ? d.band2.data() : d.band3.data();
  Eigen::MatrixXd m(n, n);
  for (int i = 0; i < n * n; ++i) m(i / n, i % n) = data[i];
  return m;
}

// The defining property: the colour after, seen from R d, is the colour before, seen from d,
// for every degree, random rotations (any angle), coefficients and directions.
TEST(ShRotation, ColourSeenFromRotatedDirectionIsUnchanged) {
  RandomGeometry random(31);
  for (int degree = 1; degree <= 3; ++degree) {
    double worst = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
      const Mat3 r = random.rotation();
      const std::array<double, 16> sh = random_coefficients(random);
      const std::array<double, 16> after = rotated(sh_rotation(r, degree), sh);
      for (int k = 0; k < 10; ++k) {
        const Vec3 d = random.unit_vector();
        worst = std::max(worst, std::abs(eval_sh(degree, after, r * d) - eval_sh(degree, sh, d)));
      }
      // Coefficients above the degree are not touched.
      for (std::size_t i = sh_rest_count(degree) + 1; i < 16; ++i) EXPECT_EQ(after[i], sh[i]);
    }
    EXPECT_LT(worst, 1e-12) << "degree " << degree;
  }
}

// A literal case that tells R from Rᵀ: a quarter turn about z takes x to y. The degree-1
// lobe -C1 y (a = (1, 0, 0)) seen from R d equals it seen from d, so after the turn it is
// -C1 y(Rᵀ e) = -C1 (-x) = C1 x, which is a = (0, 0, -1) in the (-C1 y, C1 z, -C1 x) basis.
TEST(ShRotation, QuarterTurnAboutZMovesTheYLobeToX) {
  const Mat3 r = Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()).toRotationMatrix();
  std::array<double, 3> a = {1.0, 0.0, 0.0};
  rotate_sh_channel(sh_rotation(r, 1), a.data());
  EXPECT_NEAR(a[0], 0.0, 1e-15);
  EXPECT_NEAR(a[1], 0.0, 1e-15);
  EXPECT_NEAR(a[2], -1.0, 1e-15);
}

// D is a representation: D(R1 R2) = D(R1) D(R2), band by band; and orthogonal, since the
// 3DGS basis is orthonormal on the sphere.
TEST(ShRotation, IsAnOrthogonalRepresentation) {
  RandomGeometry random(32);
  for (int trial = 0; trial < 100; ++trial) {
    const Mat3 r1 = random.rotation(), r2 = random.rotation();
    const ShRotation d1 = sh_rotation(r1), d2 = sh_rotation(r2), d12 = sh_rotation(r1 * r2);
    for (int l = 1; l <= 3; ++l) {
      const Eigen::MatrixXd product = band(d1, l) * band(d2, l);
      EXPECT_LT((band(d12, l) - product).norm(), 1e-13) << "band " << l;
      const Eigen::MatrixXd gram = band(d1, l) * band(d1, l).transpose();
      EXPECT_LT((gram - Eigen::MatrixXd::Identity(2 * l + 1, 2 * l + 1)).norm(), 1e-14) << "band " << l;
    }
  }
}

// The fit is only as exact as B_l is well conditioned: the directions keep it below 2.
TEST(ShRotation, FitDirectionsAreWellConditioned) {
  const auto condition = [](int l, const auto& directions) {
    const int n = 2 * l + 1;
    Eigen::MatrixXd b(n, n);
    for (int k = 0; k < n; ++k) {
      std::array<double, 7> row;
      detail::sh_band_basis(l, directions[static_cast<std::size_t>(k)][0], directions[static_cast<std::size_t>(k)][1],
                            directions[static_cast<std::size_t>(k)][2], row.data());
      for (int m = 0; m < n; ++m) b(k, m) = row[static_cast<std::size_t>(m)];
    }
    const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(b).singularValues();
    return s[0] / s[n - 1];
  };
  EXPECT_LT(condition(2, detail::kShBand2Directions), 2.0);
  EXPECT_LT(condition(3, detail::kShBand3Directions), 2.0);
}

// R = I exactly (a rig that only translates): identity blocks, and rotate_splat_sh leaves
// f_rest bit for bit, -0 and NaN payloads included.
TEST(ShRotation, IdentityKeepsEveryBit) {
  const ShRotation d = sh_rotation(Mat3::Identity());
  EXPECT_EQ(band(d, 1), Eigen::MatrixXd::Identity(3, 3));
  EXPECT_EQ(band(d, 2), Eigen::MatrixXd::Identity(5, 5));
  EXPECT_EQ(band(d, 3), Eigen::MatrixXd::Identity(7, 7));
  std::vector<float> f_rest(45);
  for (std::size_t i = 0; i < f_rest.size(); ++i) f_rest[i] = 0.1f * static_cast<float>(i) - 2.0f;
  f_rest[4] = -0.0f;
  f_rest[20] = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> before = f_rest;
  rotate_splat_sh(Mat3::Identity(), f_rest);
  EXPECT_EQ(std::memcmp(f_rest.data(), before.data(), f_rest.size() * sizeof(float)), 0);
}

// f_rest is channel after channel (red's 15, green's 15, blue's 15 for degree 3): each
// channel is rotated as a channel of its own, for every degree's length.
TEST(ShRotation, SplatLayoutIsChannelAfterChannel) {
  RandomGeometry random(33);
  const Mat3 r = random.rotation();
  for (int degree = 0; degree <= 3; ++degree) {
    const std::size_t k = sh_rest_count(degree);
    std::vector<double> f_rest(3 * k);
    for (double& c : f_rest) c = random.uniform(-1.0, 1.0);
    std::vector<double> expected = f_rest;
    for (int channel = 0; channel < 3 && degree > 0; ++channel) {
      rotate_sh_channel(sh_rotation(r, degree), expected.data() + static_cast<std::size_t>(channel) * k);
    }
    rotate_splat_sh(r, std::span<double>(f_rest));
    EXPECT_EQ(f_rest, expected) << "degree " << degree;
  }
  std::vector<float> wrong(10);
  EXPECT_THROW(rotate_splat_sh(r, wrong), std::invalid_argument);
  EXPECT_EQ(sh_degree_of_rest_count(0), 0);
  EXPECT_EQ(sh_degree_of_rest_count(3), 1);
  EXPECT_EQ(sh_degree_of_rest_count(8), 2);
  EXPECT_EQ(sh_degree_of_rest_count(15), 3);
  EXPECT_FALSE(sh_degree_of_rest_count(4));
  EXPECT_THROW(sh_rotation(r, 4), std::invalid_argument);
}

// The float template (for the simd/GPU paths): the same property to float precision, on
// float coefficients.
TEST(ShRotation, FloatVersionIsExactToFloatPrecision) {
  RandomGeometry random(34);
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const Mat3 r = random.rotation();
    const std::array<double, 16> sh = random_coefficients(random);
    std::array<float, 15> rest;
    for (std::size_t i = 0; i < 15; ++i) rest[i] = static_cast<float>(sh[i + 1]);
    detail::Mat3Of<float> rf;
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) rf[i][k] = static_cast<float>(r(i, k));
    }
    rotate_sh_channel(sh_rotation(rf, 3), rest.data());
    std::array<double, 16> after = sh;
    for (std::size_t i = 0; i < 15; ++i) after[i + 1] = rest[i];
    for (int k = 0; k < 10; ++k) {
      const Vec3 d = random.unit_vector();
      worst = std::max(worst, std::abs(eval_sh(3, after, r * d) - eval_sh(3, sh, d)));
    }
  }
  EXPECT_LT(worst, 5e-6);
}

}  // namespace
}  // namespace probedeform
