#include "io/xyz.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io/test_support.hpp"
#include "util/error.hpp"
#include "util/seeded_random.hpp"

namespace probedeform::io {
namespace {

using test_support::contains_all;
using test_support::message_of;
using test_support::to_bytes;

TEST(Xyz, ReadsPositions) {
  const auto file = XyzFile::parse(to_bytes("# scanner output\n"
                                            "\n"
                                            "0 1 2\n"
                                            "  # indented comment\n"
                                            "\t-1.5e3\t+4  .25\r\n"
                                            "   \n"
                                            "7 8 9\n"),
                                   "points.xyz");
  EXPECT_EQ(file.point_count(), 3u);
  EXPECT_FALSE(file.has_normals());
  EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{0.0, -1500.0, 7.0}));
  EXPECT_EQ(file.read_scalar("y"), (std::vector<double>{1.0, 4.0, 8.0}));
  EXPECT_EQ(file.read_scalar("z"), (std::vector<double>{2.0, 0.25, 9.0}));
  ASSERT_EQ(file.attributes().size(), 3u);
  EXPECT_EQ(file.attributes()[2].name, "z");
  EXPECT_EQ(file.attributes()[2].type, ScalarType::Float64);
  EXPECT_EQ(file.describe(), "xyz");
  EXPECT_TRUE(file.extra_content().empty());
}

TEST(Xyz, ReadsNormals) {
  const auto file = XyzFile::parse(to_bytes("0 0 0 0 0 1\n1 1 1 0 1 0\n"), "n.xyz");
  EXPECT_TRUE(file.has_normals());
  EXPECT_EQ(file.attributes().size(), 6u);
  EXPECT_EQ(file.read_scalar("nz"), (std::vector<double>{1.0, 0.0}));
  EXPECT_EQ(file.read_scalar("ny"), (std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(file.describe(), "xyz with normals");
}

// Without counts, an empty file (or one of comments) is more likely a failed write or a
// cut than a cloud of none.
TEST(Xyz, AFileWithoutPointsIsAnError) {
  for (const char* text : {"", "# nothing\n\n", "\n"}) {
    EXPECT_EQ(message_of<InputError>([&] { (void)XyzFile::parse(to_bytes(text), "empty.xyz"); }),
              "empty.xyz: no points: an XYZ file holds a line x y z [nx ny nz] per point");
  }
}

// A last line cut short still reads ("1.25" to "1.2"), so a complete file ends with a line
// break; a last line of blanks or a comment needs none.
TEST(Xyz, TheLastLineMustEndWithALineBreak) {
  EXPECT_EQ(message_of<InputError>([&] { (void)XyzFile::parse(to_bytes("0 0 0\n1 2 3.5"), "cut.xyz"); }),
            "cut.xyz: line 2: the last line does not end with a line break: the file may have been cut "
            "short (a complete file ends with one)");
  EXPECT_EQ(XyzFile::parse(to_bytes("0 0 0\n1 2 3\n# end"), "c.xyz").point_count(), 2u);
  EXPECT_EQ(XyzFile::parse(to_bytes("0 0 0\n1 2 3\n  \t"), "c.xyz").point_count(), 2u);
  EXPECT_EQ(XyzFile::parse(to_bytes("0 0 0\r\n"), "c.xyz").point_count(), 1u);
}

TEST(Xyz, RoundTripsExactly) {
  // Seeded random doubles over many magnitudes, plus the awkward ones, bit for bit.
  SeededRandom random(12345);
  std::vector<double> positions;
  std::vector<double> normals;
  for (int i = 0; i < 300; ++i) {
    std::uint64_t bits = random();
    // Keep the exponent away from NaN/inf: those are not positions.
    bits &= ~(std::uint64_t{1} << 62);
    double value;
    std::memcpy(&value, &bits, sizeof value);
    positions.push_back(value);
    normals.push_back(std::uniform_real_distribution<double>(-1, 1)(random));
  }
  const std::vector<double> awkward{-0.0,
                                    std::numeric_limits<double>::denorm_min(),
                                    std::numeric_limits<double>::max(),
                                    std::numeric_limits<double>::lowest(),
                                    0.1,
                                    1.0 / 3.0};
  positions.insert(positions.end(), awkward.begin(), awkward.end());
  normals.insert(normals.end(), awkward.begin(), awkward.end());

  const XyzFile file(positions, normals);
  const auto folder = test_support::scratch_folder("xyz_round_trip");
  file.save(folder / "out.xyz");
  const auto again = XyzFile::load(folder / "out.xyz");
  ASSERT_EQ(again.point_count(), positions.size() / 3);
  for (std::size_t k = 0; k < 6; ++k) {
    const std::string name = std::vector<std::string>{"x", "y", "z", "nx", "ny", "nz"}[k];
    const auto read = again.read_scalar(name);
    const auto& source = k < 3 ? positions : normals;
    for (std::size_t i = 0; i < read.size(); ++i) {
      EXPECT_TRUE(test_support::same_bits(read[i], source[3 * i + k % 3])) << name << "[" << i << "]";
    }
  }
}

TEST(Xyz, WritesShortestNumbers) {
  const XyzFile file(std::vector<double>{0.1, -2.0, 1e-300});
  EXPECT_EQ(file.serialize(), "0.1 -2 1e-300\n");
}

TEST(Xyz, WriteScalarAndErrorsNameTheAttribute) {
  XyzFile file(std::vector<double>{1, 2, 3, 4, 5, 6});
  file.write_scalar("y", std::vector<double>{-1.0, -2.0});
  EXPECT_EQ(file.read_scalar("y"), (std::vector<double>{-1.0, -2.0}));
  // Without normals there is no nx.
  EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)file.read_scalar("nx"); }), {"(new xyz)", "'nx'"}));
  EXPECT_TRUE(
      contains_all(message_of<InputError>([&] { file.write_scalar("red", std::vector<double>(2)); }), {"'red'"}));
  EXPECT_THROW(file.write_scalar("x", std::vector<double>(3)), std::invalid_argument);
  EXPECT_THROW(XyzFile(std::vector<double>(4)), std::invalid_argument);
  EXPECT_THROW(XyzFile(std::vector<double>(3), std::vector<double>(6)), std::invalid_argument);
}

TEST(Xyz, CloneIsIndependent) {
  XyzFile file(std::vector<double>{1, 2, 3});
  const auto copy = file.clone();
  file.write_scalar("x", std::vector<double>{9.0});
  EXPECT_EQ(copy->read_scalar("x"), std::vector<double>{1.0});
  EXPECT_EQ(copy->format(), FileFormat::Xyz);
}

TEST(Xyz, BadLinesNameTheFileAndLine) {
  struct Bad {
    std::string text;
    std::vector<std::string_view> pieces;
  };
  const std::vector<Bad> cases = {
      {"1 2 3\n4 5 6\n7 8\n", {"scan.xyz: line 3: 2 numbers, but line 1 has 3"}},
      {"# header\n1 2 3 4 5 6\n1 2 3\n", {"scan.xyz: line 3: 3 numbers, but line 2 has 6"}},
      {"1 2 3 4\n", {"scan.xyz: line 1: 4 numbers (expected x y z or x y z nx ny nz)"}},
      {"1 2\n", {"scan.xyz: line 1: 2 numbers"}},
      {"1 2 3 4 5 6 7\n", {"scan.xyz: line 1: more than 6 numbers"}},
      {"1 2 3\n1 two 3\n", {"scan.xyz: line 2: 'two' is not a number"}},
      {"1 2 3 # trailing comment\n", {"scan.xyz: line 1: '#' is not a number"}},
      {"1,2,3\n", {"scan.xyz: line 1: '1,2,3' is not a number"}},
      {"1 2 1e400\n", {"scan.xyz: line 1: '1e400' is out of range for a double"}},
  };
  for (const auto& bad : cases) {
    SCOPED_TRACE(bad.text);
    const auto message = message_of<InputError>([&] { (void)XyzFile::parse(to_bytes(bad.text), "scan.xyz"); });
    for (const auto piece : bad.pieces) {
      EXPECT_TRUE(contains_all(message, {piece}));
    }
  }
}

TEST(Xyz, MissingFileIsAnIoError) {
  const auto folder = test_support::scratch_folder("xyz_missing");
  EXPECT_EQ(message_of<IoError>([&] { (void)XyzFile::load(folder / "none.xyz"); }),
            (folder / "none.xyz").string() + ": cannot open: No such file or directory");
}

}  // namespace
}  // namespace probedeform::io
