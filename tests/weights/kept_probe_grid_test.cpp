// KeptProbeGrid (weights/kept_probe_grid.hpp): the same grid object while the spheres, the
// reach factor and the cell size stay the same, bit for bit (a probe's strength is not the
// grid's business); a new grid, equal to a fresh ProbeGrid, as soon as any of them moves.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "support/random_rig.hpp"
#include "util/error.hpp"
#include "weights/kept_probe_grid.hpp"

namespace probedeform {
namespace {

std::vector<WeightProbe> random_spheres(testing::RandomGeometry& random, int count) {
  std::vector<WeightProbe> probes;
  for (int i = 0; i < count; ++i) probes.push_back({random.vector(3.0), random.uniform(0.5, 1.0), 1.0});
  return probes;
}

TEST(KeptProbeGrid, KeepsTheGridWhileTheSpheresStayAndBuildsAnotherWhenOneMoves) {
  testing::RandomGeometry random(91);
  std::vector<WeightProbe> probes = random_spheres(random, 300);
  KeptProbeGrid kept;
  const auto first = kept.grid(probes, 1.0);
  EXPECT_TRUE(*first == ProbeGrid(probes, 1.0));
  for (WeightProbe& p : probes) p.strength = 2.0;
  EXPECT_EQ(kept.grid(probes, 1.0), first);  // strengths are not the grid's

  const auto expect_new = [&](const std::vector<WeightProbe>& changed, double factor, double cell, const char* what) {
    const auto before = kept.grid(probes, 1.0);
    const auto grid = kept.grid(changed, factor, cell);
    EXPECT_NE(grid, before) << what;
    EXPECT_TRUE(*grid == ProbeGrid(changed, factor, cell)) << what;
    EXPECT_EQ(kept.grid(changed, factor, cell), grid) << what;  // and kept in its turn
  };
  std::vector<WeightProbe> moved = probes;
  moved[17].centre.x() = std::nextafter(moved[17].centre.x(), 10.0);
  expect_new(moved, 1.0, kCellPerReach, "a centre one ulp on");
  std::vector<WeightProbe> grown = probes;
  grown[200].radius *= 1.5;
  expect_new(grown, 1.0, kCellPerReach, "a radius");
  expect_new(probes, 1.2, kCellPerReach, "the reach factor");
  expect_new(probes, 1.0, kShaderCellPerReach, "the cell size");
  const std::vector<WeightProbe> fewer(probes.begin(), probes.end() - 1);
  expect_new(fewer, 1.0, kCellPerReach, "one probe fewer");
}

// A grid that cannot be built throws, and the kept one stays.
TEST(KeptProbeGrid, AFailedBuildKeepsTheLastGrid) {
  testing::RandomGeometry random(92);
  const std::vector<WeightProbe> probes = random_spheres(random, 50);
  KeptProbeGrid kept;
  const auto grid = kept.grid(probes, 1.0);
  std::vector<WeightProbe> broken = probes;
  broken[3].radius = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(kept.grid(broken, 1.0), InputError);
  EXPECT_EQ(kept.grid(probes, 1.0), grid);
  KeptProbeGrid copy = kept;  // a copy starts empty
  EXPECT_NE(copy.grid(probes, 1.0), grid);
}

}  // namespace
}  // namespace probedeform
