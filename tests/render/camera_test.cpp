// Cameras and projection (src/render/camera.cpp).
#include "render/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "util/error.hpp"

namespace probedeform::render {
namespace {

std::string camera_error(const Camera& camera) {
  try {
    check_camera(camera);
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

TEST(CheckCamera, NamesWhatIsWrong) {
  Camera camera;
  EXPECT_EQ(camera_error(camera), "");
  Camera same = camera;
  same.at = same.from;
  EXPECT_EQ(camera_error(same), "--camera: from and at are the same point");
  Camera parallel = camera;
  parallel.up = Vec3(0, 3, 0);  // along the view direction (0, 5, 0)
  EXPECT_EQ(camera_error(parallel), "--camera: up is parallel to the view direction");
  Camera zero_up = camera;
  zero_up.up = Vec3::Zero();
  EXPECT_EQ(camera_error(zero_up).rfind("--camera: ", 0), 0u);
  Camera wide = camera;
  wide.fov_degrees = 190;
  EXPECT_EQ(camera_error(wide), "--camera: fov must be in (0, 180) degrees, got 190");
  Camera flat = camera;
  flat.fov_degrees = 0;
  EXPECT_EQ(camera_error(flat), "--camera: fov must be in (0, 180) degrees, got 0");
  Camera nan = camera;
  nan.from.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(camera_error(nan), "--camera: not a finite number");
  EXPECT_THROW(Projection(same, 10, 10), InputError);
}

// Eye at (0, -10, 0) looking at the origin, fov 90, 100 x 100: focal length 50 pixels per
// unit at depth 1. The origin is on the axis, so it lands on the picture's centre exactly;
// x goes right and z up, so (1, 0, 1) lands 5 pixels right of and above the centre.
TEST(Projection, AKnownCamera) {
  const Camera camera{Vec3(0, -10, 0), Vec3::Zero(), Vec3::UnitZ(), 90.0};
  const Projection projection(camera, 100, 100);
  const auto origin = projection.project(Vec3::Zero());
  ASSERT_TRUE(origin);
  EXPECT_EQ(origin->x, 50.0);
  EXPECT_EQ(origin->y, 50.0);
  EXPECT_EQ(origin->depth, 10.0);
  const auto corner = projection.project(Vec3(1, 0, 1));
  ASSERT_TRUE(corner);
  EXPECT_NEAR(corner->x, 55.0, 1e-12);
  EXPECT_NEAR(corner->y, 45.0, 1e-12);
  EXPECT_NEAR(projection.pixel_size_at(10.0), 0.2, 1e-15);
  EXPECT_TRUE(projection.ray_to(Vec3(0, 5, 0)).isApprox(Vec3::UnitY()));
  EXPECT_TRUE(projection.forward().isApprox(Vec3::UnitY()));
  // On and behind the eye's plane: nothing.
  EXPECT_FALSE(projection.project(Vec3(3, -10, 0)));
  EXPECT_FALSE(projection.project(Vec3(0, -11, 0)));
}

// jacobian() against central differences of project() at points off the axis (where the
// perspective term matters) of a camera looking down at a slant; nothing behind the eye.
TEST(Projection, TheJacobianIsTheDerivativeOfTheProjection) {
  const Camera camera{Vec3(2, -6, 3), Vec3(0.5, 0, -0.5), Vec3::UnitZ(), 40.0};
  const Projection projection(camera, 160, 120);
  for (const Vec3& p : {Vec3(1.3, 2.0, -0.7), Vec3(-2, 1, 1.5), Vec3(0.5, 0, -0.5)}) {
    const Eigen::Matrix<double, 2, 3> j = projection.jacobian(p);
    constexpr double h = 1e-5;
    for (int k = 0; k < 3; ++k) {
      const Vec3 step = h * Vec3::Unit(k);
      const auto plus = projection.project(p + step), minus = projection.project(p - step);
      ASSERT_TRUE(plus && minus);
      EXPECT_NEAR(j(0, k), (plus->x - minus->x) / (2 * h), 1e-5 * j.norm()) << k;
      EXPECT_NEAR(j(1, k), (plus->y - minus->y) / (2 * h), 1e-5 * j.norm()) << k;
    }
  }
  EXPECT_TRUE(projection.jacobian(Vec3(4, -10, 6)).isZero());
}

// The eight corners of a lopsided box in a wide and in a tall picture: all in front of the
// eye and inside the frame, with some margin, and the box is not lost in the middle.
TEST(FrameBox, ShowsAllEightCornersInsideTheFrame) {
  const Vec3 low(-1, -2, 0), high(3, 1, 5);
  for (const auto& [width, height] : {std::pair{160, 90}, std::pair{90, 160}}) {
    const Camera camera = frame_box(low, high, width, height);
    EXPECT_NO_THROW(check_camera(camera));
    EXPECT_TRUE(camera.at.isApprox(Vec3(1, -0.5, 2.5)));
    EXPECT_LT(camera.from.y(), camera.at.y());  // seen from the front
    EXPECT_GT(camera.from.z(), camera.at.z());  // from above
    const Projection projection(camera, width, height);
    double min_x = width, max_x = 0, min_y = height, max_y = 0;
    for (int k = 0; k < 8; ++k) {
      const Vec3 corner((k & 1) ? high.x() : low.x(), (k & 2) ? high.y() : low.y(), (k & 4) ? high.z() : low.z());
      const auto pixel = projection.project(corner);
      ASSERT_TRUE(pixel);
      min_x = std::min(min_x, pixel->x), max_x = std::max(max_x, pixel->x);
      min_y = std::min(min_y, pixel->y), max_y = std::max(max_y, pixel->y);
    }
    EXPECT_GT(min_x, 0.0);
    EXPECT_LT(max_x, width);
    EXPECT_GT(min_y, 0.0);
    EXPECT_LT(max_y, height);
    EXPECT_GT(std::max((max_x - min_x) / width, (max_y - min_y) / height), 0.5);
  }
}

}  // namespace
}  // namespace probedeform::render
