// `compare` and `deform --check` see NaN and infinity: a point NaN in one file and not
// the other is a difference, counted and reported; NaN in both, or the same infinity,
// is equal. Distances and the bounding box ignore what is not finite.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Row {
  double x, y, z, w;
  int id = -1;  // written only when every row has one
};

std::string text_of(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

// An ASCII PLY of x, y, z, an attribute w, and an id when the rows have one.
fs::path write_ply(const fs::path& path, const std::vector<Row>& rows) {
  const bool ids = !rows.empty() && rows.front().id >= 0;
  std::string text = "ply\nformat ascii 1.0\nelement vertex ";
  text += std::to_string(rows.size());
  text += "\nproperty double x\nproperty double y\nproperty double z\nproperty double w\n";
  if (ids) text += "property int id\n";
  text += "end_header\n";
  for (const Row& r : rows) {
    for (const double v : {r.x, r.y, r.z, r.w}) text += text_of(v) + ' ';
    if (ids) text += std::to_string(r.id);
    text += '\n';
  }
  write_text(path, text);
  return path;
}

// Five finite points spread over a unit-ish box, w = 1..5.
std::vector<Row> clean_rows() { return {{0, 0, 0, 1}, {1, 0, 0, 2}, {0, 1, 0, 3}, {0, 0, 1, 4}, {1, 1, 1, 5}}; }

struct Compared {
  int status = -1;
  std::string text;
  nlohmann::json json;
};

Compared compare(const fs::path& dir, const std::vector<Row>& a, const std::vector<Row>& b) {
  const fs::path pa = write_ply(dir / "a.ply", a), pb = write_ply(dir / "b.ply", b);
  Compared c;
  const auto text = run("compare " + pa.string() + " " + pb.string(), dir);
  const auto json = run("compare " + pa.string() + " " + pb.string() + " --json", dir);
  EXPECT_TRUE(text.err.empty()) << text.err;
  EXPECT_EQ(text.status, json.status);
  c.status = text.status;
  c.text = text.out;
  c.json = nlohmann::json::parse(json.out);
  return c;
}

const char* const kPlaces[] = {"first", "middle", "last"};
std::size_t index_of(int place) { return place == 0 ? 0 : place == 1 ? 2 : 4; }

// The regression: an output whose every point is NaN compared "largest deviation 0".
TEST(CompareNan, AllNanOutputFails) {
  const fs::path dir = scratch("compare_all_nan");
  std::vector<Row> nan_rows = clean_rows();
  for (Row& r : nan_rows) r.x = r.y = r.z = kNan;
  const Compared c = compare(dir, clean_rows(), nan_rows);
  EXPECT_EQ(c.status, 1) << c.text;
  EXPECT_NE(c.text.find("5 points are NaN in B and not in A"), std::string::npos) << c.text;
  EXPECT_NE(c.text.find("MISMATCH"), std::string::npos) << c.text;
  EXPECT_EQ(c.json["position"]["non_finite"]["nan_only_in_b"], 5);
  EXPECT_EQ(c.json["position"]["non_finite"]["differing"], 5);
  EXPECT_EQ(c.json["match"], false);
}

// One coordinate NaN in one file only, at the first, a middle and the last point, in each
// coordinate: a difference on whichever side it is.
TEST(CompareNan, PositionNanInOneFileOnlyFails) {
  const fs::path dir = scratch("compare_nan_one");
  for (int place = 0; place < 3; ++place) {
    for (int side = 0; side < 2; ++side) {
      std::vector<Row> a = clean_rows(), b = clean_rows();
      Row& r = (side == 0 ? a : b)[index_of(place)];
      (place == 0 ? r.x : place == 1 ? r.y : r.z) = kNan;
      const Compared c = compare(dir, a, b);
      SCOPED_TRACE(std::string(kPlaces[place]) + (side == 0 ? ", in A" : ", in B"));
      EXPECT_EQ(c.status, 1) << c.text;
      const std::string expected = side == 0 ? "1 point is NaN in A and not in B" : "1 point is NaN in B and not in A";
      EXPECT_NE(c.text.find("position: " + expected), std::string::npos) << c.text;
      EXPECT_EQ(c.json["position"]["non_finite"]["nan_only_in_a"], side == 0 ? 1 : 0);
      EXPECT_EQ(c.json["position"]["non_finite"]["nan_only_in_b"], side == 1 ? 1 : 0);
      EXPECT_EQ(c.json["position"]["non_finite"]["differing"], 1);
      // The other points still measure, and measure nothing.
      EXPECT_EQ(c.json["position"]["max"], 0.0);
    }
  }
}

// NaN in both at the same coordinate is equal; the point's finite coordinates still count.
TEST(CompareNan, PositionNanInBothIsEqual) {
  const fs::path dir = scratch("compare_nan_both");
  for (int place = 0; place < 3; ++place) {
    SCOPED_TRACE(kPlaces[place]);
    std::vector<Row> a = clean_rows(), b = clean_rows();
    a[index_of(place)].x = b[index_of(place)].x = kNan;
    const Compared equal = compare(dir, a, b);
    EXPECT_EQ(equal.status, 0) << equal.text;
    EXPECT_EQ(equal.json["position"]["non_finite"]["alike"], 1);
    EXPECT_EQ(equal.json["position"]["non_finite"]["differing"], 0);
    EXPECT_NE(equal.text.find("1 point is NaN or infinite alike in both"), std::string::npos) << equal.text;
    // The same point moved in y: its finite coordinates are still compared.
    b[index_of(place)].y += 0.5;
    const Compared moved = compare(dir, a, b);
    EXPECT_EQ(moved.status, 1) << moved.text;
    EXPECT_DOUBLE_EQ(moved.json["position"]["max"].get<double>(), 0.5);
  }
}

// NaN in x of A and in y of B: NaN in both points, but not alike.
TEST(CompareNan, NanInDifferentCoordinatesDiffers) {
  const fs::path dir = scratch("compare_nan_crossed");
  std::vector<Row> a = clean_rows(), b = clean_rows();
  a[2].x = kNan;
  b[2].y = kNan;
  const Compared c = compare(dir, a, b);
  EXPECT_EQ(c.status, 1) << c.text;
  EXPECT_EQ(c.json["position"]["non_finite"]["nan_only_in_a"], 1);
  EXPECT_EQ(c.json["position"]["non_finite"]["nan_only_in_b"], 1);
  EXPECT_EQ(c.json["position"]["non_finite"]["differing"], 1);  // one point, two reasons
}

// An infinity matches only the same infinity.
TEST(CompareNan, InfinityEqualsOnlyTheSameInfinity) {
  const fs::path dir = scratch("compare_inf");
  struct Case {
    double a, b;
    int status;
    int only_in_a, only_in_b;
  };
  const Case cases[] = {{kInf, kInf, 0, 0, 0}, {-kInf, -kInf, 0, 0, 0}, {kInf, -kInf, 1, 1, 1},
                        {kInf, 1.0, 1, 1, 0},  {1.0, -kInf, 1, 0, 1},   {kInf, kNan, 1, 0, 0}};
  for (const Case& k : cases) {
    SCOPED_TRACE(text_of(k.a) + " against " + text_of(k.b));
    std::vector<Row> a = clean_rows(), b = clean_rows();
    a[4].z = k.a;
    b[4].z = k.b;
    const Compared c = compare(dir, a, b);
    EXPECT_EQ(c.status, k.status) << c.text;
    EXPECT_EQ(c.json["position"]["non_finite"]["infinity_only_in_a"], k.only_in_a);
    EXPECT_EQ(c.json["position"]["non_finite"]["infinity_only_in_b"], k.only_in_b);
    EXPECT_EQ(c.json["position"]["non_finite"]["differing"], k.status);
  }
}

// A point at infinity once made the diagonal infinite, and every relative difference 0.
TEST(CompareNan, DiagonalIgnoresPointsThatAreNotFinite) {
  const fs::path dir = scratch("compare_inf_diagonal");
  std::vector<Row> a = clean_rows(), b = clean_rows();
  a[0].x = b[0].x = kInf;
  b[1].x += 0.5;
  const Compared c = compare(dir, a, b);
  EXPECT_EQ(c.status, 1) << c.text;
  // The finite points (1,0,0) (0,1,0) (0,0,1) (1,1,1) span the unit cube.
  EXPECT_DOUBLE_EQ(c.json["position"]["diagonal"].get<double>(), std::sqrt(3.0));
  EXPECT_DOUBLE_EQ(c.json["position"]["max_relative"].get<double>(), 0.5 / std::sqrt(3.0));
}

// The attribute w: NaN in one file only differs, NaN in both is equal, at every place.
TEST(CompareNan, AttributeNan) {
  const fs::path dir = scratch("compare_nan_attribute");
  for (int place = 0; place < 3; ++place) {
    for (int side = 0; side < 3; ++side) {  // A only, B only, both
      SCOPED_TRACE(std::string(kPlaces[place]) + " side " + std::to_string(side));
      std::vector<Row> a = clean_rows(), b = clean_rows();
      if (side != 1) a[index_of(place)].w = kNan;
      if (side != 0) b[index_of(place)].w = kNan;
      const Compared c = compare(dir, a, b);
      ASSERT_EQ(c.json["attributes"].size(), 1u);
      const nlohmann::json& w = c.json["attributes"][0];
      EXPECT_EQ(w["name"], "w");
      EXPECT_EQ(w["non_finite"]["nan_only_in_a"], side == 0 ? 1 : 0);
      EXPECT_EQ(w["non_finite"]["nan_only_in_b"], side == 1 ? 1 : 0);
      EXPECT_EQ(w["non_finite"]["alike"], side == 2 ? 1 : 0);
      EXPECT_EQ(w["differs"], side != 2);
      EXPECT_EQ(c.status, side == 2 ? 0 : 1) << c.text;
      if (side == 1) {
        EXPECT_NE(c.text.find("attributes that differ: w (1 point is NaN in B and not in A)"), std::string::npos)
            << c.text;
      }
    }
  }
}

// An attribute's infinity once made its magnitude infinite, and its relative difference 0.
TEST(CompareNan, AttributeMagnitudeIgnoresInfinity) {
  const fs::path dir = scratch("compare_inf_attribute");
  std::vector<Row> a = clean_rows(), b = clean_rows();
  a[1].w = b[1].w = kInf;
  b[4].w = 6.0;  // 5 -> 6: a fifth of the largest finite magnitude
  const Compared c = compare(dir, a, b);
  EXPECT_EQ(c.status, 1) << c.text;
  const nlohmann::json& w = c.json["attributes"][0];
  EXPECT_DOUBLE_EQ(w["max"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(w["relative"].get<double>(), 0.2);
  EXPECT_EQ(w["non_finite"]["alike"], 1);
}

// Matched by id, B in reverse order: a NaN follows its id, not its index.
TEST(CompareNan, MatchedById) {
  const fs::path dir = scratch("compare_nan_id");
  std::vector<Row> a = clean_rows();
  for (int i = 0; i < 5; ++i) a[static_cast<std::size_t>(i)].id = 10 + i;
  std::vector<Row> b(a.rbegin(), a.rend());
  a[1].x = kNan;  // id 11, at index 3 of B
  b[3].x = kNan;
  const Compared same = compare(dir, a, b);
  EXPECT_EQ(same.json["points"]["matched_by"], "id");
  EXPECT_EQ(same.status, 0) << same.text;
  EXPECT_EQ(same.json["position"]["non_finite"]["alike"], 1);
  // The NaN at B's index 1 instead is id 13's: two points differ, one each way.
  b[3].x = 1.0;  // id 11 as it was
  b[1].x = kNan;
  const Compared moved = compare(dir, a, b);
  EXPECT_EQ(moved.status, 1) << moved.text;
  EXPECT_EQ(moved.json["position"]["non_finite"]["nan_only_in_a"], 1);
  EXPECT_EQ(moved.json["position"]["non_finite"]["nan_only_in_b"], 1);
  EXPECT_NE(moved.text.find("1 point is NaN in B and not in A, 1 point is NaN in A and not in B"), std::string::npos)
      << moved.text;
}

// Matched by order, the same rows: NaN at the same index is equal, at another index not.
TEST(CompareNan, MatchedByOrder) {
  const fs::path dir = scratch("compare_nan_order");
  std::vector<Row> a = clean_rows(), b = clean_rows();
  a[3].z = b[3].z = kNan;
  const Compared same = compare(dir, a, b);
  EXPECT_EQ(same.json["points"]["matched_by"], "order");
  EXPECT_EQ(same.status, 0) << same.text;
  b[3].z = 1.0;
  b[2].z = kNan;
  const Compared moved = compare(dir, a, b);
  EXPECT_EQ(moved.status, 1) << moved.text;
  EXPECT_EQ(moved.json["position"]["non_finite"]["differing"], 2);
}

// --check: the backends agree on a NaN input point (NaN in both outputs is equal), and
// the finite points are still measured.
TEST(CompareNan, CheckPassesWhereBothBackendsKeepTheInputsNan) {
  const fs::path dir = scratch("check_nan");
  std::vector<Row> rows;
  for (int i = 0; i < 40; ++i) rows.push_back({0.02 * i, 0.1, 0.01 * i, 1.0});
  rows[20].x = kNan;
  rows.back().y = kNan;
  const fs::path input = write_ply(dir / "in.ply", rows);
  const auto r = run("deform " + asset("rigs/plate_bend.json") + " " + input.string() + " -o " +
                         (dir / "out.ply").string() + " --check --backend simd",
                     dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("check passed"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("deviation inf"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("deviation nan"), std::string::npos) << r.err;
  // The two backends' outputs compare equal too.
  ASSERT_EQ(run("deform " + asset("rigs/plate_bend.json") + " " + input.string() + " -o " + (dir / "cpu.ply").string() +
                    " --backend cpu",
                dir)
                .status,
            0);
  const auto c = run("compare " + (dir / "cpu.ply").string() + " " + (dir / "out.ply").string() + " --json", dir);
  EXPECT_EQ(c.status, 0) << c.out;
  const auto report = nlohmann::json::parse(c.out);
  EXPECT_EQ(report["position"]["non_finite"]["alike"], 2);
}

}  // namespace
}  // namespace probedeform
