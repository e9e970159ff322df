#include "io/obj.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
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

// Everything an OBJ file from a modeller holds: comments, mtllib, objects, groups,
// smoothing, materials, vt, vn, a quad, negative (relative) indices, a line and a point
// element, trailing spaces and tabs, CRLF and LF mixed, numbers spelled oddly (1.0, 1e0,
// +0.5), and no line break at the end.
const std::string cube_obj =
    "# made by hand for obj_test\r\n"
    "mtllib cube.mtl\r\n"
    "o cube\n"
    "v 0 0 0   \n"
    "v 1.0 0 0\r\n"
    "v  1\t1 0\n"
    "v 0 1 0 # the fourth\n"
    "v +0.5 0.5 1e0\n"
    "vt 0 0\n"
    "vt 1 0\n"
    "vt 1 1\n"
    "vn 0 0 -1\n"
    "vn 0 0 1.0\n"
    "vn 1 0 0\n"
    "\n"
    "g bottom\n"
    "usemtl red\n"
    "s off\n"
    "f 1/1/1 2/2/1 3/3/1 4/1/1\t\n"
    "g top side\n"
    "usemtl blue\n"
    "s 1\n"
    "f -4//2 -3//2 -1//2\n"
    "f 3//2 4//2 5//2\n"
    "l 1 5\n"
    "p 3\n"
    "# the end";

ObjFile parse(const std::string& text, const std::string& name = "cube.obj") { return ObjFile::parse(text, name); }

TEST(Obj, ReadsVerticesAndAttributes) {
  const auto file = parse(cube_obj);
  EXPECT_EQ(file.format(), FileFormat::Obj);
  EXPECT_EQ(file.point_count(), 5u);
  EXPECT_FALSE(file.has_colours());
  ASSERT_EQ(file.attributes().size(), 3u);
  EXPECT_EQ(file.attributes()[0].name, "x");
  EXPECT_EQ(file.attributes()[2].type, ScalarType::Float64);
  EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{0, 1, 1, 0, 0.5}));
  EXPECT_EQ(file.read_scalar("y"), (std::vector<double>{0, 0, 1, 1, 0.5}));
  // "0 # the fourth": the comment is not a number.
  EXPECT_EQ(file.read_scalar("z"), (std::vector<double>{0, 0, 0, 0, 1}));
  EXPECT_EQ(file.describe(), "obj");
}

// The quad stays a quad; -4 on the line after 5 v lines is vertex 2 (index 1), -1 is
// vertex 5 (index 4).
TEST(Obj, FacesArePolygonsInFileOrder) {
  const Polygons polygons = parse(cube_obj).polygons();
  ASSERT_EQ(polygons.size(), 3u);
  EXPECT_EQ(polygons.offsets, (std::vector<std::size_t>{0, 4, 7, 10}));
  EXPECT_EQ(polygons.indices, (std::vector<std::uint32_t>{0, 1, 2, 3, 1, 2, 4, 2, 3, 4}));
}

// vn 1 is first used by the first corner of face 0 (vertex 0); vn 2 by the first corner
// of face 1 (vertex 1), although faces 1 and 2 use it with vertices 2, 3 and 4 too; vn 3
// by no face.
TEST(Obj, IndexedNormalsAreHostedByTheirFirstCorner) {
  const auto normals = parse(cube_obj).indexed_normals();
  EXPECT_EQ(normals.xyz, (std::vector<double>{0, 0, -1, 0, 0, 1, 1, 0, 0}));
  EXPECT_EQ(normals.host, (std::vector<std::uint32_t>{0, 1, PointFile::kNoHost}));
}

TEST(Obj, UntouchedFileSavesByteForByte) {
  const auto file = load_and_expect_saved_unchanged<ObjFile>("obj_round_trip", "cube.obj", cube_obj);
  // Values written back unchanged (same bits) keep their spelling: "1.0", "+0.5", "1e0".
  auto same = file;
  same.write_scalar("x", same.read_scalar("x"));
  same.write_scalar("z", same.read_scalar("z"));
  same.write_indexed_normals(same.indexed_normals().xyz);
  EXPECT_EQ(same.serialize(), cube_obj);
}

TEST(Obj, ChangingOneNumberChangesOnlyItsToken) {
  auto file = parse(cube_obj);
  std::vector<double> x = file.read_scalar("x");
  x[1] = 2.5;   // "v 1.0 0 0"
  x[2] = 0.1;   // "v  1\t1 0": the tab and the double space stay
  x[3] = -0.0;  // "v 0 1 0 # the fourth": -0 differs from 0 by its bits
  file.write_scalar("x", x);
  std::string expected = cube_obj;
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = expected.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    expected.replace(at, from.size(), to);
  };
  replace("v 1.0 0 0\r\n", "v 2.5 0 0\r\n");
  replace("v  1\t1 0\n", "v  0.1\t1 0\n");
  replace("v 0 1 0 # the fourth\n", "v -0 1 0 # the fourth\n");
  EXPECT_EQ(file.serialize(), expected);
  EXPECT_EQ(parse(file.serialize()).read_scalar("x"), x);
}

TEST(Obj, WrittenNormalsReplaceOnlyTheirVnTokens) {
  auto file = parse(cube_obj);
  auto normals = file.indexed_normals().xyz;
  normals[5] = 0.75;  // vn 2's z, spelled "1.0"
  file.write_indexed_normals(normals);
  std::string expected = cube_obj;
  expected.replace(expected.find("vn 0 0 1.0\n"), 11, "vn 0 0 0.75\n");
  EXPECT_EQ(file.serialize(), expected);
  EXPECT_THROW(file.write_indexed_normals(std::vector<double>(8)), std::invalid_argument);
}

// The shortest text that reads back to the same double, whatever the value.
TEST(Obj, ChangedNumbersRoundTripExactly) {
  auto file = parse("v 0 0 0\nv 0 0 0\n");
  const std::vector<double> z{0.1 + 0.2, std::numeric_limits<double>::denorm_min()};
  file.write_scalar("z", z);
  EXPECT_EQ(file.serialize(), "v 0 0 0.30000000000000004\nv 0 0 5e-324\n");
  EXPECT_EQ(parse(file.serialize()).read_scalar("z"), z);
}

// Vertex colours: r g b when some v line has them; the others read 1 1 1 (tinyobjloader's
// default) and get colour tokens only when their colour changes.
TEST(Obj, VertexColours) {
  const std::string text = "v 0 0 0 1 0.5 0\nv 1 0 0\nv 0 1 0 0 0 1\n";
  auto file = parse(text);
  EXPECT_TRUE(file.has_colours());
  ASSERT_EQ(file.attributes().size(), 6u);
  EXPECT_EQ(file.attributes()[3].name, "r");
  EXPECT_EQ(file.read_scalar("r"), (std::vector<double>{1, 1, 0}));
  EXPECT_EQ(file.read_scalar("g"), (std::vector<double>{0.5, 1, 0}));
  EXPECT_EQ(file.read_scalar("b"), (std::vector<double>{0, 1, 1}));
  file.write_scalar("g", std::vector<double>{0.25, 1, 0});
  EXPECT_EQ(file.serialize(), "v 0 0 0 1 0.25 0\nv 1 0 0\nv 0 1 0 0 0 1\n");
  file.write_scalar("b", std::vector<double>{0, 0.5, 1});
  EXPECT_EQ(file.serialize(), "v 0 0 0 1 0.25 0\nv 1 0 0 1 1 0.5\nv 0 1 0 0 0 1\n");
  EXPECT_EQ(parse(file.serialize()).read_scalar("b"), (std::vector<double>{0, 0.5, 1}));
}

// A w is text: not an attribute, kept when x changes.
TEST(Obj, WIsKeptAsText) {
  auto file = parse("v 1 2 3 0.5\nv 4 5 6\n");
  EXPECT_FALSE(file.has_colours());
  EXPECT_EQ(file.attributes().size(), 3u);
  file.write_scalar("x", std::vector<double>{7, 4});
  EXPECT_EQ(file.serialize(), "v 7 2 3 0.5\nv 4 5 6\n");
  EXPECT_TRUE(
      contains_all(message_of<InputError>([&] { (void)file.read_scalar("r"); }), {"cube.obj: ", "'r'", "x y z"}));
  EXPECT_THROW(file.write_scalar("x", std::vector<double>(3)), std::invalid_argument);
}

// tinyobjloader counts a face's corners in an unsigned char; ours come from the text.
TEST(Obj, PolygonsOfMoreThan255Corners) {
  std::string text;
  for (int k = 0; k < 300; ++k) text += "v 0 0 " + std::to_string(k) + "\n";
  text += "f";
  for (int k = 1; k <= 300; ++k) text.append(" ").append(std::to_string(k));
  text += "\nf 1 2 3\n";
  const Polygons polygons = parse(text).polygons();
  ASSERT_EQ(polygons.size(), 2u);
  EXPECT_EQ(polygons.corners(0), 300u);
  EXPECT_EQ(polygons.indices[299], 299u);
  EXPECT_EQ(polygons.indices[300], 0u);
}

// A lone \r ends a line for tinyobjloader; it must for us too, or faces and lines would
// not match.
TEST(Obj, OldMacLineBreaks) {
  const std::string text = "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r";
  auto file = parse(text);
  EXPECT_EQ(file.point_count(), 3u);
  EXPECT_EQ(file.polygons().size(), 1u);
  EXPECT_EQ(file.serialize(), text);
  file.write_scalar("y", std::vector<double>{0, 2, 1});
  EXPECT_EQ(file.serialize(), "v 0 0 0\rv 1 2 0\rv 0 1 0\rf 1 2 3\r");
}

TEST(Obj, RangesAgreeWithTheWholeFileCalls) {
  auto file = parse(cube_obj);
  std::vector<double> middle(3);
  file.read_scalar_range("y", 1, middle);
  EXPECT_EQ(middle, (std::vector<double>{0, 1, 1}));
  file.write_scalar_range("y", 3, std::vector<double>{8, 9});
  EXPECT_EQ(file.read_scalar("y"), (std::vector<double>{0, 0, 1, 8, 9}));
  EXPECT_THROW(file.read_scalar_range("y", 4, middle), std::out_of_range);
  EXPECT_THROW(file.write_scalar_range("y", 5, std::vector<double>(1)), std::out_of_range);
}

TEST(Obj, ExtraContentNamesWhatIsKept) {
  const auto extra = parse(cube_obj).extra_content();
  const std::vector<std::string> expected{"texture coordinates (vt): 3",
                                          "objects (o): 1",
                                          "groups (g): 2: bottom, top side",
                                          "mtllib cube.mtl (kept, not read)",
                                          "materials (usemtl): 2: red, blue",
                                          "lines (l): 1",
                                          "points (p): 1"};
  EXPECT_EQ(extra, expected);
}

TEST(Obj, CloneIsIndependent) {
  auto file = parse(cube_obj);
  const auto copy = file.clone();
  file.write_scalar("x", std::vector<double>(5, 3.0));
  EXPECT_EQ(copy->format(), FileFormat::Obj);
  EXPECT_EQ(copy->read_scalar("x"), (std::vector<double>{0, 1, 1, 0, 0.5}));
  EXPECT_EQ(copy->polygons().indices, file.polygons().indices);
}

// ----------------------------------------------------------------------------------------
// Errors: one line, naming the file and the line.

std::string error_of(const std::string& text) {
  return message_of<InputError>([&] { (void)parse(text, "mesh.obj"); });
}

TEST(ObjErrors, NotANumberInAVLine) {
  EXPECT_EQ(error_of("v 0 0 0\nv 1 abc 3\n"), "mesh.obj: line 2: 'abc' is not a number");
  EXPECT_EQ(error_of("v 0 0 1e999\n"), "mesh.obj: line 1: '1e999' is out of range for a double");
  EXPECT_EQ(error_of("v 0 0 0 x\n"), "mesh.obj: line 1: 'x' is not a number");
}

TEST(ObjErrors, VLineOfTheWrongCount) {
  EXPECT_TRUE(contains_all(error_of("# two\nv 1 2\n"), {"mesh.obj: line 2: ", "a v line of 2 numbers"}));
  EXPECT_TRUE(contains_all(error_of("v 1 2 3 4 5\n"), {"mesh.obj: line 1: ", "5 numbers"}));
  EXPECT_TRUE(contains_all(error_of("v 1 2 3 4 5 6 7\n"), {"mesh.obj: line 1: ", "7 numbers"}));
}

TEST(ObjErrors, BadVnLine) {
  EXPECT_TRUE(contains_all(error_of("v 0 0 0\n\nvn 0 1\n"), {"mesh.obj: line 3: ", "a vn line of 2 numbers"}));
  EXPECT_EQ(error_of("vn 0 1 z\n"), "mesh.obj: line 1: 'z' is not a number");
}

TEST(ObjErrors, FaceIndexPastTheLastVertex) {
  EXPECT_EQ(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
            "mesh.obj: line 4: face corner '9' names vertex 9, but the file has 3 vertices");
}

TEST(ObjErrors, RelativeIndexBeforeTheFirstVertex) {
  EXPECT_EQ(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\nv 0 0 1\n"),
            "mesh.obj: line 4: face corner '-4' names a vertex before the first (3 v lines above this line)");
}

TEST(ObjErrors, NormalIndexOutOfRange) {
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n";
  EXPECT_EQ(error_of(vertices + "f 1//1 2//2 3//1\n"),
            "mesh.obj: line 5: face corner '2//2' names normal 2, but the file has 1 normals");
  // -2 with one normal above resolves to -1, which tinyobjloader also uses for "none".
  EXPECT_EQ(error_of(vertices + "f 1//1 2//-2 3//1\n"),
            "mesh.obj: line 5: face corner '2//-2' names a normal before the first (1 vn lines above this line)");
}

// tinyobjloader reads indices with atoi: 4294967297 wrapped to 1 and named the first
// vertex, 1.5 read as 1. Indices are read as whole numbers of any size, and checked.
TEST(ObjErrors, IndicesPastTheIntRangeDoNotWrap) {
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n";
  EXPECT_EQ(error_of(vertices + "f 1 2 4294967297\n"),
            "mesh.obj: line 5: face corner '4294967297' names vertex 4294967297, but the file has 3 vertices");
  EXPECT_EQ(error_of(vertices + "f 1 -4294967295 3\n"),
            "mesh.obj: line 5: face corner '-4294967295' names a vertex before the first (3 v lines above this line)");
  EXPECT_EQ(error_of(vertices + "f 1 2 99999999999999999999999\n"),
            "mesh.obj: line 5: face corner '99999999999999999999999' names vertex 9223372036854775807, but the "
            "file has 3 vertices");
  EXPECT_EQ(error_of(vertices + "f 1//1 2//4294967297 3//1\n"),
            "mesh.obj: line 5: face corner '2//4294967297' names normal 4294967297, but the file has 1 normals");
  EXPECT_EQ(error_of(vertices + "f 1 2.5 3\n"),
            "mesh.obj: line 5: face corner '2.5' has a vertex index that is not a whole number");
  EXPECT_EQ(error_of(vertices + "f 1 2/1/1x 3\n"),
            "mesh.obj: line 5: face corner '2/1/1x' has a normal index that is not a whole number");
  // In range, every spelling reads as before.
  const auto file = parse(vertices + "vt 0 0\nf 1/1/1 +2//1 -1/1\n");
  EXPECT_EQ(file.polygons().indices, (std::vector<std::uint32_t>{0, 1, 2}));
}

TEST(ObjErrors, FaceOfFewerThanThreeCorners) {
  EXPECT_TRUE(
      contains_all(error_of("v 0 0 0\nv 1 0 0\nf 1 2\n"), {"mesh.obj: line 3: ", "a face of 2 corners", "at least 3"}));
}

TEST(ObjErrors, ZeroIndexIsTinyobjloadersError) {
  EXPECT_TRUE(contains_all(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"), {"mesh.obj: ", "`f'", "line 4"}));
}

TEST(ObjErrors, WAndColoursMixed) {
  EXPECT_EQ(error_of("v 0 0 0 1\nv 0 0 0\nv 1 0 0 1 0 0\n"),
            "mesh.obj: line 3: line 1 has x y z w and line 3 has x y z r g b; a file cannot mix the two "
            "(they read alike)");
}

// Without counts, a cut between lines is a smaller valid mesh, but a cut inside the last
// line ("f 12 13 14" to "f 12 13 1") would still read: a complete file ends with a line
// break. A file without vertices is more likely a failed write than a mesh of none.
TEST(ObjErrors, TheLastLineMustEndWithALineBreak) {
  EXPECT_EQ(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3"),
            "mesh.obj: line 4: the last line does not end with a line break: the file may have been cut "
            "short (a complete file ends with one)");
  EXPECT_EQ(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n# end").polygons().size(), 1u);
  EXPECT_EQ(parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\r").polygons().size(), 1u);
}

TEST(ObjErrors, AFileWithoutVerticesIsAnError) {
  for (const char* text : {"", "# nothing\n", "g empty\nmtllib a.mtl\n"}) {
    EXPECT_EQ(error_of(text), "mesh.obj: no vertices: an OBJ file holds a v line per vertex") << text;
  }
}

TEST(ObjErrors, NulByte) {
  std::string text = "v 0 0 0\nv 1 0";
  text += '\0';
  text += " 0\n";
  EXPECT_EQ(error_of(text), "mesh.obj: line 2: a NUL byte: an OBJ file is text");
}

TEST(ObjErrors, UnreadableFile) {
  EXPECT_TRUE(
      contains_all(missing_file_message<ObjFile>("obj_unreadable", "missing.obj"), {"missing.obj: cannot open"}));
}

}  // namespace
}  // namespace probedeform::io
