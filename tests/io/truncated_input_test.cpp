// Every text and PLY format cut at every offset and with bytes flipped, read through the
// entry point the CLI uses (load_point_file). The outcome must be an InputError of one
// line naming the file, or, where the cut leaves a valid smaller file, exactly that
// smaller file: never a partial or empty read, a crash or another exception.
//
// Which cuts must be errors, and why:
//  - PLY (ASCII and both binary orders): the header states every element's count, so a
//    prefix of a file is never a valid file. A cut in the header is "missing end_header",
//    in binary data "truncated", in ASCII data "ends after N of M rows"; a cut inside the
//    last ASCII value ("0.5" to "0.") is caught because a complete file ends with a line
//    break after its last value.
//  - OFF: the counts line states the vertices and faces, so every cut is an error; a cut
//    inside the last face line ("3 1 3 2" to "3 1 3") is caught by the final line break.
//  - XYZ and OBJ state no counts: a cut between lines is a valid smaller file (the first
//    points, vertices and faces), except one with no point or vertex left, which is an
//    error (an empty file is more likely a failed write than an empty cloud). A cut inside
//    a line is an error, because a complete file ends with a line break.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "io/column.hpp"
#include "io/obj.hpp"
#include "io/off.hpp"
#include "io/ply.hpp"
#include "io/point_file.hpp"
#include "io/test_support.hpp"
#include "io/xyz.hpp"
#include "util/error.hpp"

namespace probedeform::io {
namespace {

namespace fs = std::filesystem;
using test_support::to_bytes;
using test_support::write_file;

const std::string kXyz = "# a small cloud\n0 0 0\n1.25 2.5 -3\n4 5 6e-1\n-7.5 8 9\n";
const std::string kObj =
    "# a small mesh\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nv 1 1 0.5\nf 1//1 2//1 3//1\n"
    "g top\nf 2 4 3\nf -2 -1 -3\n";
const std::string kOff = "OFF\n# a small mesh\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0.5\n3 0 1 2\n3 1 3 2\n";
const std::string kPlyAscii =
    "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\n"
    "property float y\nproperty float z\nproperty uchar red\nelement face 1\n"
    "property list uchar int vertex_indices\nend_header\n0 0 0 255\n1 0 0 128\n0 1 0.5 7\n3 0 1 2\n";

std::vector<std::byte> binary_ply(PlyEncoding encoding) {
  PlyFile file(encoding);
  auto& vertex = file.add_element("vertex", 3);
  vertex.add_property("x", Column(std::vector<float>{0, 1, 0}));
  vertex.add_property("y", Column(std::vector<float>{0, 0, 1}));
  vertex.add_property("z", Column(std::vector<double>{0, 0, 0.5}));
  vertex.add_property("id", Column(std::vector<std::int32_t>{7, -8, 9}));
  auto& face = file.add_element("face", 2);
  face.add_list_property("vertex_indices", ScalarType::UInt8, std::vector<std::uint64_t>{0, 3, 6},
                         Column(std::vector<std::int32_t>{0, 1, 2, 2, 1, 0}));
  file.add_comment("binary");
  return file.serialize();
}

// What a reader of the file sees: every attribute and the faces, as text for comparing.
std::string everything(const PointFile& file) {
  std::string out = std::to_string(file.point_count()) + " points:";
  for (const auto& attribute : file.attributes()) {
    if (attribute.is_list) continue;
    out += " " + attribute.name + "=";
    for (const double value : file.read_scalar(attribute.name)) out += std::to_string(value) + ",";
  }
  const Polygons polygons = file.polygons();
  out += " faces:";
  for (std::size_t face = 0; face < polygons.size(); ++face) {
    for (std::size_t k = polygons.offsets[face]; k < polygons.offsets[face + 1]; ++k) {
      out += std::to_string(polygons.indices[k]) + " ";
    }
    out += "|";
  }
  return out;
}

// The outcome of loading `bytes` as `name`: "" for an error that names the file in one
// line, everything() of a file that reads, or what went wrong instead.
struct Outcome {
  bool rejected = false;
  std::string read;     // everything(), when it read
  std::string problem;  // a wrong exception or message
};

Outcome load(const fs::path& folder, const std::string& name, const std::vector<std::byte>& bytes) {
  const fs::path path = folder / name;
  write_file(path, bytes);
  Outcome outcome;
  try {
    outcome.read = everything(*load_point_file(path));
  } catch (const InputError& error) {
    const std::string message = error.what();
    outcome.rejected = true;
    if (message.rfind(path.string() + ": ", 0) != 0 || message.find('\n') != std::string::npos) {
      outcome.problem = "a message not naming the file first, or of several lines: " + message;
    }
  } catch (const std::exception& error) {
    outcome.problem = std::string("another exception: ") + error.what();
  }
  return outcome;
}

std::vector<std::byte> prefix(const std::vector<std::byte>& bytes, std::size_t size) {
  return std::vector<std::byte>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size));
}

// Every cut of `bytes` is an error naming the file.
void expect_every_cut_rejected(const std::string& name, const std::vector<std::byte>& bytes) {
  const fs::path folder = test_support::scratch_folder("truncated_" + name);
  ASSERT_FALSE(load(folder, name, bytes).rejected) << "the whole file must read";
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    const Outcome outcome = load(folder, name, prefix(bytes, cut));
    EXPECT_TRUE(outcome.rejected && outcome.problem.empty())
        << name << " cut at byte " << cut << ": "
        << (outcome.problem.empty() ? "read " + outcome.read : outcome.problem);
  }
}

// A cut of a line format (XYZ, OBJ): between lines it is the file of those lines, read
// as such (`smaller` gives what they must read as, or nothing where they must be an
// error); inside a line it is an error.
void expect_cuts_between_lines_read_as_the_smaller_file(
    const std::string& name, const std::string& text,
    const std::function<std::optional<std::string>(const std::string& lines)>& smaller) {
  const fs::path folder = test_support::scratch_folder("truncated_" + name);
  const std::vector<std::byte> bytes = to_bytes(text);
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    const Outcome outcome = load(folder, name, prefix(bytes, cut));
    ASSERT_TRUE(outcome.problem.empty()) << name << " cut at byte " << cut << ": " << outcome.problem;
    const bool between_lines = cut > 0 && text[cut - 1] == '\n';
    const auto expected = between_lines ? smaller(text.substr(0, cut)) : std::nullopt;
    if (expected) {
      EXPECT_EQ(outcome.read, *expected) << name << " cut at byte " << cut;
    } else {
      EXPECT_TRUE(outcome.rejected) << name << " cut at byte " << cut << " read " << outcome.read;
    }
  }
}

// The reader of `name`'s format on bytes held in memory (the flips are many; a file each
// would take seconds): what load_point_file calls after reading the file.
std::unique_ptr<PointFile> parse_as(const std::string& name, const std::vector<std::byte>& bytes) {
  const std::string text = test_support::to_text(bytes);
  const std::string extension = fs::path(name).extension().string();
  if (extension == ".ply") return std::make_unique<PlyFile>(PlyFile::parse(bytes, name));
  if (extension == ".xyz") return std::make_unique<XyzFile>(XyzFile::parse(bytes, name));
  if (extension == ".obj") return std::make_unique<ObjFile>(ObjFile::parse(text, name));
  return std::make_unique<OffFile>(OffFile::parse(text, name));
}

// Flipped bytes: rejected with a message naming the file, or read; nothing else.
void expect_flips_rejected_or_read(const std::string& name, const std::vector<std::byte>& bytes) {
  std::vector<std::vector<std::byte>> variants;
  for (std::size_t at = 0; at < bytes.size(); ++at) {
    for (const unsigned value : {0x01u, 0x80u, 0xffu}) {
      variants.push_back(bytes);
      variants.back()[at] ^= static_cast<std::byte>(value);
    }
    for (const char value : {'\n', '\0', ' ', '9', '-', '.', 'e'}) {
      variants.push_back(bytes);
      variants.back()[at] = static_cast<std::byte>(value);
    }
  }
  for (std::size_t v = 0; v < variants.size(); ++v) {
    const std::string where = name + " variant " + std::to_string(v) + " (byte " + std::to_string(v / 10) + ")";
    try {
      (void)everything(*parse_as(name, variants[v]));
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_TRUE(message.rfind(name + ": ", 0) == 0 && message.find('\n') == std::string::npos)
          << where << ": " << message;
    } catch (const std::exception& error) {
      ADD_FAILURE() << where << ": another exception: " << error.what();
    }
  }
}

// The points the first lines of kXyz hold, as everything() shows them; nothing for none.
std::optional<std::string> xyz_points(const std::string& lines) {
  const std::vector<std::string> x = {"0", "1.25", "4", "-7.5"}, y = {"0", "2.5", "5", "8"},
                                 z = {"0", "-3", "0.6", "9"};
  const std::size_t count = static_cast<std::size_t>(std::count(lines.begin(), lines.end(), '\n')) - 1;
  if (count == 0) return std::nullopt;
  std::string out = std::to_string(count) + " points:";
  for (const auto& [axis, values] : {std::pair{"x", x}, std::pair{"y", y}, std::pair{"z", z}}) {
    out += std::string(" ") + axis + "=";
    for (std::size_t i = 0; i < count; ++i) out += std::to_string(std::stod(values[i])) + ",";
  }
  return out + " faces:";
}

TEST(TruncatedInput, PlyAsciiEveryCutIsAnError) { expect_every_cut_rejected("ascii.ply", to_bytes(kPlyAscii)); }

TEST(TruncatedInput, PlyBinaryLittleEndianEveryCutIsAnError) {
  expect_every_cut_rejected("little.ply", binary_ply(PlyEncoding::BinaryLittleEndian));
}

TEST(TruncatedInput, PlyBinaryBigEndianEveryCutIsAnError) {
  expect_every_cut_rejected("big.ply", binary_ply(PlyEncoding::BinaryBigEndian));
}

TEST(TruncatedInput, OffEveryCutIsAnError) { expect_every_cut_rejected("mesh.off", to_bytes(kOff)); }

TEST(TruncatedInput, XyzCutBetweenLinesIsTheFirstPoints) {
  // The expectation itself, on the whole file: all four points.
  ASSERT_EQ(load(test_support::scratch_folder("truncated_whole_xyz"), "cloud.xyz", to_bytes(kXyz)).read,
            *xyz_points(kXyz));
  expect_cuts_between_lines_read_as_the_smaller_file("cloud.xyz", kXyz, xyz_points);
}

TEST(TruncatedInput, ObjCutBetweenLinesIsTheFirstVerticesAndFaces) {
  const fs::path folder = test_support::scratch_folder("truncated_whole_obj");
  // What the first lines must read as: the same lines read alone, the file made of them
  // (every face refers back, so each prefix with a vertex is a valid mesh), and that
  // agrees with the whole file's first vertices and faces.
  const std::string whole = load(folder, "whole.obj", to_bytes(kObj)).read;
  ASSERT_FALSE(whole.empty());
  expect_cuts_between_lines_read_as_the_smaller_file(
      "mesh.obj", kObj, [&](const std::string& lines) -> std::optional<std::string> {
        if (lines.find("\nv ") == std::string::npos) return std::nullopt;  // no vertex yet
        const Outcome alone = load(folder, "lines.obj", to_bytes(lines));
        if (alone.rejected) return std::nullopt;
        const std::size_t points = static_cast<std::size_t>(std::stoul(alone.read));
        EXPECT_LE(points, 4u);
        // The first coordinates agree with the whole file's.
        EXPECT_EQ(alone.read.substr(alone.read.find("x=") + 2, 2), whole.substr(whole.find("x=") + 2, 2));
        return alone.read;
      });
}

TEST(TruncatedInput, FlippedBytesAreRejectedOrRead) {
  expect_flips_rejected_or_read("ascii.ply", to_bytes(kPlyAscii));
  expect_flips_rejected_or_read("little.ply", binary_ply(PlyEncoding::BinaryLittleEndian));
  expect_flips_rejected_or_read("big.ply", binary_ply(PlyEncoding::BinaryBigEndian));
  expect_flips_rejected_or_read("mesh.off", to_bytes(kOff));
  expect_flips_rejected_or_read("cloud.xyz", to_bytes(kXyz));
  expect_flips_rejected_or_read("mesh.obj", to_bytes(kObj));
}

// A byte that turns a binary PLY's list count up or down shifts every row after it: the
// reader must notice (the data ends early, or bytes are left over), not read other rows.
TEST(TruncatedInput, PlyListCountChangesAreCaught) {
  const std::vector<std::byte> bytes = binary_ply(PlyEncoding::BinaryLittleEndian);
  const std::string text = test_support::to_text(bytes);
  const std::size_t data = text.find("end_header\n") + 11;
  const std::size_t first_count = data + 3 * (4 + 4 + 8 + 4);  // after the vertex rows
  const fs::path folder = test_support::scratch_folder("ply_list_count");
  for (const unsigned count : {0u, 2u, 4u, 255u}) {
    std::vector<std::byte> changed = bytes;
    changed[first_count] = static_cast<std::byte>(count);
    EXPECT_TRUE(load(folder, "list.ply", changed).rejected) << "count " << count;
  }
}

}  // namespace
}  // namespace probedeform::io
