#include "math/splat_block.hpp"

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "math/sh_rotation.hpp"
#include "math/splat_covariance.hpp"
#include "support/random_rig.hpp"
#include "support/random_splat.hpp"

namespace probedeform {
namespace {

using testing::put;
using testing::random_splat;
using testing::RandomGeometry;
using testing::Splat;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Each lane of the block against deform_splat_shape and rotate_splat_sh on that splat alone:
// every bit, NaN included.
void expect_scalar_bits(const std::vector<Splat>& splats, int degree, detail::SplatIsa isa) {
  ASSERT_EQ(splats.size() % kSplatLanes, 0u);
  const std::size_t count = 3 * sh_rest_count(degree);
  for (std::size_t first = 0; first < splats.size(); first += kSplatLanes) {
    SplatBlock block;
    for (std::size_t l = 0; l < kSplatLanes; ++l) put(block, l, splats[first + l]);
    detail::deform_splat_block(block, degree, isa);
    for (std::size_t l = 0; l < kSplatLanes; ++l) {
      const Splat& s = splats[first + l];
      const SplatShape expected = deform_splat_shape(s.j, s.shape);
      std::array<double, 45> f_rest = s.f_rest;
      rotate_splat_sh(s.r, std::span(f_rest.data(), count));
      for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_TRUE(same_bits(block.log_scale[k][l], expected.log_scale(static_cast<Eigen::Index>(k))))
            << "splat " << first + l << " scale_" << k << ": " << block.log_scale[k][l] << " vs "
            << expected.log_scale(static_cast<Eigen::Index>(k));
      }
      for (std::size_t k = 0; k < 4; ++k) {
        EXPECT_TRUE(same_bits(block.rot[k][l], expected.rotation(static_cast<Eigen::Index>(k))))
            << "splat " << first + l << " rot_" << k << ": " << block.rot[k][l] << " vs "
            << expected.rotation(static_cast<Eigen::Index>(k));
      }
      for (std::size_t c = 0; c < 45; ++c) {
        // Coefficients past the degree's are not the block's: left as they were.
        const double want = c < count ? f_rest[c] : s.f_rest[c];
        EXPECT_TRUE(same_bits(block.f_rest[c][l], want))
            << "splat " << first + l << " f_rest_" << c << ": " << block.f_rest[c][l] << " vs " << want;
      }
    }
  }
}

// On every instruction set this CPU runs.
void expect_scalar_bits(const std::vector<Splat>& splats, int degree) {
  for (const detail::SplatIsa isa : {detail::SplatIsa::Baseline, detail::SplatIsa::Avx2, detail::SplatIsa::Avx512}) {
    if (!detail::splat_isa_supported(isa)) continue;
    SCOPED_TRACE("instruction set " + std::to_string(static_cast<int>(isa)));
    expect_scalar_bits(splats, degree, isa);
  }
}

// Random turns, stretches, shears and mirrors of random splats, every SH degree: the block's
// lanes are the scalar rules' to the last bit.
TEST(SplatBlock, LanesAreTheScalarRulesBitForBit) {
  RandomGeometry random(61);
  std::vector<Splat> splats;
  for (int i = 0; i < 4000; ++i) splats.push_back(random_splat(random));
  for (int degree = 0; degree <= 3; ++degree) expect_scalar_bits(splats, degree);
}

// Lanes that take the scalar rules' rare branches, or none at all, beside ordinary ones in the
// same block: J or R_J exactly the identity, singular J (rank 2, 1, 0), a zero quaternion,
// isotropic splats, J that keeps the axes orthogonal, factors too large or too small to
// scale by a normal power of two, and NaN or infinite inputs anywhere.
TEST(SplatBlock, RareLanesBesideOrdinaryOnesAreTheScalarRules) {
  RandomGeometry random(62);
  std::vector<Splat> splats;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (int variant = 0; variant < 18; ++variant) {
    for (std::size_t l = 0; l < kSplatLanes; ++l) {
      Splat s = random_splat(random);
      if (l % 2 == 1) {  // ordinary neighbours in between
        splats.push_back(s);
        continue;
      }
      switch (variant) {
        case 0:
          s.j = Mat3::Identity();
          break;
        case 1:
          s.r = Mat3::Identity();
          break;
        case 2:
          s.j = Mat3::Identity(), s.r = Mat3::Identity();
          break;
        case 3:
          s.j = random.rotation() * Vec3(1.5, 0.7, 0.0).asDiagonal() * random.rotation();
          break;
        case 4:
          s.j = random.rotation() * Vec3(1.5, 0.0, 0.0).asDiagonal() * random.rotation();
          break;
        case 5:
          s.j = Mat3::Zero();
          break;
        case 6:
          s.shape.rotation = Vec4::Zero();
          break;
        case 7:
          s.shape.log_scale = Vec3::Constant(-2.0), s.j = random.rotation();
          break;
        case 8:
          s.j = Vec3(2.0, 0.5, 3.0).asDiagonal(), s.shape.rotation = Vec4(1, 0, 0, 0);
          break;
        case 9:
          s.j *= 1e300;
          break;
        case 10:
          s.j *= 1e-300, s.shape.log_scale = Vec3(-20, -30, -25);
          break;
        case 11:
          s.shape.log_scale[1] = -800.0;
          break;  // e^s underflows to 0
        case 12:
          s.j(1, 2) = nan;
          break;
        case 13:
          s.r(0, 0) = inf;
          break;
        case 14:
          s.shape.log_scale[2] = -inf;
          break;
        case 15:
          s.shape.rotation[3] = nan;
          break;
        case 16:
          s.f_rest[17] = nan, s.f_rest[30] = -nan;
          break;
        case 17:
          s.f_rest[3] = 1e308, s.f_rest[4] = -1e308;
          break;  // band 2 overflows
      }
      splats.push_back(s);
    }
  }
  for (int degree = 0; degree <= 3; ++degree) expect_scalar_bits(splats, degree);
}

// Independently of the scalar rules: Σ' of each lane is J Σ Jᵀ (Eigen's quaternion), and
// the harmonics' colour after, seen from R_J d, is the colour before seen from d.
TEST(SplatBlock, CovarianceAndColourFollowJ) {
  RandomGeometry random(63);
  SplatBlock block;
  std::array<Splat, kSplatLanes> splats;
  for (std::size_t l = 0; l < kSplatLanes; ++l) {
    splats[l] = random_splat(random);
    put(block, l, splats[l]);
  }
  deform_splat_block(block, 3);
  SplatBlock copy = block;
  EXPECT_THROW(deform_splat_block(copy, 4), std::invalid_argument);
  const auto covariance = [](const Vec3& log_scale, const Vec4& q) {
    const Mat3 r = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    return Mat3(r * (2.0 * log_scale).array().exp().matrix().asDiagonal() * r.transpose());
  };
  for (std::size_t l = 0; l < kSplatLanes; ++l) {
    const Splat& s = splats[l];
    const Mat3 expected = s.j * covariance(s.shape.log_scale, s.shape.rotation) * s.j.transpose();
    const Mat3 got = covariance(Vec3(block.log_scale[0][l], block.log_scale[1][l], block.log_scale[2][l]),
                                Vec4(block.rot[0][l], block.rot[1][l], block.rot[2][l], block.rot[3][l]));
    EXPECT_LT((got - expected).norm(), 1e-13 * expected.norm()) << "lane " << l;
    for (int trial = 0; trial < 8; ++trial) {
      const Vec3 d = random.unit_vector(), turned = s.r * d;
      for (std::size_t channel = 0; channel < 3; ++channel) {
        // Bands 1..3 of the 3DGS basis at a direction: sh_band_basis, checked against the
        // reference code's polynomials in sh_rotation_test.
        double before = 0.0, after = 0.0;
        std::size_t c = 15 * channel;
        for (int band = 1; band <= 3; ++band) {
          std::array<double, 7> at_d{}, at_turned{};
          detail::sh_band_basis(band, d.x(), d.y(), d.z(), at_d.data());
          detail::sh_band_basis(band, turned.x(), turned.y(), turned.z(), at_turned.data());
          for (int m = 0; m < 2 * band + 1; ++m, ++c) {
            before += s.f_rest[c] * at_d[static_cast<std::size_t>(m)];
            after += block.f_rest[c][l] * at_turned[static_cast<std::size_t>(m)];
          }
        }
        EXPECT_NEAR(after, before, 1e-12) << "lane " << l << " channel " << channel;
      }
    }
  }
}

}  // namespace
}  // namespace probedeform
