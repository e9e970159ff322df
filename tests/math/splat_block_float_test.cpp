// The float splat block (math/splat_block.hpp, SplatBlockFloat) against the double rules:
// Σ' and the colour seen from rotated directions within 1e-5, on every instruction set this
// CPU runs; the lanes it hands to the double rules are those rules' results rounded to float.
#include <algorithm>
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
#include "math/splat_block.hpp"
#include "math/splat_covariance.hpp"
#include "support/random_rig.hpp"
#include "support/random_splat.hpp"

namespace probedeform {
namespace {

using testing::put;
using testing::random_splat;
using testing::RandomGeometry;
using testing::Splat;

double to_float(double x) { return static_cast<float>(x); }

// A random splat whose every input is a float, as the float block sees it, so that the
// double reference starts there too.
Splat random_float_splat(RandomGeometry& random) {
  Splat s = random_splat(random);
  s.j = s.j.unaryExpr(&to_float);
  s.r = s.r.unaryExpr(&to_float);
  s.shape.log_scale = s.shape.log_scale.unaryExpr(&to_float);
  s.shape.rotation = s.shape.rotation.unaryExpr(&to_float);
  for (double& c : s.f_rest) c = to_float(c);
  return s;
}

SplatShape shape_at(const SplatBlockFloat& block, std::size_t l) {
  return {Vec3(block.log_scale[0][l], block.log_scale[1][l], block.log_scale[2][l]),
          Vec4(block.rot[0][l], block.rot[1][l], block.rot[2][l], block.rot[3][l])};
}

// Bands 1..degree of one channel's coefficients (`c`: 15 a channel apart) at direction d.
double colour(const double* c, int degree, const Vec3& d) {
  double sum = 0.0;
  for (int band = 1; band <= degree; ++band) {
    std::array<double, 7> basis{};
    detail::sh_band_basis(band, d.x(), d.y(), d.z(), basis.data());
    for (int m = 0; m < 2 * band + 1; ++m) sum += *c++ * basis[static_cast<std::size_t>(m)];
  }
  return sum;
}

std::vector<detail::SplatIsa> supported_isas() {
  std::vector<detail::SplatIsa> isas;
  for (const detail::SplatIsa isa : {detail::SplatIsa::Baseline, detail::SplatIsa::Avx2, detail::SplatIsa::Avx512}) {
    if (detail::splat_float_isa_supported(isa)) isas.push_back(isa);
  }
  return isas;
}

// Each lane's Σ' within 1e-5 of the double rules' (relative, Frobenius), rot' unit with
// w >= 0, and the colour after, seen from R_J d, the colour before seen from d within 1e-5.
void expect_double_rules(const std::vector<Splat>& splats, int degree, detail::SplatIsa isa, RandomGeometry& random) {
  const std::size_t count = sh_rest_count(degree);
  for (std::size_t first = 0; first < splats.size(); first += kSplatFloatLanes) {
    SplatBlockFloat block;
    for (std::size_t l = 0; l < kSplatFloatLanes; ++l) put(block, l, splats[first + l]);
    detail::deform_splat_block(block, degree, isa);
    for (std::size_t l = 0; l < kSplatFloatLanes; ++l) {
      const Splat& s = splats[first + l];
      const SplatShape got = shape_at(block, l);
      const Mat3 expected = splat_covariance(deform_splat_shape(s.j, s.shape));
      EXPECT_LT((splat_covariance(got) - expected).norm(), 1e-5 * expected.norm()) << "splat " << first + l;
      EXPECT_NEAR(got.rotation.norm(), 1.0, 1e-6) << "splat " << first + l;
      EXPECT_GE(got.rotation[0], 0.0) << "splat " << first + l;
      std::array<double, 45> after{};
      for (std::size_t c = 0; c < 45; ++c) after[c] = block.f_rest[c][l];
      for (int trial = 0; trial < 4; ++trial) {
        const Vec3 d = random.unit_vector();
        for (std::size_t channel = 0; channel < 3; ++channel) {
          EXPECT_NEAR(colour(after.data() + count * channel, degree, s.r * d),
                      colour(s.f_rest.data() + count * channel, degree, d), 1e-5)
              << "splat " << first + l << " channel " << channel;
        }
      }
    }
  }
}

// Random turns, stretches, shears and mirrors of random splats, every degree and instruction
// set: the double rules' Σ' and colours to float precision.
TEST(SplatBlockFloat, AgreesWithTheDoubleRules) {
  RandomGeometry random(71);
  std::vector<Splat> splats;
  for (int i = 0; i < 2048; ++i) splats.push_back(random_float_splat(random));
  for (const detail::SplatIsa isa : supported_isas()) {
    SCOPED_TRACE("instruction set " + std::to_string(static_cast<int>(isa)));
    for (int degree = 1; degree <= 3; ++degree) expect_double_rules(splats, degree, isa, random);
  }
}

// A splat e^-14 as thick as it is wide: its thinnest σ' to float's relative precision too (a
// decomposition of the formed Σ' would lose it: its error is ε·σ_max², all of σ_min²).
TEST(SplatBlockFloat, ThinSplatsKeepTheirThinAxis) {
  RandomGeometry random(72);
  for (const detail::SplatIsa isa : supported_isas()) {
    SplatBlockFloat block;
    std::vector<Splat> splats;
    for (std::size_t l = 0; l < kSplatFloatLanes; ++l) {
      Splat s = random_float_splat(random);
      s.shape.log_scale = Vec3(-1.0, -2.5, -15.0);
      splats.push_back(s);
      put(block, l, s);
    }
    detail::deform_splat_block(block, 3, isa);
    for (std::size_t l = 0; l < kSplatFloatLanes; ++l) {
      const SplatShape expected = deform_splat_shape(splats[l].j, splats[l].shape);
      std::array<double, 3> want{}, got{};
      for (std::size_t k = 0; k < 3; ++k) {
        want[k] = expected.log_scale(static_cast<Eigen::Index>(k));
        got[k] = block.log_scale[k][l];
      }
      std::sort(want.begin(), want.end());
      std::sort(got.begin(), got.end());
      for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], 1e-5) << "lane " << l << " axis " << k;
    }
  }
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// J exactly the identity leaves scale and rot bit for bit, R_J exactly the identity f_rest;
// lanes beyond float's reach (scales spanning e^-30, J = 0, a zero or huge quaternion,
// NaN or huge inputs) are the double rules' results rounded to float, bit for bit.
TEST(SplatBlockFloat, IdentityAndRareLanes) {
  RandomGeometry random(73);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const detail::SplatIsa isa : supported_isas()) {
    SplatBlockFloat block;
    std::vector<Splat> splats;
    for (std::size_t l = 0; l < kSplatFloatLanes; ++l) {
      Splat s = random_float_splat(random);
      switch (l % 10) {
        case 0:
          s.j = Mat3::Identity();
          break;
        case 1:
          s.r = Mat3::Identity();
          break;
        case 2:
          s.shape.log_scale = Vec3(0.0, -30.0, -3.0);
          break;
        case 3:
          s.j = Mat3::Zero();
          break;
        case 4:
          s.shape.rotation = Vec4::Zero();
          break;
        case 5:
          s.shape.rotation = (s.shape.rotation * 1e18).unaryExpr(&to_float);
          break;
        case 6:
          s.j(2, 1) = nan;
          break;
        case 7:
          s.f_rest[20] = 1e35;
          break;
        default:
          break;  // ordinary
      }
      splats.push_back(s);
      put(block, l, s);
    }
    detail::deform_splat_block(block, 3, isa);
    for (std::size_t l = 0; l < kSplatFloatLanes; ++l) {
      const Splat& s = splats[l];
      SplatBlockFloat one;
      put(one, 0, s);
      if (l % 10 == 0) {
        for (std::size_t k = 0; k < 3; ++k) EXPECT_TRUE(same_bits(block.log_scale[k][l], one.log_scale[k][0]));
        for (std::size_t k = 0; k < 4; ++k) EXPECT_TRUE(same_bits(block.rot[k][l], one.rot[k][0]));
        continue;
      }
      if (l % 10 == 1) {
        for (std::size_t c = 0; c < 45; ++c) EXPECT_TRUE(same_bits(block.f_rest[c][l], one.f_rest[c][0]));
        continue;
      }
      if (l % 10 >= 8) continue;  // ordinary: AgreesWithTheDoubleRules
      const SplatShape expected = deform_splat_shape(s.j, s.shape);
      for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_TRUE(
            same_bits(block.log_scale[k][l], static_cast<float>(expected.log_scale(static_cast<Eigen::Index>(k)))))
            << "lane " << l << " scale_" << k;
      }
      for (std::size_t k = 0; k < 4; ++k) {
        EXPECT_TRUE(same_bits(block.rot[k][l], static_cast<float>(expected.rotation(static_cast<Eigen::Index>(k)))))
            << "lane " << l << " rot_" << k;
      }
      std::array<float, 45> f_rest{};
      for (std::size_t c = 0; c < 45; ++c) f_rest[c] = one.f_rest[c][0];
      rotate_splat_sh(s.r, std::span(f_rest));
      for (std::size_t c = 0; c < 45; ++c) {
        EXPECT_TRUE(same_bits(block.f_rest[c][l], f_rest[c])) << "lane " << l << " f_rest_" << c;
      }
    }
  }
  SplatBlockFloat block{};
  EXPECT_THROW(deform_splat_block(block, 4), std::invalid_argument);
}

}  // namespace
}  // namespace probedeform

namespace probedeform {
namespace {

// splat_rows_to_tile transposes each lane's window into the tile and splat_tile_to_rows puts
// it back, bit for bit, touching nothing else: every width, any number of lanes, NaNs and
// denormals among the values.
TEST(SplatBlockFloat, RowsToTileAndBack) {
  constexpr std::size_t kStride = 70, kMaxWidth = 64;
  std::vector<float> rows(kSplatFloatLanes * kStride);
  for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<float>(i) * 0.5F - 3.0F;
  rows[5] = std::numeric_limits<float>::quiet_NaN();
  rows[kStride + 9] = std::numeric_limits<float>::denorm_min();
  for (std::size_t width = kSplatRowTile; width <= kMaxWidth; width += kSplatRowTile) {
    for (const std::size_t lanes :
         {std::size_t{1}, std::size_t{7}, std::size_t{8}, std::size_t{19}, kSplatFloatLanes}) {
      SCOPED_TRACE("width " + std::to_string(width) + ", lanes " + std::to_string(lanes));
      const std::size_t start = kStride - width;  // the window at the rows' end
      std::vector<float> tile(kMaxWidth * kSplatFloatLanes, -1.0F);
      splat_rows_to_tile(rows.data() + start, kStride, lanes, width, tile.data());
      for (std::size_t l = 0; l < kSplatFloatLanes; ++l) {
        for (std::size_t t = 0; t < width; ++t) {
          const float expected = l < lanes ? rows[l * kStride + start + t] : -1.0F;
          ASSERT_EQ(std::memcmp(&tile[t * kSplatFloatLanes + l], &expected, sizeof(float)), 0) << l << " " << t;
        }
      }
      std::vector<float> back(rows.size(), 9.0F);
      for (std::size_t l = 0; l < lanes; ++l) std::fill_n(back.begin() + l * kStride, start, 11.0F);
      splat_tile_to_rows(tile.data(), lanes, width, back.data() + start, kStride);
      for (std::size_t i = 0; i < back.size(); ++i) {
        const std::size_t l = i / kStride, at = i % kStride;
        const float expected = l >= lanes ? 9.0F : at < start ? 11.0F : rows[i];
        ASSERT_EQ(std::memcmp(&back[i], &expected, sizeof(float)), 0) << i;
      }
    }
  }
}

}  // namespace
}  // namespace probedeform
