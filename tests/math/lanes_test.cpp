// The closed forms instantiated on Lanes (a block of points, as the deformer's lie kernel
// runs them) against the same templates on double (exp_so3, exp_sym, blend()): lane by
// lane, to the last bit, on the inputs that take every branch (math/lanes.hpp).
#include "math/lanes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "math/lie_compose.hpp"
#include "support/random_rig.hpp"

namespace probedeform::detail {
namespace {

using probedeform::testing::RandomGeometry;

// Bit for bit, so that -0 and 0 (and NaN payloads) count as different.
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Y with eigenvalues d in a random frame, as 6 numbers.
Sym3 with_eigenvalues(RandomGeometry& random, const Vec3& d) {
  const Mat3 q = random.rotation();
  return to_sym3(q * d.asDiagonal() * q.transpose());
}

// Spectra that take every branch of the closed forms: distinct, a repeated pair at either
// end, a confluent spread (below kConfluentSpread), a triple (Y = qI), zero, large.
std::vector<Sym3> hard_matrices(RandomGeometry& random) {
  std::vector<Sym3> all;
  for (const Vec3& d :
       {Vec3(0.3, -0.2, 0.9), Vec3(0.5, 0.5, -1.0), Vec3(2.0, -0.7, -0.7), Vec3(0.4, 0.4 + 1e-7, 0.4 - 3e-7),
        Vec3(0.4, 0.4 + 1e-9, -0.3), Vec3(6.0, -5.0, 0.1), Vec3(1e-10, -1e-10, 0.0)}) {
    all.push_back(with_eigenvalues(random, d));
  }
  all.push_back({0.7, 0.7, 0.7, 0.0, 0.0, 0.0});  // a triple, exactly
  all.push_back({});                              // zero
  all.push_back({-0.0, 0.0, -0.0, 0.0, -0.0, 0.0});
  return all;
}

// Rotation vectors around the small-angle switch, at π, past 2π.
std::vector<Vec3> hard_rotations(RandomGeometry& random) {
  std::vector<Vec3> all = {Vec3::Zero(), Vec3(1e-9, 0, 0)};
  for (const double angle : {0.5 * kSmallAngle, kSmallAngle, 2.0 * kSmallAngle, 1.0, std::numbers::pi, 7.0, 40.0}) {
    all.push_back(angle * random.unit_vector());
  }
  return all;
}

// Fills the lanes with items[first ..] (wrapping around), one per lane.
template <class Item, class Get>
Lanes lanes_of(const std::vector<Item>& items, std::size_t first, Get get) {
  Lanes result;
  for (std::size_t k = 0; k < kLanes; ++k) {
    lane(result, k) = get(items[(first + k) % items.size()]);
  }
  return result;
}

TEST(Lanes, ClampAndSelectsMatchTheScalarForms) {
  const std::vector<double> values = {-2.0,
                                      -1.0,
                                      -0.5,
                                      0.0,
                                      -0.0,
                                      0.5,
                                      1.0,
                                      3.0,
                                      std::numeric_limits<double>::quiet_NaN(),
                                      std::numeric_limits<double>::infinity()};
  for (std::size_t first = 0; first < values.size(); ++first) {
    const Lanes x = lanes_of(values, first, [](double v) { return v; });
    const Lanes clamped = clamp(x, -1.0, 1.0);
    const Lanes less = if_less(x, 0.0, x, 2.0);
    const Lanes equal = if_equal(x, 0.0, 5.0, x);
    for (std::size_t k = 0; k < kLanes; ++k) {
      const double v = lane(x, k);
      EXPECT_TRUE(same_bits(lane(clamped, k), clamp(v, -1.0, 1.0))) << v;
      // std::clamp's definition: NaN stays NaN, -0 stays -0.
      if (!std::isnan(v)) {
        EXPECT_TRUE(same_bits(lane(clamped, k), std::clamp(v, -1.0, 1.0))) << v;
      }
      EXPECT_TRUE(same_bits(lane(less, k), v < 0.0 ? v : 2.0)) << v;
      EXPECT_TRUE(same_bits(lane(equal, k), v == 0.0 ? 5.0 : v)) << v;
    }
  }
}

TEST(Lanes, ExpSymAgreesWithTheScalarFormToTheLastBit) {
  RandomGeometry random(51);
  const std::vector<Sym3> ys = hard_matrices(random);
  for (std::size_t first = 0; first < ys.size(); ++first) {
    const Sym3Of<Lanes> y{lanes_of(ys, first, [](const Sym3& s) { return s.xx; }),
                          lanes_of(ys, first, [](const Sym3& s) { return s.yy; }),
                          lanes_of(ys, first, [](const Sym3& s) { return s.zz; }),
                          lanes_of(ys, first, [](const Sym3& s) { return s.xy; }),
                          lanes_of(ys, first, [](const Sym3& s) { return s.xz; }),
                          lanes_of(ys, first, [](const Sym3& s) { return s.yz; })};
    const Sym3Of<Lanes> block = exp_sym3(y);
    for (std::size_t k = 0; k < kLanes; ++k) {
      const Sym3 one = exp_sym3(ys[(first + k) % ys.size()]);
      EXPECT_TRUE(same_bits(lane(block.xx, k), one.xx) && same_bits(lane(block.yy, k), one.yy) &&
                  same_bits(lane(block.zz, k), one.zz) && same_bits(lane(block.xy, k), one.xy) &&
                  same_bits(lane(block.xz, k), one.xz) && same_bits(lane(block.yz, k), one.yz))
          << "matrix " << (first + k) % ys.size();
    }
  }
}

TEST(Lanes, ComposeLieAgreesWithTheScalarFormToTheLastBit) {
  RandomGeometry random(52);
  const std::vector<Vec3> omegas = hard_rotations(random);
  const std::vector<Sym3> ys = hard_matrices(random);
  std::vector<Vec3> centres, displacements;
  for (std::size_t i = 0; i < 5; ++i) {
    centres.push_back(random.vector(3.0));
    displacements.push_back(random.vector(1.0));
  }
  const auto component = [](int k) { return [k](const Vec3& v) { return v[k]; }; };
  for (std::size_t first = 0; first < omegas.size() * ys.size(); ++first) {
    const std::array<Lanes, 3> omega = {lanes_of(omegas, first, component(0)), lanes_of(omegas, first, component(1)),
                                        lanes_of(omegas, first, component(2))};
    const std::size_t y_first = first / omegas.size();
    const Sym3Of<Lanes> y{lanes_of(ys, y_first, [](const Sym3& s) { return s.xx; }),
                          lanes_of(ys, y_first, [](const Sym3& s) { return s.yy; }),
                          lanes_of(ys, y_first, [](const Sym3& s) { return s.zz; }),
                          lanes_of(ys, y_first, [](const Sym3& s) { return s.xy; }),
                          lanes_of(ys, y_first, [](const Sym3& s) { return s.xz; }),
                          lanes_of(ys, y_first, [](const Sym3& s) { return s.yz; })};
    const std::array<Lanes, 3> c = {lanes_of(centres, first, component(0)), lanes_of(centres, first, component(1)),
                                    lanes_of(centres, first, component(2))};
    const std::array<Lanes, 3> t = {lanes_of(displacements, first, component(0)),
                                    lanes_of(displacements, first, component(1)),
                                    lanes_of(displacements, first, component(2))};
    const AffineOf<Lanes> block = compose_lie<Lanes>(omega, y, c, t);
    for (std::size_t k = 0; k < kLanes; ++k) {
      const Affine one =
          compose_lie(omegas[(first + k) % omegas.size()], ys[(y_first + k) % ys.size()],
                      centres[(first + k) % centres.size()], displacements[(first + k) % displacements.size()]);
      bool same = true;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          same = same && same_bits(lane(block.linear[i][j], k), one.linear(i, j));
        }
        same = same && same_bits(lane(block.offset[i], k), one.offset(i));
      }
      EXPECT_TRUE(same) << "rotation " << (first + k) % omegas.size() << ", stretch " << (y_first + k) % ys.size();
    }
  }
}

}  // namespace
}  // namespace probedeform::detail
