// The pairing rules of non_finite_flags, one pair at a time, and point_distance's use of them.
#include "pipeline/non_finite_match.hpp"

#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace probedeform {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(NonFiniteMatch, PairRules) {
  EXPECT_EQ(non_finite_flags(1.0, 2.0), 0u);
  EXPECT_EQ(non_finite_flags(kNan, kNan), kNonFiniteAlike);
  EXPECT_EQ(non_finite_flags(-kNan, kNan), kNonFiniteAlike);  // the sign of a NaN means nothing
  EXPECT_EQ(non_finite_flags(kInf, kInf), kNonFiniteAlike);
  EXPECT_EQ(non_finite_flags(-kInf, -kInf), kNonFiniteAlike);
  EXPECT_EQ(non_finite_flags(kNan, 0.0), kNanOnlyInA);
  EXPECT_EQ(non_finite_flags(0.0, kNan), kNanOnlyInB);
  EXPECT_EQ(non_finite_flags(kNan, kInf), kNanOnlyInA);  // the NaN is what is said
  EXPECT_EQ(non_finite_flags(-kInf, kNan), kNanOnlyInB);
  EXPECT_EQ(non_finite_flags(kInf, 1e308), kInfinityOnlyInA);
  EXPECT_EQ(non_finite_flags(1e308, -kInf), kInfinityOnlyInB);
  EXPECT_EQ(non_finite_flags(kInf, -kInf), kInfinityOnlyInA | kInfinityOnlyInB);
}

TEST(NonFiniteMatch, DistanceSkipsAlikePairsOnly) {
  unsigned flags = 0;
  const std::vector<double> a{kNan, 0.0, 3.0}, b{kNan, 4.0, 3.0};
  EXPECT_DOUBLE_EQ(point_distance(a, b, flags), 4.0);
  EXPECT_EQ(flags, kNonFiniteAlike);
  const std::vector<double> c{kNan, 0.0, 3.0}, d{1.0, 0.0, kInf};
  (void)point_distance(c, d, flags);
  EXPECT_EQ(flags, kNanOnlyInA | kInfinityOnlyInB);
  EXPECT_EQ(point_distance(std::vector<double>{1, 2, 3}, std::vector<double>{1, 2, 3}, flags), 0.0);
  EXPECT_EQ(flags, 0u);
}

TEST(NonFiniteMatch, CountsAPointOncePerReason) {
  NonFiniteCounts counts;
  EXPECT_FALSE(counts.add(0));
  EXPECT_FALSE(counts.add(kNonFiniteAlike));
  EXPECT_TRUE(counts.add(kNanOnlyInA | kInfinityOnlyInB | kNonFiniteAlike));
  EXPECT_TRUE(counts.add(kNanOnlyInB));
  EXPECT_EQ(counts.alike, 1u);  // a point that differs is not also alike
  EXPECT_EQ(counts.differing, 2u);
  EXPECT_EQ(counts.nan_only_in_a, 1u);
  EXPECT_EQ(counts.nan_only_in_b, 1u);
  EXPECT_EQ(counts.infinity_only_in_b, 1u);
  EXPECT_EQ(
      describe_differences(counts),
      "1 point is NaN in B and not in A, 1 point is NaN in A and not in B, 1 point has an infinity in B that A lacks");
  EXPECT_EQ(describe_differences(NonFiniteCounts{}), "");
}

}  // namespace
}  // namespace probedeform
