#include "math/attribute_rules.hpp"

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

#include "math/polar.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;

constexpr std::array<AttributeType, 7> kAllTypes = {
    AttributeType::Point,          AttributeType::Vector, AttributeType::Normal, AttributeType::QuaternionXyzw,
    AttributeType::QuaternionWxyz, AttributeType::Matrix, AttributeType::None};

// The rotation of J computed independently of polar.hpp: U Vᵀ from Eigen's SVD, its sign
// fixed so that it is a rotation (det J > 0 in every caller here).
Mat3 svd_rotation(const Mat3& j) {
  const Eigen::JacobiSVD<Mat3> svd(j, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

// A random J with det > 0: a turn times a stretch with shear.
Mat3 random_linear(RandomGeometry& random) { return random.rotation() * random.stretch(0.3, 3.0); }

// Any 3x3 matrix, entries uniform in [-scale, scale].
Mat3 random_matrix(RandomGeometry& random, double scale = 1.0) {
  Mat3 m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = random.uniform(-scale, scale);
  return m;
}

Eigen::Quaterniond from_xyzw(const Vec4& q) { return {q[3], q[0], q[1], q[2]}; }

bool same_bits(const double* a, const double* b, std::size_t n) { return std::memcmp(a, b, n * sizeof(double)) == 0; }

// Houdini's type info for its standard names; names are case-sensitive (n is not N), and
// rest, which sounds like a position, stays as it is.
TEST(DefaultAttributeType, FollowsHoudini) {
  for (const char* name : {"v", "up", "accel", "force"}) {
    EXPECT_EQ(default_attribute_type(name), AttributeType::Vector) << name;
  }
  EXPECT_EQ(default_attribute_type("N"), AttributeType::Normal);
  EXPECT_EQ(default_attribute_type("orient"), AttributeType::QuaternionXyzw);
  EXPECT_EQ(default_attribute_type("transform"), AttributeType::Matrix);
  for (const char* name : {"rest", "pscale", "scale", "Cd", "id", "age", "life", "n", "V", "P"}) {
    EXPECT_EQ(default_attribute_type(name), AttributeType::None) << name;
  }
}

TEST(AttributeComponentCounts, ArePerType) {
  for (AttributeType type : {AttributeType::Point, AttributeType::Vector, AttributeType::Normal}) {
    EXPECT_TRUE(accepts_component_count(type, 3));
    EXPECT_FALSE(accepts_component_count(type, 4));
  }
  for (AttributeType type : {AttributeType::QuaternionXyzw, AttributeType::QuaternionWxyz}) {
    EXPECT_TRUE(accepts_component_count(type, 4));
    EXPECT_FALSE(accepts_component_count(type, 3));
  }
  EXPECT_TRUE(accepts_component_count(AttributeType::Matrix, 9));
  EXPECT_TRUE(accepts_component_count(AttributeType::Matrix, 16));
  EXPECT_FALSE(accepts_component_count(AttributeType::Matrix, 12));
  EXPECT_TRUE(attribute_component_counts(AttributeType::None).empty());
  EXPECT_TRUE(accepts_component_count(AttributeType::None, 7));
  std::array<double, 3> three{};
  EXPECT_THROW(deform_attribute(AttributeType::QuaternionXyzw, {}, three), std::invalid_argument);
}

// J = I (a still rig, or one that only translates): every rule gives its input back bit for
// bit, -0, subnormals and unnormalised values included (J v with J = I would turn -0 into
// +0: 1·(-0) + 0·y = +0).
TEST(DeformAttribute, IdentityKeepsEveryBit) {
  const double tiny = std::numeric_limits<double>::denorm_min();
  const std::vector<double> input = {-0.0, 0.1, -3.0, tiny, 2.5, -0.0, 7.0,  1e-300,
                                     0.0,  4.0, -0.0, 1.0,  0.3, 0.0,  -0.0, 1.0};
  AttributeFrame still;  // J = I, offset 0, R_J = I
  for (AttributeType type : kAllTypes) {
    for (std::size_t n : {std::size_t{3}, std::size_t{4}, std::size_t{9}, std::size_t{16}}) {
      if (!accepts_component_count(type, n)) continue;
      std::vector<double> value(input.begin(), input.begin() + static_cast<std::ptrdiff_t>(n));
      deform_attribute(type, still, value);
      EXPECT_TRUE(same_bits(value.data(), input.data(), n))
          << "type " << static_cast<int>(type) << " with " << n << " components";
    }
  }
}

// A pure translation moves points (and a 4x4's translation) but no other component: where
// the offset is 0 the component keeps its bits, -0 included.
TEST(DeformAttribute, TranslationMovesOnlyPoints) {
  AttributeFrame shift;
  shift.map.offset = Vec3(0.5, 0.0, -2.0);
  std::array<double, 3> p = {1.0, -0.0, 3.0};
  deform_attribute(AttributeType::Point, shift, p);
  EXPECT_EQ(p[0], 1.5);
  EXPECT_TRUE(std::signbit(p[1]));
  EXPECT_EQ(p[2], 1.0);
  for (AttributeType type : {AttributeType::Vector, AttributeType::Normal}) {
    std::array<double, 3> v = {1.0, -0.0, 3.0};
    const std::array<double, 3> before = v;
    deform_attribute(type, shift, v);
    EXPECT_TRUE(same_bits(v.data(), before.data(), 3)) << static_cast<int>(type);
  }
  // Row-major 4x4: the translation is column 3 (components 3, 7, 11).
  std::array<double, 16> m = {1, 0, 0, 10, 0, 1, 0, -0.0, 0, 0, 1, 30, 0, 0, 0, 1};
  deform_attribute(AttributeType::Matrix, shift, m);
  EXPECT_EQ(m[3], 10.5);
  EXPECT_TRUE(std::signbit(m[7]));
  EXPECT_EQ(m[11], 28.0);
}

// Points, vectors and matrices against the direct products, and the row-major span layout:
// an asymmetric M and J catch a transpose anywhere.
TEST(DeformAttribute, LinearRulesAreTheDirectProducts) {
  RandomGeometry random(21);
  for (int trial = 0; trial < 50; ++trial) {
    AttributeFrame at;
    at.map.linear = random_matrix(random, 2.0);
    at.map.offset = random.vector(3.0);
    const Vec3 x = random.vector(2.0);

    std::array<double, 3> p = {x[0], x[1], x[2]};
    deform_attribute(AttributeType::Point, at, p);
    EXPECT_LT((Vec3(p[0], p[1], p[2]) - (at.map.linear * x + at.map.offset)).norm(), 1e-14);

    std::array<double, 3> v = {x[0], x[1], x[2]};
    deform_attribute(AttributeType::Vector, at, v);
    EXPECT_LT((Vec3(v[0], v[1], v[2]) - at.map.linear * x).norm(), 1e-14);

    const Mat3 m3 = random_matrix(random);
    std::array<double, 9> c9;
    for (int i = 0; i < 9; ++i) c9[static_cast<std::size_t>(i)] = m3(i / 3, i % 3);
    deform_attribute(AttributeType::Matrix, at, c9);
    const Mat3 expected3 = at.map.linear * m3;
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(c9[static_cast<std::size_t>(i)], expected3(i / 3, i % 3), 1e-14);

    // An affine M: the result is A M with A the point's map (its last row stays 0 0 0 1).
    const Mat4 m4 = make_affine(random_matrix(random), random.vector(5.0));
    std::array<double, 16> c16;
    for (int i = 0; i < 16; ++i) c16[static_cast<std::size_t>(i)] = m4(i / 4, i % 4);
    deform_attribute(AttributeType::Matrix, at, c16);
    const Mat4 expected4 = at.map.matrix() * m4;
    for (int i = 0; i < 16; ++i) {
      EXPECT_NEAR(c16[static_cast<std::size_t>(i)], expected4(i / 4, i % 4), 1e-13);
    }
  }
}

// Normals: the defining property, independent of any formula: a tangent t ⊥ n, carried as a
// vector (J t), stays ⊥ the carried normal; n' points to the same side as J^-T n (computed
// with an explicit inverse); |n'| = |n|, so unit stays unit. Random J, some with det < 0.
TEST(DeformNormal, StaysPerpendicularToCarriedTangentsAndKeepsLength) {
  RandomGeometry random(22);
  for (int trial = 0; trial < 200; ++trial) {
    Mat3 j = random_linear(random);
    if (trial % 4 == 3) j.col(0) = -j.col(0);  // a reflection
    const double length = trial % 2 == 0 ? 1.0 : random.uniform(0.01, 100.0);
    const Vec3 n = random.unit_vector() * length;
    const Vec3 n2 = deform_normal(j, n);
    EXPECT_NEAR(n2.norm(), length, 1e-15 * length);
    const Vec3 t = n.cross(random.unit_vector());
    EXPECT_LT(std::abs((j * t).dot(n2)) / ((j * t).norm() * n2.norm()), 1e-14);
    EXPECT_GT((j.inverse().transpose() * n).dot(n2), 0.0);
  }
  EXPECT_EQ(deform_normal(random_linear(random), Vec3::Zero()), Vec3::Zero());
  // A rank-1 J maps every normal's cofactor image to 0: zero, not NaN.
  const Mat3 rank1 = Vec3(1, 2, 3) * Vec3(0.5, -1, 2).transpose();
  EXPECT_EQ(deform_normal(rank1, Vec3(0, 0, 1)), Vec3::Zero());
}

// A rigid J (a rotation R): orient becomes R composed with the input, R(q') = R R(q), to
// rounding; the test's R(q) is Eigen's.
TEST(DeformQuaternion, RigidMapComposesTheRotation) {
  RandomGeometry random(23);
  double worst = 0.0;
  for (int trial = 0; trial < 500; ++trial) {
    const Mat3 r = random.rotation();
    const Eigen::Quaterniond q(random.rotation());
    const Vec4 xyzw(q.x(), q.y(), q.z(), q.w());
    const Vec4 out = deform_quaternion_xyzw(r, xyzw);
    const double error = (from_xyzw(out).toRotationMatrix() - r * q.toRotationMatrix()).norm();
    worst = std::max(worst, error);
  }
  EXPECT_LT(worst, 2e-15);
}

// A rotation-free stretch (symmetric positive definite J) has R_J = I, so orient stays (to
// rounding of the polar factor; exactly where R_J is exactly I).
TEST(DeformQuaternion, StretchLeavesItAlone) {
  RandomGeometry random(24);
  for (int trial = 0; trial < 100; ++trial) {
    const Mat3 j = random.stretch(0.2, 5.0);
    const Mat3 r_j = polar_decompose(j).rotation;
    EXPECT_LT((r_j - Mat3::Identity()).norm(), 1e-14);
    const Eigen::Quaterniond q(random.rotation());
    const Vec4 xyzw(q.x(), q.y(), q.z(), q.w());
    EXPECT_LT((deform_quaternion_xyzw(r_j, xyzw) - xyzw).norm(), 1e-14);
  }
}

// General J: R(q') = R_J R(q) with R_J from an SVD in the test; the input's length and the
// sign of its w are kept (large turns make the product change hemisphere often, so the sign
// fix is exercised); wxyz storage is the same rule on permuted components.
TEST(DeformQuaternion, ComposesPolarRotationKeepsLengthAndHemisphere) {
  RandomGeometry random(25);
  int flips_needed = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Mat3 j = random_linear(random);
    const Mat3 r_j = svd_rotation(j);
    Eigen::Quaterniond q(random.rotation());
    if (trial % 2 == 1) q.coeffs() = -q.coeffs();  // w < 0 half the time
    const double length = random.uniform(0.1, 10.0);
    const Vec4 xyzw = Vec4(q.x(), q.y(), q.z(), q.w()) * length;
    const Vec4 out = deform_quaternion_xyzw(r_j, xyzw);
    EXPECT_NEAR(out.norm(), length, 1e-15 * length);
    if (xyzw[3] >= 0.0) {
      EXPECT_GE(out[3], 0.0);
    } else {
      EXPECT_LE(out[3], 0.0);
    }
    const Eigen::Quaterniond product = Eigen::Quaterniond(r_j) * q;
    if ((product.w() >= 0.0) != (q.w() >= 0.0)) ++flips_needed;
    EXPECT_LT((from_xyzw(out).normalized().toRotationMatrix() - r_j * q.toRotationMatrix()).norm(), 4e-15);
    const Vec4 wxyz(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
    const Vec4 out_wxyz = deform_quaternion_wxyz(r_j, wxyz);
    EXPECT_EQ(out_wxyz, Vec4(out[3], out[0], out[1], out[2]));
  }
  EXPECT_GT(flips_needed, 50);
  EXPECT_EQ(deform_quaternion_xyzw(svd_rotation(random_linear(random)), Vec4::Zero()), Vec4::Zero());
}

}  // namespace
}  // namespace probedeform
