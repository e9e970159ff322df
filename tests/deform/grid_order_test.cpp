// The points' grid order (deform/grid_order.hpp) against its definition computed point by
// point through ProbeGrid::cell_of, and its buffers reused: an order filled again into used
// vectors is the order a fresh call gives, and it is sorted again exactly where some
// point's key changed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <tuple>
#include <vector>

#include "deform/grid_order.hpp"
#include "support/random_rig.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;

// 200 probes in [-3, 3]³ of radius 0.5 to 1.
ProbeGrid random_grid(RandomGeometry& random) {
  std::vector<WeightProbe> probes;
  for (int i = 0; i < 200; ++i) probes.push_back({random.vector(3.0), random.uniform(0.5, 1.0), 1.0});
  return ProbeGrid(probes, 1.0);
}

// n points in [-extent, extent]³ (some outside the grid's box for extent > 4), and a NaN.
std::vector<double> random_points(RandomGeometry& random, std::size_t n, double extent) {
  std::vector<double> rest(3 * n);
  for (double& x : rest) x = random.uniform(-extent, extent);
  rest[4] = std::numeric_limits<double>::quiet_NaN();
  return rest;
}

// The definition: by cell (outside last), then by octant of the cell (bit a set where the
// point lies in the upper half along axis a), then by index.
std::vector<std::uint32_t> expected_order(const ProbeGrid& grid, const std::vector<double>& rest) {
  const std::size_t n = rest.size() / 3;
  std::vector<std::tuple<std::int64_t, int, std::uint32_t>> keyed;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]);
    const std::int64_t cell = grid.cell_of(x);
    int octant = 0;
    if (cell >= 0) {
      for (int a = 0; a < 3; ++a) {
        const double t = (x(a) - grid.origin()(a)) * grid.inverse_cell_size();
        octant |= (t - std::floor(t) >= 0.5 ? 1 : 0) << a;
      }
    }
    const std::int64_t sort_cell = cell < 0 ? std::numeric_limits<std::int64_t>::max() : cell;
    keyed.emplace_back(sort_cell, octant, static_cast<std::uint32_t>(i));
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::uint32_t> order;
  for (const auto& k : keyed) order.push_back(std::get<2>(k));
  return order;
}

std::vector<std::uint32_t> as_vector(const HugePageVector<std::uint32_t>& v) { return {v.begin(), v.end()}; }

TEST(PointGridOrder, SortsByCellThenOctantThenIndex) {
  RandomGeometry random(71);
  const ProbeGrid grid = random_grid(random);
  const std::vector<double> rest = random_points(random, 5000, 5.0);
  const PointGridOrder order = point_grid_order(grid, rest, true);
  EXPECT_EQ(as_vector(order.order), expected_order(grid, rest));
  ASSERT_EQ(order.cell.size(), order.order.size());
  for (std::size_t p = 0; p < order.order.size(); ++p) {
    const std::uint32_t i = order.order[p];
    EXPECT_EQ(order.cell[p], grid.cell_of(Vec3(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]))) << "position " << p;
  }
  EXPECT_TRUE(point_grid_order(grid, rest).cell.empty());  // no cells unless asked for
}

// The sort's two passes: many chunks of points (65,536 each) and a grid of many cells
// (keys split into high-bit buckets and low bits), a grid of a few cells (one key a
// bucket), and one of the most cells.
TEST(PointGridOrder, SortsManyChunksAndFewCellsAlike) {
  RandomGeometry random(74);
  const ProbeGrid many_cells = random_grid(random);
  const std::vector<double> many_points = random_points(random, 200'000, 4.5);
  EXPECT_EQ(as_vector(point_grid_order(many_cells, many_points).order), expected_order(many_cells, many_points));
  const std::vector<WeightProbe> two = {{Vec3(0, 0, 0), 1.0, 1.0}, {Vec3(1, 0.5, 0), 1.5, 1.0}};
  const ProbeGrid few_cells(two, 1.0);
  ASSERT_LT(few_cells.cell_count(), 100u);
  const std::vector<double> points = random_points(random, 70'000, 3.0);
  EXPECT_EQ(as_vector(point_grid_order(few_cells, points).order), expected_order(few_cells, points));
  // Keys of more than 22 bits: more buckets, each of at most 4096 keys.
  std::vector<WeightProbe> small;
  for (int i = 0; i < 40'000; ++i) small.push_back({random.vector(50.0), random.uniform(0.3, 0.6), 1.0});
  const ProbeGrid most_cells(small, 1.0);
  ASSERT_GT(most_cells.cell_count() * 8, std::size_t{1} << 22);
  const std::vector<double> spread = random_points(random, 100'000, 52.0);
  EXPECT_EQ(as_vector(point_grid_order(most_cells, spread).order), expected_order(most_cells, spread));
}

// Filled again into vectors used for more points (with cells), then for as many: the same
// order as a fresh call, in the same memory once the vectors are large enough.
TEST(PointGridOrder, RefilledBuffersGiveTheFreshOrderWithoutReallocating) {
  RandomGeometry random(72);
  const ProbeGrid grid = random_grid(random);
  const std::vector<double> large = random_points(random, 8000, 4.5);
  const std::vector<double> small = random_points(random, 3000, 4.5);
  PointGridOrder reused;
  point_grid_order(grid, large, true, reused);
  point_grid_order(grid, small, false, reused);
  EXPECT_EQ(as_vector(reused.order), as_vector(point_grid_order(grid, small).order));
  EXPECT_TRUE(reused.cell.empty());
  const std::uint32_t* memory = reused.order.data();
  point_grid_order(grid, small, true, reused);
  EXPECT_EQ(reused.order.data(), memory);
  const PointGridOrder fresh = point_grid_order(grid, small, true);
  EXPECT_EQ(as_vector(reused.order), as_vector(fresh.order));
  EXPECT_TRUE(std::equal(reused.cell.begin(), reused.cell.end(), fresh.cell.begin(), fresh.cell.end()));
}

// The order is a function of the keys: where none changed it stands, unsorted, and equals
// the fresh order of the points now given (here: every point moved to the centre of its
// octant); where one did, or the grid or the count changed, it is sorted again.
TEST(PointGridOrder, StandsWhereNoKeyChangedAndIsSortedAgainWhereOneDid) {
  RandomGeometry random(75);
  const ProbeGrid grid = random_grid(random);
  std::vector<double> rest = random_points(random, 20'000, 4.5);
  PointGridOrder order;
  EXPECT_TRUE(point_grid_order(grid, rest, true, order));
  EXPECT_FALSE(point_grid_order(grid, rest, true, order));  // the same points
  EXPECT_EQ(as_vector(order.order), expected_order(grid, rest));

  std::vector<double> centred = rest;
  for (std::size_t i = 0; i < rest.size() / 3; ++i) {
    const Vec3 x(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]);
    if (grid.cell_of(x) < 0) continue;
    for (int a = 0; a < 3; ++a) {
      const double half = std::floor(2.0 * (x(a) - grid.origin()(a)) * grid.inverse_cell_size());
      centred[3 * i + a] = grid.origin()(a) + (half + 0.5) * 0.5 * grid.cell_size();
    }
  }
  ASSERT_NE(centred, rest);
  EXPECT_FALSE(point_grid_order(grid, centred, true, order));
  EXPECT_EQ(as_vector(order.order), expected_order(grid, centred));
  const PointGridOrder fresh = point_grid_order(grid, centred, true);
  EXPECT_TRUE(std::equal(order.cell.begin(), order.cell.end(), fresh.cell.begin(), fresh.cell.end()));

  EXPECT_FALSE(point_grid_order(grid, centred, false, order));  // no cells asked for: none
  EXPECT_TRUE(order.cell.empty());
  EXPECT_TRUE(point_grid_order(grid, centred, true, order));  // cells again: sorted for them
  EXPECT_TRUE(std::equal(order.cell.begin(), order.cell.end(), fresh.cell.begin(), fresh.cell.end()));

  std::swap(centred[0], centred[3]);  // two points' x: at least one key changes
  EXPECT_TRUE(point_grid_order(grid, centred, true, order));
  EXPECT_EQ(as_vector(order.order), expected_order(grid, centred));
  const std::vector<double> fewer(centred.begin(), centred.end() - 3);
  EXPECT_TRUE(point_grid_order(grid, fewer, true, order));
  EXPECT_EQ(as_vector(order.order), expected_order(grid, fewer));
}

// Keys equal under two grids of different cell counts: a grid grown by one layer of cells
// along z gives a point of that layer the key the smaller grid gives every point outside
// it. The order is sorted again, and the point's cell is the larger grid's.
TEST(PointGridOrder, IsSortedAgainForAGridOfOtherCells) {
  std::vector<WeightProbe> probes = {{Vec3(0, 0, 0), 1.0, 1.0}, {Vec3(0, 0, 2), 1.0, 1.0}};
  const ProbeGrid small(probes, 1.0);
  probes.push_back({Vec3(0, 0, 4), 1.0, 1.0});
  const ProbeGrid grown(probes, 1.0);
  ASSERT_LT((grown.origin() - small.origin()).norm(), 1e-6);  // the pad grows with the box
  ASSERT_DOUBLE_EQ(grown.cell_size(), small.cell_size());
  ASSERT_EQ(grown.dims()[0], small.dims()[0]);
  ASSERT_EQ(grown.dims()[1], small.dims()[1]);
  ASSERT_GT(grown.dims()[2], small.dims()[2]);
  const double h = 0.25 * small.cell_size();
  const Vec3 layer = small.origin() + Vec3(h, h, small.dims()[2] * small.cell_size() + h);
  const Vec3 inside = small.origin() + Vec3(h, h, h);
  ASSERT_EQ(small.cell_of(layer), -1);
  ASSERT_EQ(grown.cell_of(layer), static_cast<std::int64_t>(small.cell_count()));  // octant 0 in both
  ASSERT_EQ(grown.cell_of(inside), 0);
  ASSERT_EQ(small.cell_of(inside), 0);
  const std::vector<double> rest = {layer.x(), layer.y(), layer.z(), inside.x(), inside.y(), inside.z()};
  PointGridOrder order;
  point_grid_order(small, rest, true, order);
  EXPECT_EQ(order.cell[1], -1);
  EXPECT_TRUE(point_grid_order(grown, rest, true, order));
  EXPECT_EQ(order.cell[1], static_cast<std::int64_t>(small.cell_count()));
}

}  // namespace
}  // namespace probedeform
