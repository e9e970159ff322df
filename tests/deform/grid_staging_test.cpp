// Arrays staged in a grid order's partition (deform/grid_staging.hpp): the point at
// position p of the order is at partition_position[p] of the staged copy, for one double a
// point and for three; copying back gives the arrays bit for bit; staging by ranges is
// staging the whole; and the key pass of a standing order stages the positions alike.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "deform/grid_order.hpp"
#include "deform/grid_staging.hpp"
#include "support/random_rig.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;

// 200 probes in [-3, 3]³, and n points in [-4.5, 4.5]³ (some outside the grid).
struct Scene {
  ProbeGrid grid;
  std::vector<double> rest;
};

Scene random_scene(RandomGeometry& random, std::size_t n) {
  std::vector<WeightProbe> probes;
  for (int i = 0; i < 200; ++i) probes.push_back({random.vector(3.0), random.uniform(0.5, 1.0), 1.0});
  std::vector<double> rest(3 * n);
  for (double& x : rest) x = random.uniform(-4.5, 4.5);
  return {ProbeGrid(probes, 1.0), rest};
}

bool same_bytes(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// 150,000 points: several of the sort's chunks and many buckets.
TEST(GridStaging, StagedInThePartitionAndBackBitForBit) {
  RandomGeometry random(81);
  const Scene scene = random_scene(random, 150'000);
  const std::size_t n = scene.rest.size() / 3;
  PointGridOrder order;
  point_grid_order(scene.grid, scene.rest, true, order);
  std::vector<double> mask(n);
  for (double& m : mask) m = random.uniform(-1.0, 2.0);

  std::vector<double> staged(3 * n), staged_mask(n);
  stage_points(order, scene.rest, 3, staged);
  stage_points(order, mask, 1, staged_mask);
  for (std::size_t p = 0; p < n; ++p) {
    const std::size_t i = order.order[p], q = order.partition_position[p];
    ASSERT_EQ(std::memcmp(&staged[3 * q], &scene.rest[3 * i], 3 * sizeof(double)), 0) << "position " << p;
    ASSERT_EQ(std::memcmp(&staged_mask[q], &mask[i], sizeof(double)), 0) << "position " << p;
  }

  std::vector<double> back(3 * n, -7.0), back_mask(n, -7.0);
  unstage_points(order, staged, 3, back);
  unstage_points(order, staged_mask, 1, back_mask);
  EXPECT_TRUE(same_bytes(back, scene.rest));
  EXPECT_TRUE(same_bytes(back_mask, mask));

  std::vector<double> by_ranges(3 * n);
  for (std::size_t begin = 0; begin < n; begin += 40'000) {
    stage_point_range(order, scene.rest, 3, by_ranges, begin, std::min(n, begin + 40'000));
  }
  EXPECT_TRUE(same_bytes(by_ranges, staged));

  HugePageVector<double> sized;  // the overload that sizes its buffer
  const std::span<double> copy = stage_points(order, scene.rest, 3, sized);
  EXPECT_EQ(copy.data(), sized.data());
  EXPECT_TRUE(same_bytes(std::vector<double>(sized.begin(), sized.end()), staged));
}

// Given a staged array, point_grid_order stages the positions: after the sort where it
// sorts, on its key pass where the order stands (until a changed key is found).
TEST(GridStaging, TheOrderStagesThePositionsWhetherItSortsOrStandsOrAKeyChanges) {
  RandomGeometry random(82);
  const Scene scene = random_scene(random, 30'000);
  PointGridOrder order;
  std::vector<double> staged(scene.rest.size(), -7.0);
  EXPECT_TRUE(point_grid_order(scene.grid, scene.rest, true, order, staged));  // sorted
  std::vector<double> expected(scene.rest.size());
  stage_points(order, scene.rest, 3, expected);
  EXPECT_TRUE(same_bytes(staged, expected));
  std::fill(staged.begin(), staged.end(), -7.0);
  EXPECT_FALSE(point_grid_order(scene.grid, scene.rest, true, order, staged));  // stands
  EXPECT_TRUE(same_bytes(staged, expected));

  // A key changed at the start, or only near the end (where the key pass may have staged
  // many ranges by the old partition before it finds the change): sorted again, and the
  // staged array is the new order's.
  for (const std::size_t moved : {std::size_t{0}, scene.rest.size() / 3 - 5}) {
    std::vector<double> rest = scene.rest;
    std::swap_ranges(rest.begin() + 3 * moved, rest.begin() + 3 * moved + 3, rest.begin() + 3 * (moved / 2 + 7));
    std::fill(staged.begin(), staged.end(), -7.0);
    EXPECT_TRUE(point_grid_order(scene.grid, rest, true, order, staged)) << "point " << moved;
    stage_points(order, rest, 3, expected);
    EXPECT_TRUE(same_bytes(staged, expected)) << "point " << moved;
  }
}

}  // namespace
}  // namespace probedeform
