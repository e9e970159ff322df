// `deform --check` beyond the positions (pipeline/attribute_check.hpp, the typed batch's
// compare, deform_command.cpp): each measure against values computed here (a quaternion and
// its negative, a turn by a known angle, a splat whose axes are listed in another order, an
// altered covariance), values that are not finite, the attribute and point a wrong value is
// found at, and whole runs on the simd backend whose check names every deformed attribute.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"
#include "io/column.hpp"
#include "io/ply.hpp"
#include "pipeline/attribute_check.hpp"
#include "pipeline/attribute_plan.hpp"
#include "pipeline/typed_attributes.hpp"
#include "util/seeded_random.hpp"

namespace probedeform::testing {
namespace {

using io::Column;

const AttributeDeviation& only(const AttributeCheck& check) {
  static std::vector<AttributeDeviation> kept;
  kept = check.deviations();
  EXPECT_EQ(kept.size(), 1u);
  return kept.front();
}

// Vectors: the largest distance over the reference's largest length, at its point.
TEST(AttributeCheck, MagnitudeIsRelativeToTheLargestReferenceValue) {
  AttributeCheck check;
  const std::size_t v = check.attribute("v", CheckMeasure::Magnitude);
  check.add(v, 10, std::vector<double>{1, 0, 0}, std::vector<double>{1, 0, 0});
  check.add(v, 11, std::vector<double>{0, 4.0 + 1e-3, 0}, std::vector<double>{0, 4, 0});
  check.add(v, 12, std::vector<double>{0, 0, 0.5 + 4e-4}, std::vector<double>{0, 0, 0.5});
  const AttributeDeviation& d = only(check);
  EXPECT_EQ(d.attribute, "v");
  EXPECT_EQ(d.point, 11u);
  EXPECT_NEAR(d.deviation, 1e-3 / 4.0, 1e-12);
  EXPECT_EQ(check.attribute("v", CheckMeasure::Magnitude), v);  // the same attribute again
}

// Quaternions: q and -q are the same rotation; a turn by 0.01 rad about z is 0.01 apart.
TEST(AttributeCheck, AngleIsBetweenRotations) {
  AttributeCheck check;
  const std::size_t q = check.attribute("orient", CheckMeasure::Angle);
  const double h = 0.3;
  check.add(q, 0, std::vector<double>{-std::sin(h), 0, 0, -std::cos(h)},
            std::vector<double>{2 * std::sin(h), 0, 0, 2 * std::cos(h)});  // negated, another length
  EXPECT_LT(only(check).deviation, 1e-12);
  const double turn = 0.01;
  // (x y z w): a turn by 2h about x, against the same composed with a turn by `turn` about z.
  const double cz = std::cos(turn / 2), sz = std::sin(turn / 2), cx = std::cos(h), sx = std::sin(h);
  check.add(q, 7, std::vector<double>{cz * sx, -sz * sx, sz * cx, cz * cx}, std::vector<double>{sx, 0, 0, cx});
  EXPECT_NEAR(only(check).deviation, turn, 1e-12);
  EXPECT_EQ(only(check).point, 7u);
  check.add(q, 9, std::vector<double>{0, 0, 0, 0}, std::vector<double>{0, 0, 0, 0});  // zero is zero
  EXPECT_EQ(only(check).point, 7u);
  check.add(q, 9, std::vector<double>{0, 0, 0, 0}, std::vector<double>{0, 0, 0, 1});
  EXPECT_NEAR(only(check).deviation, M_PI, 1e-12);
}

// Splats: the same covariance in other numbers is no deviation; one scale 1% larger is a
// relative Frobenius error of about 2% of its variance's share.
TEST(AttributeCheck, CovarianceComparesSigmaNotTheNumbers) {
  AttributeCheck check;
  const std::size_t c = check.attribute("splat", CheckMeasure::Covariance);
  // σ = e^-1, e^-2, e^-3 along x y z, against the same with x and y swapped by a quarter turn
  // about z (w x y z), and an unnormalised rot.
  const double r = std::sqrt(0.5);
  check.add(c, 3, std::vector<double>{-2, -1, -3, 3 * r, 0, 0, 3 * r}, std::vector<double>{-1, -2, -3, 1, 0, 0, 0});
  EXPECT_LT(only(check).deviation, 1e-12);
  check.add(c, 4, std::vector<double>{-1 + std::log(1.01), -2, -3, 1, 0, 0, 0},
            std::vector<double>{-1, -2, -3, 1, 0, 0, 0});
  const double v0 = std::exp(-2.0), v1 = std::exp(-4.0), v2 = std::exp(-6.0);
  const double expected = v0 * (1.01 * 1.01 - 1) / std::sqrt(v0 * v0 + v1 * v1 + v2 * v2);
  EXPECT_NEAR(only(check).deviation, expected, 1e-9);
  EXPECT_EQ(only(check).point, 4u);
  // Scales far below float's range compare as well (shifted alike, no underflow to 0).
  check.add(c, 5, std::vector<double>{-400, -401, -402, 1, 0, 0, 0},
            std::vector<double>{-400 + 0.1, -401, -402, 1, 0, 0, 0});
  EXPECT_GT(only(check).deviation, 0.1);
  EXPECT_EQ(only(check).point, 5u);
}

// NaN against NaN is equal; NaN against a number, or opposite infinities, is an infinite
// deviation at the first point it happens, whatever the measure.
TEST(AttributeCheck, NonFiniteValues) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const CheckMeasure measure : {CheckMeasure::Magnitude, CheckMeasure::Angle, CheckMeasure::Covariance}) {
    AttributeCheck check;
    const std::size_t a = check.attribute("a", measure);
    std::vector<double> x(measure == CheckMeasure::Covariance ? 7 : 4, 0.5), y = x;
    x[1] = y[1] = nan;
    check.add(a, 0, x, y);
    EXPECT_EQ(only(check).deviation, 0.0);
    x[1] = 0.5;
    check.add(a, 5, x, y);
    check.add(a, 6, y, x);
    EXPECT_EQ(only(check).deviation, inf);
    EXPECT_EQ(only(check).point, 5u);
    AttributeCheck infinities;
    const std::size_t b = infinities.attribute("b", measure);
    x[1] = inf;
    y[1] = -inf;
    infinities.add(b, 2, x, y);
    EXPECT_EQ(only(infinities).deviation, inf);
    // A later frame's check keeps the worse.
    check.merge(infinities);
    EXPECT_EQ(check.deviations().size(), 2u);
  }
}

std::vector<float> uniform(SeededRandom& random, std::size_t n, double low, double high) {
  std::uniform_real_distribution<double> d(low, high);
  std::vector<float> v(n);
  for (float& x : v) x = static_cast<float>(d(random));
  return v;
}

// A cache with v, orient (x y z w) and a splat's shape and SH of degree 1.
io::PlyFile cache(std::size_t n) {
  SeededRandom random(5);
  io::PlyFile file;
  auto& vertex = file.add_element("vertex", n);
  for (const char* name : {"x", "y", "z", "up_x", "up_y", "up_z", "orient_x", "orient_y", "orient_z", "orient_w",
                           "rot_0", "rot_1", "rot_2", "rot_3"}) {
    vertex.add_property(name, Column(uniform(random, n, -1, 1)));
  }
  for (int k = 0; k < 3; ++k) vertex.add_property("scale_" + std::to_string(k), Column(uniform(random, n, -5, -1)));
  for (int k = 0; k < 9; ++k) vertex.add_property("f_rest_" + std::to_string(k), Column(uniform(random, n, -1, 1)));
  return file;
}

// A batch's compare against a file where one value was altered: only that attribute
// deviates, at that point (the batch's first point counted in the file).
TEST(AttributeCheck, TypedBatchNamesTheAlteredAttributeAndPoint) {
  constexpr std::size_t kPoints = 50, kBegin = 10, kCount = 30;
  io::PlyFile reference = cache(kPoints);
  const AttributePlan plan = plan_attributes(reference, AttributeRequest{}, "cache.ply");
  ASSERT_TRUE(plan.splats.has_value());
  ASSERT_EQ(plan.attributes.size(), 2u);  // up (a vector) and orient
  struct Alteration {
    std::string scalar, expected;
    std::size_t point;
  };
  for (const Alteration& alteration :
       {Alteration{"up_y", "up", 17}, Alteration{"orient_z", "orient", 22},
        Alteration{"scale_1", "scale_0..scale_2 rot_0..rot_3 (the splat's covariance)", 39},
        Alteration{"rot_3", "scale_0..scale_2 rot_0..rot_3 (the splat's covariance)", 10},
        Alteration{"f_rest_4", "f_rest_0..f_rest_8 (spherical harmonics)", 31}}) {
    SCOPED_TRACE(alteration.scalar);
    io::PlyFile altered = cache(kPoints);
    std::vector<double> values = altered.read_scalar(alteration.scalar);
    values[alteration.point] += 0.25;
    altered.write_scalar(alteration.scalar, values);
    TypedBatch ours, theirs;
    ours.read(altered, plan, kBegin, kCount, false);
    theirs.read(reference, plan, kBegin, kCount, false);
    AttributeCheck check;
    ours.compare(plan, theirs, check);
    const std::vector<AttributeDeviation> deviations = check.deviations();
    ASSERT_EQ(deviations.size(), 4u);
    for (const AttributeDeviation& d : deviations) {
      if (d.attribute == alteration.expected) {
        EXPECT_GT(d.deviation, 1e-3);
        EXPECT_EQ(d.point, alteration.point);
      } else {
        EXPECT_EQ(d.deviation, 0.0) << d.attribute;
      }
    }
    // The same batch against itself: nothing.
    AttributeCheck same;
    theirs.compare(plan, theirs, same);
    for (const AttributeDeviation& d : same.deviations()) EXPECT_EQ(d.deviation, 0.0) << d.attribute;
  }
}

// A whole run: simd against the CPU reference on a cache with v, N, up, orient, a 3x3
// transform, J written and a splat of SH degree 3. The check passes, names how many
// attributes it compared and the worst, and --json lists each with its measure.
TEST(AttributeCheck, DeformCheckComparesEveryAttribute) {
  const fs::path dir = scratch("check_attributes");
  constexpr std::size_t kPoints = 300;
  SeededRandom random(9);
  io::PlyFile in;
  auto& vertex = in.add_element("vertex", kPoints);
  for (const char* name :
       {"x",    "y",    "z",        "vx",       "vy",       "vz",       "nx",    "ny",    "nz",    "up_x",
        "up_y", "up_z", "orient_x", "orient_y", "orient_z", "orient_w", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    vertex.add_property(name, Column(uniform(random, kPoints, -1, 1)));
  }
  for (int k = 0; k < 9; ++k) {
    vertex.add_property("transform_" + std::to_string(k / 3) + std::to_string(k % 3),
                        Column(uniform(random, kPoints, -1, 1)));
  }
  for (int k = 0; k < 3; ++k)
    vertex.add_property("scale_" + std::to_string(k), Column(uniform(random, kPoints, -5, -1)));
  for (int k = 0; k < 45; ++k) {
    vertex.add_property("f_rest_" + std::to_string(k), Column(uniform(random, kPoints, -0.5, 0.5)));
  }
  in.save(dir / "in.ply");
  write_text(dir / "rig.json", R"({"version": 1, "probes": [
  {"name": "a", "radius": 1.5, "rest": {"position": [-1, 0, 0]},
   "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 100}, "scale": [1.8, 1, 0.7]}},
  {"name": "b", "radius": 2, "rest": {"position": [1, 0.5, 0]},
   "pose": {"rotate": {"axis": [1, 1, 0], "degrees": 150}, "translate": [0, 0.5, 0]}}]})");
  const std::string args = "deform " + (dir / "rig.json").string() + " " + (dir / "in.ply").string() + " -o " +
                           (dir / "out.ply").string() +
                           " --backend simd --check --attribute transform=matrix --write-jacobian J";
  const RunResult r = run(args, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("check passed"), std::string::npos) << r.err;
  // vx vy vz, up, nx ny nz (the backend's), orient, transform, the covariance, the
  // harmonics and J (the typed ones).
  EXPECT_NE(r.err.find("; 8 attributes, the largest deviation"), std::string::npos) << r.err;
  const RunResult json = run(args + " --json", dir);
  ASSERT_EQ(json.status, 0) << json.err;
  const nlohmann::json report = nlohmann::json::parse(json.out);
  std::vector<std::string> names;
  double largest = 0.0;
  for (const auto& a : report["check"]["attributes"]) {
    names.push_back(a["name"].get<std::string>());
    largest = std::max(largest, a["deviation"].get<double>());
    EXPECT_LE(a["deviation"].get<double>(), 1e-5) << a.dump();
    EXPECT_EQ(a["measure"].get<std::string>(), names.back() == "orient" ? "radians"
                                               : names.back().find("covariance") != std::string::npos
                                                   ? "relative (Frobenius)"
                                                   : "relative")
        << a.dump();
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names,
            (std::vector<std::string>{"J_00..J_22 (--write-jacobian)", "f_rest_0..f_rest_44 (spherical harmonics)",
                                      "nx ny nz", "orient", "scale_0..scale_2 rot_0..rot_3 (the splat's covariance)",
                                      "transform", "up_x up_y up_z", "vx vy vz"}));
  EXPECT_GT(largest, 0.0);  // float against double: the comparison sees the difference
}

}  // namespace
}  // namespace probedeform::testing
