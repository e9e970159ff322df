// The points no backend blends, and the results none may write (src/deform/
// point_isolation.cpp, non_finite_point.cpp), through the double reference
// (deform_isolated, add_motion_velocity_isolated): support/bad_points.hpp's checks by brute
// force and on the reference's own probe grid; the same bytes on one thread and two; the
// classes of points at float's bound; the log's line; the error for a point deformed to a
// non-finite position, and which probe it names.
#include "deform/point_isolation.hpp"

#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "deform/non_finite_point.hpp"
#include "support/bad_points.hpp"

namespace probedeform {
namespace {

using testing::BadCloud;
using testing::RandomGeometry;

constexpr std::size_t kChunk = 4096;  // vertex_deformer.cpp's points a task
const std::vector<std::size_t> kPlaces = {0, kChunk, kChunk + kChunk / 2 + 1, 2 * kChunk - 1, 2 * kChunk};

void isolated(const DeformFrame& frame, const PointBuffers& points) { (void)deform_isolated(frame, points); }

void isolated_velocity(const DeformFrame& before, const DeformFrame& after, double fps, std::span<const double> rest,
                       std::span<const double> mask, std::span<double> velocity) {
  (void)add_motion_velocity_isolated(before, after, fps, rest, mask, velocity);
}

TEST(PointIsolation, EachPointStandsAloneOnTheReference) {
  RandomGeometry random(1);
  const BadCloud cloud = testing::random_bad_cloud(random, 2 * kChunk, -1.5, 4.5);
  testing::expect_each_point_stands_alone(isolated, testing::lie_frame(random, 8), cloud, kPlaces, "brute force");
  testing::expect_each_point_stands_alone(isolated, testing::lattice_frame(random, 4), cloud, kPlaces, "grid");
}

TEST(PointIsolation, EachVelocityStandsAloneOnTheReference) {
  RandomGeometry random(2);
  const DeformFrame probes = testing::lie_frame(random, 8);
  const BadCloud cloud = testing::random_bad_cloud(random, 2 * kChunk, -2.0, 2.0);
  testing::expect_each_velocity_stands_alone(isolated_velocity, probes, testing::moved_frame(probes, random), cloud,
                                             kPlaces, "velocity");
}

// Per point in double, and so the same bytes whatever the threads.
TEST(PointIsolation, SameBytesOnOneThreadAndTwo) {
  RandomGeometry random(3);
  const DeformFrame frame = testing::lattice_frame(random, 4);
  BadCloud cloud = testing::random_bad_cloud(random, 10 * kChunk, -1.0, 4.0);
  cloud.rest[3 * 777] = std::numeric_limits<double>::quiet_NaN();
  std::vector<testing::BadResult> results;
  for (const std::size_t threads : {1, 2}) {
    const tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
    results.push_back(testing::deform_cloud(isolated, frame, cloud));
  }
  EXPECT_EQ(std::memcmp(results[0].positions.data(), results[1].positions.data(),
                        results[0].positions.size() * sizeof(double)),
            0);
  EXPECT_EQ(results[0].vectors, results[1].vectors);
  EXPECT_EQ(results[0].normals, results[1].normals);
}

// 2^60 is the first magnitude float's backends leave to double; NaN and infinities are
// non-finite before they are far; a NaN mask only counts where the coordinates are finite.
TEST(PointIsolation, KindsAtTheBound) {
  const double below = std::nextafter(kFloatCoordinateLimit, 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> rest = {below, -below,    0.0,   kFloatCoordinateLimit,
                                    0.0,   0.0,       0.0,   -kFloatCoordinateLimit,
                                    0.0,   nan,       1e300, 0.0,
                                    0.0,   -INFINITY, 0.0,   1.0,
                                    2.0,   3.0,       nan,   0.0,
                                    0.0};
  const std::vector<double> mask = {0.5, 0.5, 0.5, 0.5, 0.5, nan, nan};
  const std::vector<PointKind> expected = {PointKind::Ordinary,  PointKind::Far,       PointKind::Far,
                                           PointKind::NonFinite, PointKind::NonFinite, PointKind::NanMask,
                                           PointKind::NonFinite};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(point_kind(rest, mask, i), expected[i]) << "point " << i;
    EXPECT_EQ(float_special(&rest[3 * i], &mask[i]), expected[i] != PointKind::Ordinary) << "point " << i;
  }
  EXPECT_EQ(point_kind(rest, {}, 5), PointKind::Ordinary);  // without a mask
}

TEST(PointIsolation, OneLineCountsWhatWasIsolated) {
  EXPECT_EQ(isolated_points_warning("in.ply", {}), "");
  EXPECT_EQ(isolated_points_warning("in.ply", {3, 0, 1}),
            "in.ply: 3 points with non-finite coordinates left unchanged; 1 point with a coordinate beyond 1.2e18, "
            "too large for float, computed in double");
  EXPECT_EQ(isolated_points_warning("in.ply", {0, 1, 0}), "in.ply: 1 point with a NaN mask left unchanged");
}

// The reference counts the points it left unchanged, and takes far ones as any other.
TEST(PointIsolation, TheReferenceCountsWhatItLeft) {
  RandomGeometry random(4);
  BadCloud cloud = testing::random_bad_cloud(random, 50, -2.0, 2.0);
  cloud.rest[3] = std::numeric_limits<double>::quiet_NaN();
  cloud.rest[7] = INFINITY;
  cloud.rest[12] = 1e300;
  cloud.mask[9] = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> deformed(cloud.rest.size());
  const IsolatedPoints counts =
      deform_isolated(testing::lie_frame(random, 8), {cloud.rest, deformed, cloud.mask, {}, {}});
  EXPECT_EQ(counts.non_finite, 2u);
  EXPECT_EQ(counts.nan_mask, 1u);
  EXPECT_EQ(counts.far, 0u);
}

TEST(NonFinitePoint, TheLowestPointAndItsProbeAreNamed) {
  RandomGeometry random(5);
  const DeformFrame frame = testing::overflowing_frame(random, 4);
  BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -2.0, 2.0);
  testing::put_at_the_tip(cloud, 2 * kChunk + 3);
  testing::put_at_the_tip(cloud, kChunk + 1);
  cloud.rest[0] = std::numeric_limits<double>::quiet_NaN();  // read non-finite: not an error
  try {
    (void)testing::deform_cloud(isolated, frame, cloud);
    ADD_FAILURE() << "no error";
  } catch (const NonFinitePointError& error) {
    EXPECT_EQ(std::string(error.what()), "point 4097: deformed to a non-finite position (probe 'tip')");
    EXPECT_EQ(std::string(error.offset_by(10).what()), "point 4107: deformed to a non-finite position (probe 'tip')");
  }
  try {
    (void)testing::velocity_of(isolated_velocity, testing::lie_frame(random, 4), frame, cloud);
    ADD_FAILURE() << "no error";
  } catch (const NonFinitePointError& error) {
    EXPECT_EQ(std::string(error.what()), "point 4097: deformed to a non-finite velocity (probe 'tip')");
  }
}

// Two probes that each overflow: neither alone is the cause, and none is named.
TEST(NonFinitePoint, TwoCausesNameNone) {
  RandomGeometry random(6);
  const DeformFrame frame = testing::overflowing_frame(random, 4, true);
  EXPECT_EQ(culprit_probe(frame, Vec3(10.1, 10.1, 10.1), 1.0, false), std::nullopt);
  EXPECT_EQ(culprit_probe(testing::overflowing_frame(random, 4), Vec3(10.1, 10.1, 10.1), 1.0, false),
            std::optional<std::size_t>(4));
  std::vector<double> rest = {10.1, 10.1, 10.1}, deformed(3);
  try {
    (void)deform_isolated(frame, {rest, deformed, {}, {}, {}});
    ADD_FAILURE() << "no error";
  } catch (const NonFinitePointError& error) {
    EXPECT_EQ(std::string(error.what()), "point 0: deformed to a non-finite position");
  }
}

// Finite in double, beyond float: the probe whose data float cannot hold, where the backend
// blends in float.
TEST(NonFinitePoint, FloatsRangeNamesTheProbeItCannotHold) {
  RandomGeometry random(7);
  DeformFrame frame = testing::lie_frame(random, 3);
  frame.weight_probes[1].strength = 1e39;
  const Vec3 x(0.1, 0.2, 0.3);
  EXPECT_EQ(culprit_probe(frame, x, 1.0, true), std::optional<std::size_t>(1));
  EXPECT_EQ(culprit_probe(frame, x, 1.0, false), std::nullopt);
}

TEST(NonFinitePoint, FirstNonFiniteSkipsWhatWasReadNonFinite) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> rest = {nan, 0, 0, 0, 0, 0, 1, 1, 1, 2e18, 0, 0};
  const std::vector<double> result = {nan, 0, 0, 0, 0, 0, 1, INFINITY, 1, 2e18, 0, 0};
  EXPECT_EQ(first_non_finite(rest, {}, result), std::optional<std::size_t>(2));
  const std::vector<double> far_result = {nan, 0, 0, 0, 0, 0, 1, 1, 1, nan, 0, 0};
  EXPECT_EQ(first_non_finite(rest, {}, far_result), std::optional<std::size_t>(3));
  const std::vector<double> mask = {0, 0, nan, 0};
  EXPECT_EQ(first_non_finite(rest, mask, result), std::nullopt);  // a NaN mask read
}

}  // namespace
}  // namespace probedeform
