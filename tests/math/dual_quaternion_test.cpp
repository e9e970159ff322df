// Tests for dual quaternions: the motion they encode, blending (Kavan et al. 2008) and
// the quaternion helpers. Rotations are checked against Eigen's own quaternion-to-matrix
// conversion and points are moved explicitly, R x + t.
#include "math/dual_quaternion.hpp"
#include "util/seeded_random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace probedeform {
namespace {

constexpr double kPi = std::numbers::pi;

Quaternion random_rotation(SeededRandom& rng) {
  std::normal_distribution<double> gauss;
  return Quaternion(gauss(rng), gauss(rng), gauss(rng), gauss(rng)).normalized();
}

Vec3 random_vector(SeededRandom& rng, double scale) {
  std::normal_distribution<double> gauss;
  return scale * Vec3(gauss(rng), gauss(rng), gauss(rng));
}

// The motion moves random points as x -> R x + t.
void expect_moves_points_like(const Affine& motion, const Mat3& r, const Vec3& t, SeededRandom& rng) {
  for (int i = 0; i < 10; ++i) {
    const Vec3 x = random_vector(rng, 5.0);
    EXPECT_LT((motion.apply(x) - (r * x + t)).norm(), 1e-13 * (1.0 + x.norm() + t.norm()));
  }
}

TEST(DualQuaternion, DefaultIsIdentity) {
  // DualQuaternion{} is (1, 0): the identity the blends give the weight left over.
  const Affine motion = rigid_motion(DualQuaternion{});
  EXPECT_EQ(motion.linear, Mat3::Identity());
  EXPECT_EQ(motion.offset, Vec3::Zero());
}

TEST(DualQuaternion, EncodesRotationThenTranslation) {
  // x -> R x + t, literally: a quarter turn about z, then a shift along x.
  const Quaternion quarter(Eigen::AngleAxisd(0.5 * kPi, Vec3::UnitZ()));
  const Affine motion = rigid_motion(make_dual_quat(quarter, Vec3(1.0, 0.0, 0.0)));
  // (1, 0, 0) turns to (0, 1, 0), then shifts to (1, 1, 0).
  EXPECT_LT((motion.apply(Vec3::UnitX()) - Vec3(1.0, 1.0, 0.0)).norm(), 1e-15);
}

TEST(DualQuaternion, ReproducesRandomMotions) {
  // make_dual_quat then rigid_motion is the motion (R, t) itself, on random points.
  SeededRandom rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const Quaternion q = random_rotation(rng);
    const Vec3 t = random_vector(rng, 10.0);
    const DualQuaternion dq = make_dual_quat(q, t);
    // A unit dual quaternion: |real| = 1 and real · dual = 0.
    EXPECT_NEAR(dq.real.norm(), 1.0, 1e-15);
    EXPECT_NEAR(dot(dq.real, dq.dual), 0.0, 1e-14);
    expect_moves_points_like(rigid_motion(dq), q.toRotationMatrix(), t, rng);
  }
}

TEST(DualQuaternion, AntipodalQuaternionIsTheSameMotion) {
  // q and -q are the same rotation, and (-q, ½ t (-q)) = -(q, ½ t q) the same motion.
  SeededRandom rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const Quaternion q = random_rotation(rng);
    const Vec3 t = random_vector(rng, 10.0);
    const Quaternion minus_q(-q.coeffs());
    expect_moves_points_like(rigid_motion(make_dual_quat(minus_q, t)), q.toRotationMatrix(), t, rng);
  }
}

TEST(DualQuaternion, BlendWithWeightsOneZeroIsTheFirst) {
  // Every blend mode reproduces probe k when w = e_k (math.md).
  SeededRandom rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Quaternion q1 = random_rotation(rng);
    const Vec3 t1 = random_vector(rng, 10.0);
    const DualQuaternion a = make_dual_quat(q1, t1);
    const DualQuaternion b = make_dual_quat(random_rotation(rng), random_vector(rng, 10.0));
    DualQuaternion sum{Quaternion(0, 0, 0, 0), Quaternion(0, 0, 0, 0)};
    add_scaled(sum, 1.0, a);
    add_scaled(sum, 0.0, b);
    expect_moves_points_like(rigid_motion(sum), q1.toRotationMatrix(), t1, rng);
  }
}

TEST(DualQuaternion, NormalisesByTheRealPart) {
  // A blend with total weight c != 1 is c times a unit dual quaternion when the motions
  // agree: rigid_motion divides c out.
  SeededRandom rng(4);
  const Quaternion q = random_rotation(rng);
  const Vec3 t = random_vector(rng, 10.0);
  DualQuaternion sum{Quaternion(0, 0, 0, 0), Quaternion(0, 0, 0, 0)};
  add_scaled(sum, 2.5, make_dual_quat(q, t));
  expect_moves_points_like(rigid_motion(sum), q.toRotationMatrix(), t, rng);
}

TEST(DualQuaternion, EqualRotationsAverageTheTranslations) {
  // With a common rotation q, Σ w_i (q, ½ t_i q) = (q, ½ t̄ q) for Σ w = 1: DLB then
  // translates by the weighted mean.
  SeededRandom rng(5);
  const Quaternion q = random_rotation(rng);
  const Vec3 t1 = random_vector(rng, 10.0);
  const Vec3 t2 = random_vector(rng, 10.0);
  DualQuaternion sum{Quaternion(0, 0, 0, 0), Quaternion(0, 0, 0, 0)};
  add_scaled(sum, 0.25, make_dual_quat(q, t1));
  add_scaled(sum, 0.75, make_dual_quat(q, t2));
  expect_moves_points_like(rigid_motion(sum), q.toRotationMatrix(), 0.25 * t1 + 0.75 * t2, rng);
}

TEST(DualQuaternion, CoaxialRotationsBlendToTheMeanAngle) {
  // Equal weights on turns by α and β about one axis give the turn by (α + β)/2 (the sum
  // of two unit quaternions bisects them): no candy-wrapper collapse.
  const Vec3 axis = Vec3(1.0, 2.0, 2.0) / 3.0;
  const double alpha = 0.3;
  const double beta = 2.9;
  DualQuaternion sum{Quaternion(0, 0, 0, 0), Quaternion(0, 0, 0, 0)};
  add_scaled(sum, 0.5, make_dual_quat(Quaternion(Eigen::AngleAxisd(alpha, axis)), Vec3::Zero()));
  add_scaled(sum, 0.5, make_dual_quat(Quaternion(Eigen::AngleAxisd(beta, axis)), Vec3::Zero()));
  const Mat3 expected = Eigen::AngleAxisd(0.5 * (alpha + beta), axis).toRotationMatrix();
  const Affine motion = rigid_motion(sum);
  EXPECT_LT((motion.linear - expected).norm(), 1e-15);
  EXPECT_LT(motion.offset.norm(), 1e-15);
}

TEST(DualQuaternion, BlendIsAlwaysRigid) {
  // Kavan's point: any blend, however mixed, normalises to a rotation plus a translation,
  // and the translation is finite.
  SeededRandom rng(6);
  std::uniform_real_distribution<double> weight(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    DualQuaternion sum{Quaternion(0, 0, 0, 0), Quaternion(0, 0, 0, 0)};
    const Quaternion reference = random_rotation(rng);
    for (int i = 0; i < 4; ++i) {
      DualQuaternion q = make_dual_quat(random_rotation(rng), random_vector(rng, 10.0));
      // Align signs to the first, as the blend does.
      const double sign = dot(q.real, reference) < 0.0 ? -1.0 : 1.0;
      add_scaled(sum, sign * weight(rng), q);
    }
    const Affine motion = rigid_motion(sum);
    EXPECT_LT((motion.linear.transpose() * motion.linear - Mat3::Identity()).norm(), 1e-14);
    EXPECT_NEAR(motion.linear.determinant(), 1.0, 1e-14);
    EXPECT_TRUE(motion.offset.allFinite());
  }
}

TEST(DualQuaternion, CancellingBlendIsIdentity) {
  // a - a: the real part is exactly 0, so no rotation is defined; the header promises the
  // identity rather than NaN.
  SeededRandom rng(7);
  const DualQuaternion a = make_dual_quat(random_rotation(rng), random_vector(rng, 1.0));
  DualQuaternion sum = a;
  add_scaled(sum, -1.0, a);
  const Affine motion = rigid_motion(sum);
  EXPECT_EQ(motion.linear, Mat3::Identity());
  EXPECT_EQ(motion.offset, Vec3::Zero());
}

TEST(Quaternion, Helpers) {
  // dot is the 4-vector dot product: 1 with itself, -1 with its antipode.
  SeededRandom rng(8);
  const Quaternion q = random_rotation(rng);
  EXPECT_NEAR(dot(q, q), 1.0, 1e-15);
  EXPECT_NEAR(dot(q, Quaternion(-q.coeffs())), -1.0, 1e-15);
  EXPECT_EQ(dot(Quaternion(1, 2, 3, 4), Quaternion(5, 6, 7, 8)), 1.0 * 5 + 2 * 6 + 3 * 7 + 4 * 8);
  // add_scaled on quaternions.
  Quaternion sum(0, 0, 0, 0);
  add_scaled(sum, 2.0, q);
  EXPECT_EQ(sum.coeffs(), (2.0 * q.coeffs()).eval());
  // normalised_or_identity: direction kept, zero gives the identity.
  EXPECT_LT((normalised_or_identity(sum).coeffs() - q.coeffs()).norm(), 1e-15);
  EXPECT_EQ(normalised_or_identity(Quaternion(0, 0, 0, 0)).coeffs(), Quaternion::Identity().coeffs());
}

}  // namespace
}  // namespace probedeform
