// Tests for src/rig/rig_pose.cpp: the posed frame a PoseSpec describes, the rotation it
// states, and which matrices are probe frames.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>

#include "rig/rig.hpp"

namespace probedeform {
namespace {

constexpr double pi = std::numbers::pi;

// A rest frame that is neither at the origin nor aligned with the world, so that "along
// the rest axes" and "about the centre" are visible in the result.
Mat4 tilted_rest() {
  const Mat3 axes =
      Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix() * Vec3(1.0, 0.5, 2.0).asDiagonal();
  return make_affine(axes, Vec3(1, 2, 3));
}

// rig.md: scale along the rest axes, then rotate (world axis) about the centre, then
// translate. Built by hand with Eigen's own angle-axis, independent of exp_so3.
TEST(PoseFrame, ScaleRotateTranslateMatchesHandBuiltMatrix) {
  const Mat4 rest = tilted_rest();
  PoseSpec pose;
  pose.scale = Vec3(2, 3, 4);
  pose.rotate = AxisAngle{Vec3(1, 1, 0).normalized(), 60.0};
  pose.translate = Vec3(5, -1, 2);
  const Mat3 rotation = Eigen::AngleAxisd(pi / 3, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  Mat4 expected = Mat4::Identity();
  expected.topLeftCorner<3, 3>() = rotation * linear_part(rest) * Vec3(2, 3, 4).asDiagonal();
  expected.topRightCorner<3, 1>() = Vec3(1, 2, 3) + Vec3(5, -1, 2);
  EXPECT_TRUE(pose_frame(rest, pose).isApprox(expected, 1e-14)) << pose_frame(rest, pose);
  EXPECT_EQ(pose_frame(rest, pose).row(3), Eigen::RowVector4d(0, 0, 0, 1));
}

// Scale multiplies the probe's own axes: with the rest x axis along world y, a scale of 2
// in x doubles the world-y column, and leaves world x alone.
TEST(PoseFrame, ScaleIsAlongTheRestAxes) {
  Mat3 axes;
  axes << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  PoseSpec pose;
  pose.scale = Vec3(2, 1, 1);
  const Mat4 posed = pose_frame(make_affine(axes, Vec3::Zero()), pose);
  EXPECT_EQ(linear_part(posed).col(0), Vec3(0, 2, 0));
  EXPECT_EQ(linear_part(posed).col(1), Vec3(-1, 0, 0));
}

// A rotation turns the probe about its own centre: the centre does not move.
TEST(PoseFrame, RotationKeepsTheCentre) {
  PoseSpec pose;
  pose.rotate = AxisAngle{Vec3::UnitZ(), 123.0};
  EXPECT_EQ(translation_part(pose_frame(tilted_rest(), pose)), Vec3(1, 2, 3));
}

// No change given: the rest frame itself. A matrix: that matrix, whatever the rest.
TEST(PoseFrame, DefaultAndMatrix) {
  EXPECT_TRUE(pose_frame(tilted_rest(), PoseSpec{}).isApprox(tilted_rest(), 1e-15));
  PoseSpec pose;
  pose.matrix = make_affine(2.0 * Mat3::Identity(), Vec3(7, 8, 9));
  EXPECT_EQ(pose_frame(tilted_rest(), pose), *pose.matrix);
}

// The stated angle is kept beyond a turn (720 degrees is 4π, not 0), and only a rotate
// states one.
TEST(StatedRotation, AxisTimesRadians) {
  PoseSpec pose;
  EXPECT_FALSE(stated_rotation(pose).has_value());
  pose.rotate = AxisAngle{Vec3::UnitZ(), 720.0};
  ASSERT_TRUE(stated_rotation(pose).has_value());
  EXPECT_NEAR((*stated_rotation(pose) - Vec3(0, 0, 4 * pi)).norm(), 0.0, 1e-15);
  pose.rotate = AxisAngle{Vec3(0, -1, 0), 90.0};
  EXPECT_NEAR((*stated_rotation(pose) - Vec3(0, -pi / 2, 0)).norm(), 0.0, 1e-15);
  pose.matrix = Mat4::Identity();  // a matrix wins over everything else
  EXPECT_FALSE(stated_rotation(pose).has_value());
}

TEST(FrameDefect, ClassifiesFrames) {
  EXPECT_FALSE(frame_defect(Mat4::Identity()).has_value());
  EXPECT_FALSE(frame_defect(tilted_rest()).has_value());
  Mat4 mirrored = Mat4::Identity();
  mirrored(1, 1) = -1;
  EXPECT_EQ(frame_defect(mirrored), FrameDefect::Mirrored);
  Mat4 singular = Mat4::Identity();
  singular(2, 2) = 0;
  EXPECT_EQ(frame_defect(singular), FrameDefect::Singular);
  Mat4 infinite = Mat4::Identity();
  infinite(0, 3) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(frame_defect(infinite), FrameDefect::NotFinite);
  Mat4 nan = Mat4::Identity();
  nan(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(frame_defect(nan), FrameDefect::NotFinite);
  // Entries of 1e200 are finite, but det = 1e600 is not.
  EXPECT_EQ(frame_defect(make_affine(1e200 * Mat3::Identity(), Vec3::Zero())), FrameDefect::NotFinite);
}

// The singular test is relative to the axes' lengths: a uniformly tiny frame is fine, a
// frame whose axes are 1e-13 radians apart is not, and one 1e-11 apart still is.
TEST(FrameDefect, SingularIsRelative) {
  EXPECT_FALSE(frame_defect(make_affine(1e-50 * Mat3::Identity(), Vec3::Zero())).has_value());
  const auto sheared = [](double angle) {
    Mat3 axes = Mat3::Identity();
    axes.col(1) = Vec3(std::cos(angle), std::sin(angle), 0);
    return make_affine(axes, Vec3::Zero());
  };
  EXPECT_EQ(frame_defect(sheared(1e-13)), FrameDefect::Singular);
  EXPECT_FALSE(frame_defect(sheared(1e-11)).has_value());
  EXPECT_EQ(frame_defect(sheared(-1e-11)), FrameDefect::Mirrored);
}

// A = M M0^-1 is judged by its singular values (its stretches), not its entries: a big
// rotation-free translation is fine, a stretch of 1e16 or 1e-16 is out of range, and
// stretches 1e13 apart are ill-conditioned, even though each frame alone is valid.
TEST(TransformDefect, ClassifiesTransforms) {
  const Mat4 rest = tilted_rest();
  const auto posed = [&](const Vec3& scale, const Vec3& translate) {
    PoseSpec pose;
    pose.scale = scale;
    pose.translate = translate;
    return pose_frame(rest, pose);
  };
  EXPECT_FALSE(transform_defect(rest, rest).has_value());
  EXPECT_FALSE(transform_defect(rest, posed(Vec3(1e6, 1e-6, 1), Vec3(1e90, 0, 0))).has_value());
  EXPECT_EQ(transform_defect(rest, posed(Vec3(1e16, 1e16, 1e16), Vec3::Zero())), TransformDefect::OutOfRange);
  EXPECT_EQ(transform_defect(rest, posed(Vec3(1e-16, 1e-16, 1e-16), Vec3::Zero())), TransformDefect::OutOfRange);
  EXPECT_EQ(transform_defect(rest, posed(Vec3(1e13, 1, 1), Vec3::Zero())), TransformDefect::IllConditioned);
  // t = T(M) - T(M0) overflows although both centres are finite.
  const Mat4 far_rest = make_affine(Mat3::Identity(), Vec3(-1.5e308, 0, 0));
  const Mat4 far_pose = make_affine(Mat3::Identity(), Vec3(1.5e308, 0, 0));
  EXPECT_EQ(transform_defect(far_rest, far_pose), TransformDefect::OutOfRange);
  EXPECT_EQ(transform_defect_message(TransformDefect::IllConditioned),
            "probe transform ill-conditioned, its stretches differ by more than 1e12");
}

TEST(FrameDefect, Messages) {
  EXPECT_EQ(frame_defect_message(FrameDefect::Mirrored), "mirrored frame (det < 0)");
  EXPECT_EQ(frame_defect_message(FrameDefect::Singular), "singular frame");
  EXPECT_EQ(frame_defect_message(FrameDefect::NotFinite), "frame not finite");
}

}  // namespace
}  // namespace probedeform
