#include "math/probe.hpp"

#include <numbers>

#include <gtest/gtest.h>

#include "math/so3.hpp"
#include "math/sym3.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;
using testing::relative_error;

// A = M M0^-1 takes the rest frame to the posed one.
TEST(ProbeTransform, TakesRestFrameToPose) {
  RandomGeometry random(21);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat4 rest = random.frame(), pose = random.pose_of(rest);
    EXPECT_LT(relative_error(probe_transform(rest, pose) * rest, pose), 1e-13);
  }
}

// φ(ψ(A)) = A: the 12 numbers describe the probe completely.
TEST(Parametrise, ComposeInvertsIt) {
  RandomGeometry random(22);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat4 rest = random.frame(), pose = random.pose_of(rest, 3.0);
    const ProbeParameters p = parametrise(rest, pose);
    EXPECT_LT(relative_error(compose(p), probe_transform(rest, pose)), 1e-12);
    EXPECT_LE(p.omega.norm(), std::numbers::pi + 1e-12);  // principal without a hint
    EXPECT_LT((p.log_stretch - p.log_stretch.transpose()).norm(), 1e-15);
  }
}

// The literal meaning of each number: a probe at c turned about z by 30 degrees, scaled
// 2x along x, moved by t: ω = 30° z, Y = diag(log 2, 0, 0), t, and A x = Â (x - c) + c + t.
TEST(Parametrise, LiteralProbe) {
  const Vec3 c(1, 2, 3), t(0.5, -1, 0);
  const double angle = std::numbers::pi / 6.0;
  const Mat3 r = exp_so3(Vec3::UnitZ() * angle);
  const Mat3 s = Vec3(2, 1, 1).asDiagonal();
  const ProbeParameters p = parametrise(make_affine(Mat3::Identity(), c), make_affine(r * s, c + t));
  EXPECT_LT((p.omega - Vec3::UnitZ() * angle).norm(), 1e-14);
  EXPECT_NEAR(p.log_stretch(0, 0), std::log(2.0), 1e-14);
  EXPECT_LT((p.displacement - t).norm(), 1e-14);
  EXPECT_LT((p.centre - c).norm(), 0.0 + 1e-15);
  const Vec3 x(4, 5, 6);
  EXPECT_LT(((compose(p) * x.homogeneous()).head<3>() - (r * s * (x - c) + c + t)).norm(), 1e-13);
}

// A hint picks the branch: two full turns stay two full turns.
TEST(Parametrise, HintKeepsTheBranch) {
  const Vec3 omega = Vec3::UnitX() * 4.0 * std::numbers::pi;
  const ProbeParameters p = parametrise(Mat4::Identity(), make_affine(exp_so3(omega), Vec3::Zero()), omega);
  EXPECT_LT((p.omega - omega).norm(), 1e-12);
}

}  // namespace
}  // namespace probedeform
