#include "io/off.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/test_support.hpp"
#include "util/error.hpp"

namespace probedeform::io {
namespace {

using test_support::contains_all;
using test_support::load_and_expect_saved_unchanged;
using test_support::message_of;
using test_support::missing_file_message;

// A square pyramid as OFF writers make it: comments before and between the sections and
// after numbers, blank lines, the counts on the keyword's line, spacing of every kind,
// CRLF and LF, a face colour, numbers spelled 1.0 and 5e-1, no line break at the end.
const std::string pyramid_off =
    "OFF 5 2 0 # vertices faces edges\r\n"
    "# made by hand for off_test\r\n"
    "\r\n"
    "0 0 0\n"
    "1.0  0\t0   \r\n"
    "1 1 0 # the third\n"
    "0 1 0\n"
    "# the apex\n"
    "5e-1 0.5 1\n"
    "4 0 1 2 3 255 0 0\n"
    "\n"
    "3  0 1 4\n";

OffFile parse(const std::string& text, const std::string& name = "pyramid.off") { return OffFile::parse(text, name); }

// `text` with its first `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(Off, ReadsVerticesAndFaces) {
  const auto file = parse(pyramid_off);
  EXPECT_EQ(file.format(), FileFormat::Off);
  EXPECT_EQ(file.point_count(), 5u);
  EXPECT_FALSE(file.has_normals());
  EXPECT_EQ(file.colour_components(), 0u);
  ASSERT_EQ(file.attributes().size(), 3u);
  EXPECT_EQ(file.attributes()[1].name, "y");
  EXPECT_EQ(file.attributes()[1].type, ScalarType::Float64);
  EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{0, 1, 1, 0, 0.5}));
  EXPECT_EQ(file.read_scalar("z"), (std::vector<double>{0, 0, 0, 0, 1}));
  // The quad stays a quad; its colour "255 0 0" is not a corner.
  const Polygons polygons = file.polygons();
  EXPECT_EQ(polygons.offsets, (std::vector<std::size_t>{0, 4, 7}));
  EXPECT_EQ(polygons.indices, (std::vector<std::uint32_t>{0, 1, 2, 3, 0, 1, 4}));
  EXPECT_EQ(file.describe(), "off");
  EXPECT_EQ(file.extra_content(), std::vector<std::string>{"faces with a colour: 1"});
  EXPECT_TRUE(file.indexed_normals().xyz.empty());
}

TEST(Off, UntouchedFileSavesByteForByte) {
  const auto file = load_and_expect_saved_unchanged<OffFile>("off_round_trip", "pyramid.off", pyramid_off);
  // Values written back with the same bits keep their spelling ("1.0", "5e-1").
  auto same = file;
  same.write_scalar("x", same.read_scalar("x"));
  EXPECT_EQ(same.serialize(), pyramid_off);
}

TEST(Off, ChangingOneNumberChangesOnlyItsToken) {
  auto file = parse(pyramid_off);
  file.write_scalar("x", std::vector<double>{0, 2.25, 1, 0, 0.5});
  file.write_scalar("z", std::vector<double>{0, 0, 0.1, 0, 1});
  const std::string expected = replaced(replaced(pyramid_off, "1.0  0\t0   \r\n", "2.25  0\t0   \r\n"),
                                        "1 1 0 # the third", "1 1 0.1 # the third");
  EXPECT_EQ(file.serialize(), expected);
  EXPECT_EQ(parse(file.serialize()).read_scalar("z"), (std::vector<double>{0, 0, 0.1, 0, 1}));
}

TEST(Off, NormalsAndColours) {
  // CNOFF: x y z nx ny nz r g b a, normals before colours.
  const std::string text =
      "CNOFF\n"
      "3 1 3\n"
      "0 0 0 0 0 1 1 0 0 1\n"
      "1 0 0 0 0 1 0 1 0 0.5\n"
      "0 1 0 0 0 1 0 0 1 1\n"
      "3 0 1 2\n";
  auto file = parse(text);
  EXPECT_TRUE(file.has_normals());
  EXPECT_EQ(file.colour_components(), 4u);
  std::vector<std::string> names;
  for (const auto& attribute : file.attributes()) names.push_back(attribute.name);
  EXPECT_EQ(names, (std::vector<std::string>{"x", "y", "z", "nx", "ny", "nz", "r", "g", "b", "a"}));
  EXPECT_EQ(file.read_scalar("a"), (std::vector<double>{1, 0.5, 1}));
  EXPECT_EQ(file.read_scalar("g"), (std::vector<double>{0, 1, 0}));
  EXPECT_EQ(file.describe(), "off CNOFF");
  EXPECT_EQ(file.extra_content(), std::vector<std::string>{"edges (counted in the header): 3"});
  file.write_scalar("ny", std::vector<double>{0, 1, 0});
  EXPECT_EQ(file.serialize(), replaced(text, "1 0 0 0 0 1 0 1", "1 0 0 0 1 1 0 1"));

  const auto coff = parse("COFF\n1 0 0\n0 0 0 255 128 0\n");
  EXPECT_EQ(coff.colour_components(), 3u);
  EXPECT_EQ(coff.read_scalar("g"), std::vector<double>{128});
  EXPECT_FALSE(coff.has_attribute("a"));
  EXPECT_EQ(coff.describe(), "off COFF");
  const auto noff = parse("NOFF\n1 0 0\n0 0 0 0 1 0\n");
  EXPECT_EQ(noff.read_scalar("ny"), std::vector<double>{1});
  EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)noff.read_scalar("r"); }),
                           {"pyramid.off: ", "'r'", "x y z nx ny nz"}));
}

TEST(Off, RangesAgreeWithTheWholeFileCalls) {
  auto file = parse(pyramid_off);
  std::vector<double> two(2);
  file.read_scalar_range("x", 3, two);
  EXPECT_EQ(two, (std::vector<double>{0, 0.5}));
  file.write_scalar_range("y", 0, std::vector<double>{7, 8});
  EXPECT_EQ(file.read_scalar("y"), (std::vector<double>{7, 8, 1, 1, 0.5}));
  EXPECT_THROW(file.read_scalar_range("x", 4, two), std::out_of_range);
  EXPECT_THROW(file.write_scalar("x", std::vector<double>(4)), std::invalid_argument);
}

TEST(Off, CloneIsIndependent) {
  auto file = parse(pyramid_off);
  const auto copy = file.clone();
  file.write_scalar("z", std::vector<double>(5, 9.0));
  EXPECT_EQ(copy->read_scalar("z"), (std::vector<double>{0, 0, 0, 0, 1}));
  EXPECT_EQ(copy->polygons().size(), 2u);
}

TEST(Off, NoFacesIsAPointCloud) {
  const auto file = parse("OFF\n2 0 0\n0 0 0\n1 1 1\n");
  EXPECT_EQ(file.point_count(), 2u);
  EXPECT_EQ(file.polygons().size(), 0u);
  const auto empty = parse("OFF\n0 0 0\n");
  EXPECT_EQ(empty.point_count(), 0u);
  EXPECT_TRUE(empty.read_scalar("x").empty());
}

// ----------------------------------------------------------------------------------------
// Errors: one line, naming the file and the line.

std::string error_of(const std::string& text) {
  return message_of<InputError>([&] { (void)parse(text, "mesh.off"); });
}

TEST(OffErrors, BadKeyword) {
  EXPECT_EQ(error_of("# a comment\nPLY\n"),
            "mesh.off: line 2: expected the keyword OFF, COFF, NOFF or CNOFF, not 'PLY'");
  EXPECT_EQ(error_of("off\n0 0 0\n"), "mesh.off: line 1: expected the keyword OFF, COFF, NOFF or CNOFF, not 'off'");
  EXPECT_TRUE(contains_all(error_of("STOFF\n0 0 0\n"), {"mesh.off: line 1: ", "unsupported OFF variant 'STOFF'"}));
  EXPECT_TRUE(contains_all(error_of("4OFF\n0 0 0\n"), {"mesh.off: line 1: ", "'4OFF'"}));
  EXPECT_EQ(message_of<InputError>([] { (void)OffFile::parse("", "empty.off"); }),
            "empty.off: no OFF keyword: the file is empty");
}

TEST(OffErrors, BinaryIsRefused) {
  EXPECT_EQ(error_of("OFF BINARY\n"), "mesh.off: line 1: binary OFF is not supported; only ASCII OFF is read");
}

TEST(OffErrors, MissingOrBadCounts) {
  EXPECT_EQ(error_of("OFF\n# nothing else\n"),
            "mesh.off: line 2: the file ends before the counts 'vertices faces edges'");
  EXPECT_TRUE(contains_all(error_of("OFF\n3 1\n"), {"mesh.off: line 2: ", "expected the counts"}));
  EXPECT_TRUE(contains_all(error_of("OFF -3 1 0\n"), {"mesh.off: line 1: ", "expected the counts"}));
  EXPECT_TRUE(contains_all(error_of("OFF\n3 1 0 9\n"), {"mesh.off: line 2: ", "expected the counts"}));
}

TEST(OffErrors, FewerVerticesThanAnnounced) {
  EXPECT_EQ(error_of("OFF\n3 0 0\n0 0 0\n1 0 0\n"),
            "mesh.off: line 4: the file ends after 2 of the 3 vertices the counts announce");
}

// The counts cannot tell a last face cut short ("3 1 3 2" to "3 1 3") from a complete one,
// so a complete file ends with a line break (a last line of blanks or a comment needs none).
TEST(OffErrors, TheLastLineMustEndWithALineBreak) {
  EXPECT_EQ(error_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2"),
            "mesh.off: line 6: the last line does not end with a line break: the file may have been cut "
            "short (a complete file ends with one)");
  EXPECT_EQ(parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# end").polygons().size(), 1u);
  EXPECT_EQ(parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\r").polygons().size(), 1u);  // a lone \r ends a line
}

TEST(OffErrors, FewerFacesThanAnnounced) {
  EXPECT_EQ(error_of("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n"),
            "mesh.off: line 7: the file ends after 1 of the 2 faces the counts announce");
}

TEST(OffErrors, NotANumber) {
  EXPECT_EQ(error_of("OFF\n2 0 0\n0 0 0\n1 x 0\n"), "mesh.off: line 4: 'x' is not a number");
  EXPECT_EQ(error_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 red\n"), "mesh.off: line 6: 'red' is not a number");
}

TEST(OffErrors, VertexLineOfTheWrongCount) {
  EXPECT_TRUE(contains_all(error_of("OFF\n1 0 0\n0 0 0 1\n"), {"mesh.off: line 3: ", "4 numbers", "x y z (3)"}));
  EXPECT_TRUE(contains_all(error_of("COFF\n1 0 0\n0 0 0 1 1\n"), {"mesh.off: line 3: ", "r g b [a] (6 or 7)"}));
  EXPECT_EQ(error_of("COFF\n2 0 0\n0 0 0 1 1 1\n0 0 0 1 1 1 1\n"), "mesh.off: line 4: 7 numbers, but line 3 has 6");
}

TEST(OffErrors, FaceIndexOutOfRange) {
  EXPECT_EQ(error_of("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n"),
            "mesh.off: line 7: face 1 refers to vertex 3; the file has 3 vertices");
  EXPECT_EQ(error_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
            "mesh.off: line 6: face 0 refers to vertex -1; the file has 3 vertices");
  EXPECT_EQ(error_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n"),
            "mesh.off: line 6: face 0 refers to vertex 1.5; the file has 3 vertices");
}

TEST(OffErrors, FaceOfFewerThanThreeCorners) {
  EXPECT_TRUE(contains_all(error_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
                           {"mesh.off: line 6: ", "face 0 has '2' corners", "at least 3"}));
}

TEST(OffErrors, FaceWithFewerIndicesThanItSays) {
  EXPECT_EQ(error_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n"),
            "mesh.off: line 6: face 0 says 4 corners but lists 3 indices");
  EXPECT_TRUE(contains_all(error_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 1 1 1 1 1\n"),
                           {"mesh.off: line 6: ", "5 numbers after its 3 indices"}));
}

TEST(OffErrors, LinesAfterTheLastFace) {
  EXPECT_EQ(error_of("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 1 0\n"),
            "mesh.off: line 7: a line after the last of the 1 faces the counts announce");
}

TEST(OffErrors, UnreadableFile) {
  EXPECT_TRUE(
      contains_all(missing_file_message<OffFile>("off_unreadable", "missing.off"), {"missing.off: cannot open"}));
}

}  // namespace
}  // namespace probedeform::io
