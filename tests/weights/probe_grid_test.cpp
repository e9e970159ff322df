// The probe grid (src/weights/probe_grid.cpp): conservative candidate lists, ascending,
// against brute force on seeded random rigs; and how far each weight ramp reaches.
#include "weights/probe_grid.hpp"
#include "util/seeded_random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "util/error.hpp"

namespace probedeform {
namespace {

WeightSettings curve_ramp(std::vector<std::pair<double, double>> curve) {
  WeightSettings s;
  s.falloff = Falloff::Curve;
  s.curve = std::move(curve);
  return s;
}

WeightSettings cutoff_ramp() {
  WeightSettings s;
  s.falloff = Falloff::Cutoff;
  return s;
}

// cutoff: w = s ((r - d) / r)^p for d < r, else 0, whatever the power: reach 1.
TEST(ReachFactor, CutoffReachesItsRadius) {
  EXPECT_EQ(reach_factor(cutoff_ramp()), 1.0);
  WeightSettings s = cutoff_ramp();
  s.power = 0.5;
  s.normalisation = Normalisation::Cap;
  EXPECT_EQ(reach_factor(s), 1.0);
}

// f = 0 from u = 0.5 on (linear between the two zeros, clamped to 0 after): reach 0.5.
TEST(ReachFactor, CurveReachesItsFirstTrailingZero) {
  EXPECT_EQ(reach_factor(curve_ramp({{0.0, 1.0}, {0.5, 0.0}, {1.0, 0.0}})), 0.5);
  // The default curve, (0,1) to (1,0): the cutoff's reach.
  EXPECT_EQ(reach_factor(curve_ramp({{0.0, 1.0}, {1.0, 0.0}})), 1.0);
  // A zero in the middle is not the end of the reach: f rises again after it.
  EXPECT_EQ(reach_factor(curve_ramp({{0.0, 1.0}, {0.5, 0.0}, {1.0, 0.5}, {2.0, 0.0}})), 2.0);
  // f = 0 everywhere: nothing is reached.
  EXPECT_EQ(reach_factor(curve_ramp({{0.5, 0.0}, {1.0, 0.0}})), 0.0);
}

// f is clamped to its last value, 0.2, beyond the last point: every probe reaches every point.
TEST(ReachFactor, CurveEndingAboveZeroIsUnbounded) {
  EXPECT_EQ(reach_factor(curve_ramp({{0.0, 1.0}, {1.0, 0.2}})), std::nullopt);
}

// softmax: exp(0) = 1 > 0, so a probe far away still has weight.
TEST(ReachFactor, SoftmaxIsUnbounded) {
  WeightSettings s = cutoff_ramp();
  s.normalisation = Normalisation::Softmax;
  EXPECT_EQ(reach_factor(s), std::nullopt);
}

// inverse: s r / d^p > 0 at every distance; harmonic: a solve over the whole mesh.
TEST(ReachFactor, InverseAndHarmonicAreUnbounded) {
  EXPECT_EQ(reach_factor(WeightSettings{}), std::nullopt);
  WeightSettings harmonic;
  harmonic.falloff = Falloff::Harmonic;
  EXPECT_EQ(reach_factor(harmonic), std::nullopt);
}

// Separate ramps: the grid must hold the farthest-reaching one; any unbounded one wins.
TEST(ReachFactor, ConfigTakesTheLargestComponent) {
  WeightConfig config;
  config.rotation = cutoff_ramp();
  config.stretch = curve_ramp({{0.0, 1.0}, {2.5, 0.0}});
  config.translation = curve_ramp({{0.0, 1.0}, {0.5, 0.0}, {1.0, 0.0}});
  EXPECT_EQ(reach_factor(config), 2.5);
  config.translation = WeightSettings{};  // inverse
  EXPECT_EQ(reach_factor(config), std::nullopt);
  WeightConfig equal;
  equal.rotation = equal.stretch = equal.translation = cutoff_ramp();
  EXPECT_EQ(reach_factor(equal), 1.0);
}

std::vector<WeightProbe> random_probes(SeededRandom& engine, std::size_t n, double spread, double r_lo, double r_hi) {
  std::uniform_real_distribution<double> position(-spread, spread), radius(r_lo, r_hi);
  std::vector<WeightProbe> probes(n);
  for (WeightProbe& p : probes) {
    p.centre = Vec3(position(engine), position(engine), position(engine));
    p.radius = radius(engine);
  }
  return probes;
}

// candidates(x) holds every probe that reaches x, ascending, without repeats.
void expect_conservative(const ProbeGrid& grid, std::span<const WeightProbe> probes, double factor, const Vec3& x) {
  const auto candidates = grid.candidates(x);
  ASSERT_TRUE(std::is_sorted(candidates.begin(), candidates.end()));
  ASSERT_TRUE(std::adjacent_find(candidates.begin(), candidates.end()) == candidates.end());
  ASSERT_LE(candidates.size(), grid.max_cell_probes());
  for (std::size_t i = 0; i < probes.size(); ++i) {
    if ((x - probes[i].centre).norm() < factor * probes[i].radius) {
      ASSERT_TRUE(std::binary_search(candidates.begin(), candidates.end(), i))
          << "probe " << i << " reaches x = " << x.transpose() << " but is not a candidate";
    }
  }
}

TEST(ProbeGrid, CandidatesHoldEveryProbeInReach) {
  SeededRandom engine(7);
  for (const double cell_per_reach : {kCellPerReach, kShaderCellPerReach}) {
    for (const double factor : {1.0, 0.5, 2.5}) {
      for (const std::size_t n : {1u, 5u, 60u, 700u}) {
        const auto probes = random_probes(engine, n, 4.0, 0.2, 1.5);
        const ProbeGrid grid(probes, factor, cell_per_reach);
        std::uniform_real_distribution<double> position(-6.0, 6.0);
        for (int k = 0; k < 400; ++k) {
          expect_conservative(grid, probes, factor, Vec3(position(engine), position(engine), position(engine)));
        }
      }
    }
  }
}

// Points just inside a sphere's reach (1 - 1e-12 of it), in random directions: the cases a
// grid that rounds a cell boundary the wrong way would miss.
TEST(ProbeGrid, CandidatesHoldPointsAtTheEdgeOfReach) {
  SeededRandom engine(11);
  const auto probes = random_probes(engine, 300, 3.0, 0.1, 1.0);
  const double factor = 1.0;
  for (const double cell_per_reach : {kCellPerReach, kShaderCellPerReach}) {
    const ProbeGrid grid(probes, factor, cell_per_reach);
    std::normal_distribution<double> normal;
    for (std::size_t i = 0; i < probes.size(); ++i) {
      for (int k = 0; k < 20; ++k) {
        const Vec3 direction = Vec3(normal(engine), normal(engine), normal(engine)).normalized();
        const Vec3 x = probes[i].centre + direction * (factor * probes[i].radius * (1.0 - 1e-12));
        const auto candidates = grid.candidates(x);
        ASSERT_TRUE(std::binary_search(candidates.begin(), candidates.end(), i)) << i;
      }
      // Along an axis, where the sphere's box touches the fewest cells.
      for (int a = 0; a < 3; ++a) {
        for (const double sign : {-1.0, 1.0}) {
          Vec3 x = probes[i].centre;
          x(a) += sign * std::nextafter(probes[i].radius, 0.0);
          expect_conservative(grid, probes, factor, x);
        }
      }
    }
  }
}

// A point lies in floor((x - origin) / cell_size) per axis and its list is that cell's.
TEST(ProbeGrid, FlatFormMatchesCandidates) {
  SeededRandom engine(3);
  const auto probes = random_probes(engine, 200, 5.0, 0.3, 1.0);
  const ProbeGrid grid(probes, 1.0);
  const auto dims = grid.dims();
  ASSERT_EQ(grid.cell_start().size(), std::size_t{dims[0]} * dims[1] * dims[2] + 1);
  EXPECT_EQ(grid.cell_start().back(), grid.indices().size());
  std::size_t longest = 0;
  for (std::size_t c = 0; c + 1 < grid.cell_start().size(); ++c) {
    longest = std::max<std::size_t>(longest, grid.cell_start()[c + 1] - grid.cell_start()[c]);
  }
  EXPECT_EQ(grid.max_cell_probes(), longest);
  std::uniform_real_distribution<double> position(-5.0, 5.0);
  for (int k = 0; k < 200; ++k) {
    const Vec3 x(position(engine), position(engine), position(engine));
    const Vec3 t = (x - grid.origin()) * grid.inverse_cell_size();
    const auto cell =
        static_cast<std::size_t>(std::floor(t.x())) +
        dims[0] * (static_cast<std::size_t>(std::floor(t.y())) + dims[1] * static_cast<std::size_t>(std::floor(t.z())));
    const auto expected =
        grid.indices().subspan(grid.cell_start()[cell], grid.cell_start()[cell + 1] - grid.cell_start()[cell]);
    const auto actual = grid.candidates(x);
    EXPECT_TRUE(std::equal(actual.begin(), actual.end(), expected.begin(), expected.end()));
  }
}

// Beyond the grid's box (origin to origin + dims · cell_size, which holds every sphere),
// and at NaN: no cell, no candidates. Inside, a point in reach of one probe lists it.
TEST(ProbeGrid, EmptyOutsideTheBox) {
  const std::vector<WeightProbe> probes = {{Vec3(0, 0, 0), 1.0, 1.0}, {Vec3(3, 0, 0), 0.5, 1.0}};
  const ProbeGrid grid(probes, 1.0);
  const Vec3 far_corner = grid.origin() + grid.cell_size() * Vec3(grid.dims()[0], grid.dims()[1], grid.dims()[2]);
  EXPECT_LE(grid.origin().x(), -1.0);
  EXPECT_GE(far_corner.x(), 3.5);
  EXPECT_TRUE(grid.candidates(grid.origin() - Vec3(1e-9, 0, 0)).empty());
  EXPECT_TRUE(grid.candidates(Vec3(0, grid.origin().y() - 1e-9, 0)).empty());
  EXPECT_TRUE(grid.candidates(far_corner + Vec3::Constant(1e-6)).empty());
  EXPECT_TRUE(grid.candidates(Vec3(0, 0, far_corner.z() + 1.0)).empty());
  EXPECT_TRUE(grid.candidates(Vec3(0, std::nan(""), 0)).empty());
  const auto at_first = grid.candidates(Vec3(0, 0, 0));
  EXPECT_TRUE(std::binary_search(at_first.begin(), at_first.end(), 0u));
  const auto at_second = grid.candidates(Vec3(3, 0, 0));
  EXPECT_TRUE(std::binary_search(at_second.begin(), at_second.end(), 1u));
}

TEST(ProbeGrid, NoProbesHasNoCells) {
  const ProbeGrid grid({}, 1.0);
  EXPECT_TRUE(grid.candidates(Vec3(0, 0, 0)).empty());
  EXPECT_EQ(grid.cell_start().size(), 1u);
  EXPECT_EQ(grid.max_cell_probes(), 0u);
}

// A zero radius (or a zero reach factor) reaches no point (d < 0 never holds); the grid
// still builds and lists the probe only around its centre.
TEST(ProbeGrid, ZeroRadiusAndZeroFactor) {
  const std::vector<WeightProbe> probes = {{Vec3(1, 2, 3), 0.0, 1.0}, {Vec3(1, 2, 3), 0.0, 1.0}};
  const ProbeGrid grid(probes, 1.0);
  EXPECT_GT(grid.cell_size(), 0.0);
  EXPECT_TRUE(grid.candidates(Vec3(5, 2, 3)).empty());
  SeededRandom engine(5);
  const auto more = random_probes(engine, 50, 2.0, 0.5, 1.0);
  const ProbeGrid zero(more, 0.0);
  EXPECT_GT(zero.cell_size(), 0.0);
  EXPECT_TRUE(zero.candidates(Vec3(10, 10, 10)).empty());
}

TEST(ProbeGrid, RefusesNonFiniteProbes) {
  std::vector<WeightProbe> probes = {{Vec3(0, 0, 0), 1.0, 1.0}, {Vec3(0, std::nan(""), 0), 1.0, 1.0}};
  EXPECT_THROW(ProbeGrid(probes, 1.0), InputError);
  probes[1].centre = Vec3(0, 0, 0);
  probes[1].radius = std::numeric_limits<double>::infinity();
  EXPECT_THROW(ProbeGrid(probes, 1.0), InputError);
  probes[1].radius = -1.0;
  EXPECT_THROW(ProbeGrid(probes, 1.0), InputError);
}

// One probe a million radii away: the cell grows to keep the grid within its cap, the lists
// stay correct (longer), nothing overflows.
TEST(ProbeGrid, HugeSpreadStaysWithinTheCap) {
  SeededRandom engine(9);
  auto probes = random_probes(engine, 100, 2.0, 0.5, 1.0);
  probes.push_back({Vec3(1e6, -1e6, 3e5), 1.0, 1.0});
  probes.push_back({Vec3(-1e300, 0, 0), 1.0, 1.0});
  const ProbeGrid grid(probes, 1.0);
  EXPECT_LE(grid.cell_start().size() - 1, std::max<std::size_t>(4096, 64 * probes.size()));  // the cap
  std::uniform_real_distribution<double> position(-3.0, 3.0);
  for (int k = 0; k < 200; ++k) {
    expect_conservative(grid, probes, 1.0, Vec3(position(engine), position(engine), position(engine)));
  }
  expect_conservative(grid, probes, 1.0, Vec3(1e6, -1e6, 3e5));
  expect_conservative(grid, probes, 1.0, Vec3(-1e300, 0, 0));
}

// 10,000 probes on a jittered lattice, about 8 reaching each point: a point's candidates
// are a few times that, not thousands, and the build is cheap (the deformer builds one per
// frame; a loose bound here, as this machine may be shared).
TEST(ProbeGrid, ManyProbesGiveShortLists) {
  SeededRandom engine(13);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);
  std::vector<WeightProbe> probes;
  const double radius = std::cbrt(8.0 * 3.0 / (4.0 * std::numbers::pi));  // 8 lattice cells per sphere
  for (int z = 0; z < 22; ++z) {
    for (int y = 0; y < 22; ++y) {
      for (int x = 0; x < 22; ++x) {
        probes.push_back({Vec3(x + jitter(engine), y + jitter(engine), z + jitter(engine)), radius, 1.0});
      }
    }
  }
  const auto start = std::chrono::steady_clock::now();
  const ProbeGrid grid(probes, 1.0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 0.25);
  std::uniform_real_distribution<double> position(3.0, 18.0);
  std::size_t total = 0;
  const int points = 500;
  for (int k = 0; k < points; ++k) {
    const Vec3 x(position(engine), position(engine), position(engine));
    total += grid.candidates(x).size();
    if (k < 50) expect_conservative(grid, probes, 1.0, x);
  }
  EXPECT_LT(total / points, 80u);

  // The shader's finer cells (a quarter of the reach radius) list fewer candidates a point:
  // about 13 against 39 here; well under the default's.
  const ProbeGrid fine(probes, 1.0, kShaderCellPerReach);
  std::size_t fine_total = 0;
  for (int k = 0; k < points; ++k) {
    const Vec3 x(position(engine), position(engine), position(engine));
    fine_total += fine.candidates(x).size();
    if (k < 50) expect_conservative(fine, probes, 1.0, x);
  }
  EXPECT_LT(fine_total * 3, total * 2);
}

// The shader's cell: the finest up to 16,384 probes, coarser with the cube root of the
// count beyond, twice the finest from 131,072 probes.
TEST(ProbeGrid, ShaderCellsCoarsenOnlyForHugeRigs) {
  EXPECT_EQ(shader_cell_per_reach(0), kShaderCellPerReach);
  EXPECT_EQ(shader_cell_per_reach(10'648), kShaderCellPerReach);
  EXPECT_EQ(shader_cell_per_reach(16'384), kShaderCellPerReach);
  EXPECT_NEAR(shader_cell_per_reach(55'296), 1.5 * kShaderCellPerReach, 1e-12);  // 16,384 · 1.5³
  EXPECT_NEAR(shader_cell_per_reach(131'072), 2.0 * kShaderCellPerReach, 1e-12);
  EXPECT_EQ(shader_cell_per_reach(10'000'000), 2.0 * kShaderCellPerReach);
}

// Grids are equal where their cells and lists are: built from the same spheres, whatever the
// strengths; not where a sphere moved, grew, or the reach factor changed.
TEST(ProbeGrid, EqualWhereTheSpheresAreTheSame) {
  SeededRandom engine(31);
  std::uniform_real_distribution<double> coordinate(-4.0, 4.0), radius(0.5, 1.5);
  std::vector<WeightProbe> probes(200);
  for (WeightProbe& p : probes)
    p = {Vec3(coordinate(engine), coordinate(engine), coordinate(engine)), radius(engine), 1.0};
  const ProbeGrid grid(probes, 1.0);
  std::vector<WeightProbe> stronger = probes;
  for (WeightProbe& p : stronger) p.strength = 2.5;
  EXPECT_TRUE(grid == ProbeGrid(stronger, 1.0));
  std::vector<WeightProbe> moved = probes;
  moved[17].centre.x() += 2.0;  // two cells on: other lists
  EXPECT_FALSE(grid == ProbeGrid(moved, 1.0));
  std::vector<WeightProbe> grown = probes;
  grown[5].radius *= 1.5;
  EXPECT_FALSE(grid == ProbeGrid(grown, 1.0));
  EXPECT_FALSE(grid == ProbeGrid(probes, 1.2));
}

}  // namespace
}  // namespace probedeform
