// Text formats written back after a still deformation: a number whose value is unchanged,
// bit for bit, keeps its text (0.44719999999999999 is not shortened to 0.4472, 0.340472
// not lengthened, -0.0000000000 keeps its sign and zeros), every other byte of its line
// too; only a number whose bits changed gets new text, and only its line changes.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "io/column.hpp"
#include "io/off.hpp"
#include "io/ply.hpp"
#include "io/test_support.hpp"
#include "io/xyz.hpp"

namespace probedeform::io {
namespace {

using test_support::load_and_expect_saved_unchanged;
using test_support::read_file;
using test_support::scratch_folder;
using test_support::to_bytes;
using test_support::to_text;
using test_support::write_file;

// `values` with values[at] replaced by `value`.
std::vector<double> with(std::vector<double> values, std::size_t at, double value) {
  values.at(at) = value;
  return values;
}

// ----------------------------------------------------------------------------------------
// XYZ

const std::string xyz_text =
    "# scanned by hand\n"
    "0.44719999999999999  0.340472\t-0.0000000000\n"
    "\n"
    "  1e-7 3 -0\r\n"
    "# between points\n"
    "+2.50 1E2 0.1\n";

TEST(StillText, XyzSavedUnchangedIsTheInputByteForByte) {
  const auto file = load_and_expect_saved_unchanged<XyzFile>("still_xyz", "in.xyz", xyz_text);
  EXPECT_TRUE(test_support::same_bits(file.read_scalar("z")[0], -0.0));
}

TEST(StillText, XyzRewritesOnlyTheNumbersThatChanged) {
  auto file = XyzFile::parse(to_bytes(xyz_text), "in.xyz");
  // The same values written back (0.4472 is the double 0.44719999999999999 reads to):
  // nothing changes.
  file.write_scalar("x", std::vector<double>{0.4472, 1e-7, 2.5});
  EXPECT_EQ(file.serialize(), xyz_text);
  // One point moved: only its changed numbers, on its line, get new text.
  file.write_scalar("x", std::vector<double>{0.4472, 0.25, 2.5});
  file.write_scalar("z", std::vector<double>{-0.0, -0.0, 0.5});
  EXPECT_EQ(file.serialize(),
            "# scanned by hand\n"
            "0.44719999999999999  0.340472\t-0.0000000000\n"
            "\n"
            "  0.25 3 -0\r\n"
            "# between points\n"
            "+2.50 1E2 0.5\n");
  // -0 to +0 is a change of bits (they compare equal as doubles).
  file.write_scalar("z", std::vector<double>{0.0, -0.0, 0.1});
  EXPECT_EQ(file.serialize(),
            "# scanned by hand\n"
            "0.44719999999999999  0.340472\t0\n"
            "\n"
            "  0.25 3 -0\r\n"
            "# between points\n"
            "+2.50 1E2 0.1\n");
}

TEST(StillText, XyzBuiltFromValuesIsOneLinePerPoint) {
  const XyzFile file(std::vector<double>{0.5, -0.0, 3, 1e-7, 2, 1});
  EXPECT_EQ(file.serialize(), "0.5 -0 3\n1e-07 2 1\n");
}

// ----------------------------------------------------------------------------------------
// OFF

const std::string off_text =
    "OFF\n"
    "# odd spacing and comments\n"
    "4  1 0\n"
    "0.44719999999999999 0.340472 -0.0000000000\n"
    "1e-7   3 0#red\n"
    "1 -1 0 # tail\n"
    "\t0 0 1\n"
    "4 0 1 2 3#face\n";

TEST(StillText, OffCommentRightAfterANumberEndsTheLine) {
  const auto file = OffFile::parse(off_text, "in.off");
  EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{0.4472, 1e-7, 1, 0}));
  EXPECT_EQ(file.read_scalar("z"), (std::vector<double>{-0.0, 0, 0, 1}));
  EXPECT_EQ(file.polygons().indices, (std::vector<std::uint32_t>{0, 1, 2, 3}));
  // The line from a real file: a COFF vertex with its colour, then the comment.
  const auto coloured = OffFile::parse("COFF\n1 0 0\n1 -1 0 0.9 0 0#red\n", "coloured.off");
  EXPECT_EQ(coloured.colour_components(), 3u);
  EXPECT_EQ(coloured.read_scalar("r"), (std::vector<double>{0.9}));
  EXPECT_EQ(coloured.read_scalar("b"), (std::vector<double>{0}));
  EXPECT_EQ(coloured.serialize(), "COFF\n1 0 0\n1 -1 0 0.9 0 0#red\n");
}

TEST(StillText, OffSavedUnchangedIsTheInputByteForByte) {
  const auto file = load_and_expect_saved_unchanged<OffFile>("still_off", "in.off", off_text);
  EXPECT_TRUE(test_support::same_bits(file.read_scalar("z")[0], -0.0));
}

TEST(StillText, OffRewritesOnlyTheNumbersThatChanged) {
  auto file = OffFile::parse(off_text, "in.off");
  const auto y = file.read_scalar("y");
  file.write_scalar("y", with(y, 1, -3.5));
  file.write_scalar("z", with(file.read_scalar("z"), 0, 0.0));
  EXPECT_EQ(file.serialize(),
            "OFF\n"
            "# odd spacing and comments\n"
            "4  1 0\n"
            "0.44719999999999999 0.340472 0\n"
            "1e-7   -3.5 0#red\n"
            "1 -1 0 # tail\n"
            "\t0 0 1\n"
            "4 0 1 2 3#face\n");
}

// ----------------------------------------------------------------------------------------
// ASCII PLY

const std::string ply_header =
    "ply\n"
    "format ascii 1.0\n"
    "comment odd spacing\n"
    "element vertex 3\n"
    "property double x\nproperty double y\nproperty double z\n"
    "property float s\n"
    "element face 1\n"
    "property list uchar int vertex_indices\n"
    "end_header\n";
const std::string ply_text = ply_header +
                             "0.44719999999999999  0.340472 -0.0000000000 1e-7\n"
                             "3\t-0 +2 0.1\r\n"
                             " 1 2 3   4\n"
                             "3 0 1 2\n";

TEST(StillText, AsciiPlySavedUnchangedIsTheInputByteForByte) {
  const auto path = scratch_folder("still_ply") / "in.ply";
  write_file(path, to_bytes(ply_text));
  const auto file = PlyFile::load(path);
  EXPECT_EQ(to_text(file.serialize()), ply_text);
  file.save(path.parent_path() / "saved.ply");
  EXPECT_EQ(to_text(read_file(path.parent_path() / "saved.ply")), ply_text);
}

TEST(StillText, AsciiPlyRewritesOnlyTheNumbersThatChanged) {
  auto file = PlyFile::parse(to_bytes(ply_text), "in.ply");
  // The float column given back the double of its float: the same bits, kept.
  file.write_scalar("s", file.read_scalar("s"));
  file.write_scalar("x", std::vector<double>{0.4472, 0.5, 1});
  file.write_scalar("y", std::vector<double>{0.340472, 0.0, 2});
  EXPECT_EQ(to_text(file.serialize()), ply_header +
                                           "0.44719999999999999  0.340472 -0.0000000000 1e-7\n"
                                           "0.5\t0 +2 0.1\r\n"
                                           " 1 2 3   4\n"
                                           "3 0 1 2\n");
}

TEST(StillText, AsciiPlyOfAnotherStructureIsWrittenAfresh) {
  // A new property: the text as read no longer fits, every row is written anew.
  auto file = PlyFile::parse(to_bytes(ply_text), "in.ply");
  file.find_element("vertex")->add_property("w", Column(std::vector<float>{0.5f, 0.5f, 0.5f}));
  const std::string out = to_text(file.serialize());
  EXPECT_NE(out.find("end_header\n0.4472 0.340472 -0 1e-07 0.5\n3 -0 2 0.1 0.5\n1 2 3 4 0.5\n3 0 1 2\n"),
            std::string::npos)
      << out;
}

}  // namespace
}  // namespace probedeform::io
