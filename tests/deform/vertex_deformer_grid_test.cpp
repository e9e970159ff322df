// The deformer's probe grid (detail::ProbeSearch; weights/probe_grid.hpp) against brute
// force: where the weights reach a bounded distance, visiting only the probes near a point
// must give what visiting every probe gives, because the weights left out are exactly 0 and
// the order of the sums is kept. kTolerance is the contract (in practice the two agree to
// the last bit). Brute force is the generic path over every probe (the reference) and, for
// the lie blend, the lie kernel over every probe.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "deform/vertex_deformer.hpp"
#include "support/point_difference.hpp"
#include "support/random_rig.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform {
namespace {

using detail::ProbeSearch;
using testing::at;
using testing::RandomGeometry;
using testing::relative_difference;

// Relative to max(1, |expected|), as in lie_kernel_test.cpp.
constexpr double kTolerance = 1e-12;

// `probes` probes with centres in [-spread, spread]³ and radii in [r_lo, r_hi].
DeformFrame random_frame(RandomGeometry& random, BlendMode mode, int probes, double spread, double r_lo = 0.5,
                         double r_hi = 1.5) {
  DeformFrame frame;
  frame.blend = mode;
  for (int i = 0; i < probes; ++i) {
    const Mat4 rest = random.frame(spread);
    const ProbeParameters p = parametrise(rest, random.pose_of(rest));
    frame.probes.push_back(prepare_blend_probe(mode, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(r_lo, r_hi), random.uniform(0.5, 1.5)});
  }
  return frame;
}

WeightSettings cutoff(double power = 2.0, Normalisation normalisation = Normalisation::Linear) {
  WeightSettings s;
  s.falloff = Falloff::Cutoff;
  s.power = power;
  s.normalisation = normalisation;
  return s;
}

WeightSettings curve(std::vector<std::pair<double, double>> points,
                     Normalisation normalisation = Normalisation::Linear) {
  WeightSettings s;
  s.falloff = Falloff::Curve;
  s.curve = std::move(points);
  s.normalisation = normalisation;
  return s;
}

void set_ramp(DeformFrame& frame, const WeightSettings& ramp) {
  frame.weights.rotation = frame.weights.stretch = frame.weights.translation = ramp;
}

struct Deformed {
  std::vector<double> positions, vectors, normals;
};

// Points `rest` with a random mask (outside [0, 1] too: clamped), one vector and one normal
// attribute, deformed with `search`; or by the generic reference when `reference`.
Deformed deform(const DeformFrame& frame, const std::vector<double>& rest, const std::vector<double>& mask,
                ProbeSearch search, bool reference = false) {
  const std::size_t n = rest.size() / 3;
  RandomGeometry random(99);  // the same attributes for every call
  Deformed d{std::vector<double>(3 * n), std::vector<double>(3 * n), std::vector<double>(3 * n)};
  for (double& v : d.vectors) v = random.uniform(-1.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 normal = random.unit_vector();
    for (int k = 0; k < 3; ++k) d.normals[3 * i + k] = normal[k];
  }
  const PointBuffers buffers{rest, d.positions, mask, {d.vectors}, {d.normals}};
  if (reference) {
    detail::deform_points_generic(frame, buffers);
  } else {
    detail::deform_points(frame, buffers, search);
  }
  return d;
}

void expect_same(const Deformed& actual, const Deformed& expected, const std::string& what) {
  int failures = 0;
  for (std::size_t i = 0; i < actual.positions.size() / 3 && failures < 5; ++i) {
    const double error = std::max({relative_difference(at(actual.positions, i), at(expected.positions, i)),
                                   relative_difference(at(actual.vectors, i), at(expected.vectors, i)),
                                   relative_difference(at(actual.normals, i), at(expected.normals, i))});
    if (!(error <= kTolerance)) {
      ++failures;
      ADD_FAILURE() << what << ", point " << i << ": relative difference " << error << "\n  x' "
                    << at(actual.positions, i).transpose() << " vs " << at(expected.positions, i).transpose();
    }
  }
}

// The grid path against brute force (the same blend path over every probe) and against
// the generic reference.
void expect_grid_matches(const DeformFrame& frame, const std::vector<double>& rest, const std::vector<double>& mask,
                         const std::string& what) {
  ASSERT_TRUE(reach_factor(frame.weights).has_value()) << what;
  const Deformed grid = deform(frame, rest, mask, ProbeSearch::Grid);
  expect_same(grid, deform(frame, rest, mask, ProbeSearch::BruteForce), what + ", brute force");
  expect_same(grid, deform(frame, rest, mask, ProbeSearch::BruteForce, true), what + ", generic reference");
}

std::vector<double> random_points(RandomGeometry& random, std::size_t n, double extent) {
  std::vector<double> xyz(3 * n);
  for (double& v : xyz) v = random.uniform(-extent, extent);
  return xyz;
}

std::vector<double> random_mask(RandomGeometry& random, std::size_t n) {
  std::vector<double> mask(n);
  for (double& m : mask) m = random.uniform(-0.3, 1.3);
  return mask;
}

// Every blend mode, with cutoff and curve falloffs under linear, cap and no normalisation;
// a mask and an envelope; points beyond every sphere too (the box of points is larger than
// the probes'). 4100 points span two TBB tasks and end in a partial lie block.
TEST(DeformPointsGrid, MatchesBruteForceForEveryModeAndRamp) {
  RandomGeometry random(41);
  const std::vector<WeightSettings> ramps = {
      cutoff(2.0, Normalisation::Linear),
      cutoff(1.5, Normalisation::Cap),
      cutoff(3.0, Normalisation::None),
      curve({{0.0, 1.0}, {0.3, 0.8}, {0.9, 0.1}, {1.4, 0.0}}, Normalisation::Linear),
      curve({{0.0, 1.0}, {0.5, 0.0}, {1.0, 0.0}}, Normalisation::Cap),
  };
  for (const BlendMode mode : all_blend_modes()) {
    DeformFrame frame = random_frame(random, mode, 120, 4.0);
    frame.weights.envelope = 0.8;
    const std::size_t n = mode == BlendMode::Lie ? 4100 : 700;
    const auto rest = random_points(random, n, 6.0);
    const auto mask = random_mask(random, n);
    for (std::size_t r = 0; r < ramps.size(); ++r) {
      set_ramp(frame, ramps[r]);
      expect_grid_matches(frame, rest, r % 2 == 0 ? mask : std::vector<double>{},
                          std::string(blend_mode_name(mode)) + ", ramp " + std::to_string(r));
    }
  }
}

// Separate ramps per component: the grid holds the farthest reach (here the stretch
// curve's 1.4); with one component unbounded there is no grid at all.
TEST(DeformPointsGrid, SeparateComponentRamps) {
  RandomGeometry random(43);
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Se3, BlendMode::Quat, BlendMode::Linear}) {
    DeformFrame frame = random_frame(random, mode, 150, 4.0);
    frame.weights.rotation = cutoff(2.0);
    frame.weights.stretch = curve({{0.0, 1.0}, {1.4, 0.0}}, Normalisation::Cap);
    frame.weights.translation = curve({{0.0, 1.0}, {0.6, 0.0}, {2.0, 0.0}}, Normalisation::None);
    ASSERT_EQ(reach_factor(frame.weights), 1.4);
    const auto rest = random_points(random, 1500, 5.5);
    const auto mask = random_mask(random, 1500);
    expect_grid_matches(frame, rest, mask, std::string(blend_mode_name(mode)) + ", separate");
    // An inverse translation ramp reaches everywhere: Grid falls back to brute force.
    frame.weights.translation = WeightSettings{};
    EXPECT_EQ(reach_factor(frame.weights), std::nullopt);
    expect_same(deform(frame, rest, mask, ProbeSearch::Grid), deform(frame, rest, mask, ProbeSearch::BruteForce, true),
                std::string(blend_mode_name(mode)) + ", one ramp unbounded");
  }
}

// Beyond every sphere every weight is 0: the identity, x' = x, J = I, as brute force.
TEST(DeformPointsGrid, PointsOutsideEverySphereStayPut) {
  RandomGeometry random(47);
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Quat, BlendMode::Linear}) {
    DeformFrame frame = random_frame(random, mode, 60, 2.0, 0.2, 0.5);
    set_ramp(frame, cutoff());
    std::vector<double> rest = random_points(random, 500, 3.0);
    for (double& v : rest) v += v < 0.0 ? -6.0 : 6.0;  // |coordinates| >= 6: no sphere
    const Deformed d = deform(frame, rest, {}, ProbeSearch::Grid);
    for (std::size_t i = 0; i < 500; ++i) {
      EXPECT_LE((at(d.positions, i) - at(rest, i)).norm(), 1e-14 * at(rest, i).norm());
    }
    expect_grid_matches(frame, rest, {}, std::string(blend_mode_name(mode)) + ", outside");
  }
}

// Cutoff of power 0 weighs a probe 1 up to its radius and 0 beyond: a point just inside a
// sphere that the grid failed to list would move by a whole probe's worth. Points at
// (1 - 1e-12) and (1 + 1e-12) radii from every centre, in random directions.
TEST(DeformPointsGrid, PointsAtTheEdgeOfReach) {
  RandomGeometry random(53);
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Linear}) {
    DeformFrame frame = random_frame(random, mode, 300, 4.0, 0.3, 1.2);
    for (const double power : {0.0, 2.0}) {
      set_ramp(frame, cutoff(power, Normalisation::Cap));
      std::vector<double> rest;
      for (const WeightProbe& p : frame.weight_probes) {
        for (const double scale : {1.0 - 1e-12, 1.0 + 1e-12}) {
          for (int k = 0; k < 3; ++k) {
            const Vec3 x = p.centre + random.unit_vector() * (p.radius * scale);
            rest.insert(rest.end(), {x.x(), x.y(), x.z()});
          }
        }
      }
      expect_grid_matches(frame, rest, {}, std::string(blend_mode_name(mode)) + ", power " + std::to_string(power));
    }
  }
}

// Many probes, each point reached by a few: 2500 probes over [-10, 10]³.
TEST(DeformPointsGrid, ThousandsOfProbes) {
  RandomGeometry random(59);
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Linear}) {
    DeformFrame frame = random_frame(random, mode, 2500, 10.0, 1.0, 2.5);
    set_ramp(frame, curve({{0.0, 1.0}, {0.4, 0.7}, {1.0, 0.0}}));
    const auto rest = random_points(random, 4100, 11.0);
    const auto mask = random_mask(random, 4100);
    expect_grid_matches(frame, rest, mask, std::string(blend_mode_name(mode)) + ", 2500 probes");
  }
}

// With few probes, Automatic keeps brute force; with many, the grid: both the same result.
TEST(DeformPointsGrid, AutomaticMatchesBoth) {
  RandomGeometry random(61);
  for (const int probes : {5, 200}) {
    DeformFrame frame = random_frame(random, BlendMode::Lie, probes, 3.0);
    set_ramp(frame, cutoff());
    const auto rest = random_points(random, 2000, 4.0);
    expect_same(deform(frame, rest, {}, ProbeSearch::Automatic), deform(frame, rest, {}, ProbeSearch::BruteForce, true),
                std::to_string(probes) + " probes");
    std::vector<double> out(rest.size());
    deform_points(frame, {rest, out, {}, {}, {}});  // the public entry point: Automatic
    EXPECT_EQ(out, deform(frame, rest, {}, ProbeSearch::Automatic).positions);
  }
}

// The deformer's own motion: two frames, each with its grid, against brute force.
TEST(AddMotionVelocityGrid, MatchesBruteForce) {
  RandomGeometry random(67);
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Dq}) {
    DeformFrame before = random_frame(random, mode, 200, 4.0);
    DeformFrame after = before;
    RandomGeometry poses(68);
    for (std::size_t i = 0; i < after.probes.size(); ++i) {
      const Mat4 rest = poses.frame(4.0);
      after.probes[i] = prepare_blend_probe(mode, parametrise(rest, poses.pose_of(rest)), "p");
      after.weight_probes[i].centre = after.probes[i].parameters.centre;
    }
    set_ramp(before, cutoff(2.0, Normalisation::Cap));
    set_ramp(after, cutoff(2.0, Normalisation::Cap));
    const std::size_t n = 3000;
    const auto rest = random_points(random, n, 5.0);
    const auto mask = random_mask(random, n);
    std::vector<double> velocity(3 * n, 0.5), expected(3 * n, 0.5), kernel(3 * n, 0.5);
    detail::add_motion_velocity(before, after, 24.0, rest, mask, velocity, ProbeSearch::Grid);
    detail::add_motion_velocity(before, after, 24.0, rest, mask, kernel, ProbeSearch::BruteForce);
    detail::add_motion_velocity_generic(before, after, 24.0, rest, mask, expected);
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_LE(relative_difference(at(velocity, i), at(expected, i)), kTolerance * 24.0)
          << blend_mode_name(mode) << ", point " << i;
      ASSERT_LE(relative_difference(at(velocity, i), at(kernel, i)), kTolerance * 24.0)
          << blend_mode_name(mode) << ", point " << i;
    }
  }
}

}  // namespace
}  // namespace probedeform
