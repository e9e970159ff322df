#include "io/point_file.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/ply.hpp"
#include "io/test_support.hpp"
#include "io/xyz.hpp"
#include "util/error.hpp"

namespace probedeform::io {
namespace {

using test_support::contains_all;
using test_support::message_of;
using test_support::to_bytes;

const std::string small_ply =
    "ply\nformat ascii 1.0\nelement vertex 2\n"
    "property float x\nproperty float y\nproperty float z\nproperty uchar mask\n"
    "property float nx\nproperty float ny\nproperty float nz\nend_header\n"
    "1 2 3 1 0 0 1\n4 5 6 0 1 0 0\n";

TEST(LoadPointFile, PicksTheReaderByExtensionAnyCase) {
  const auto folder = test_support::scratch_folder("load_by_extension");
  test_support::write_file(folder / "a.ply", to_bytes(small_ply));
  test_support::write_file(folder / "b.PLY", to_bytes(small_ply));
  test_support::write_file(folder / "c.xyz", to_bytes("1 2 3\n"));
  test_support::write_file(folder / "d.XyZ", to_bytes("1 2 3 0 0 1\n"));
  EXPECT_EQ(load_point_file(folder / "a.ply")->format(), FileFormat::Ply);
  EXPECT_EQ(load_point_file(folder / "b.PLY")->point_count(), 2u);
  EXPECT_EQ(load_point_file(folder / "c.xyz")->format(), FileFormat::Xyz);
  EXPECT_TRUE(load_point_file(folder / "d.XyZ")->has_attribute("nz"));
  test_support::write_file(folder / "e.obj", to_bytes("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
  test_support::write_file(folder / "f.OFF", to_bytes("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  const auto obj = load_point_file(folder / "e.obj");
  EXPECT_EQ(obj->format(), FileFormat::Obj);
  EXPECT_EQ(obj->polygons().size(), 1u);
  const auto off = load_point_file(folder / "f.OFF");
  EXPECT_EQ(off->format(), FileFormat::Off);
  EXPECT_EQ(off->polygons().indices, (std::vector<std::uint32_t>{0, 1, 2}));
  // A missing mesh is an IoError like any other file.
  EXPECT_THROW((void)load_point_file(folder / "missing.obj"), IoError);
}

// The defaults of the mesh calls, for formats without faces or indexed normals.
TEST(PointFileMesh, DefaultsForPointClouds) {
  XyzFile xyz(std::vector<double>{1, 2, 3});
  EXPECT_EQ(xyz.polygons().size(), 0u);
  EXPECT_TRUE(xyz.face_attributes().empty());
  EXPECT_EQ(message_of<InputError>([&] { (void)xyz.read_face_scalar("quality"); }),
            "face attribute 'quality': this file has no face attributes");
  const auto normals = xyz.indexed_normals();
  EXPECT_TRUE(normals.xyz.empty() && normals.host.empty());
  xyz.write_indexed_normals({});  // no normals, and none written: fine
  EXPECT_THROW(xyz.write_indexed_normals(std::vector<double>{0, 0, 1}), std::invalid_argument);
}

TEST(LoadPointFile, RefusesWhatItCannotRead) {
  const auto folder = test_support::scratch_folder("load_refuses");
  // .vdb is read by src/vdb, not here: UnsupportedError, whether or not the file exists.
  EXPECT_TRUE(contains_all(message_of<UnsupportedError>([&] { (void)load_point_file(folder / "cache.vdb"); }),
                           {(folder / "cache.vdb").string() + ": ", "vdb library"}));
  EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)load_point_file(folder / "notes.txt"); }),
                           {"notes.txt: ", "unknown file type '.txt'", "expected .ply, .xyz, .obj or .off"}));
  EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)load_point_file(folder / "noext"); }),
                           {"noext: ", "no file extension"}));
  EXPECT_EQ(message_of<IoError>([&] { (void)load_point_file(folder / "missing.ply"); }),
            (folder / "missing.ply").string() + ": cannot open: No such file or directory");
  std::filesystem::create_directories(folder / "folder.xyz");
  EXPECT_TRUE(contains_all(message_of<IoError>([&] { (void)load_point_file(folder / "folder.xyz"); }),
                           {"folder.xyz: cannot open: Is a directory"}));
  // A malformed file's message starts with its path.
  test_support::write_file(folder / "bad.ply", to_bytes("ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\n"));
  EXPECT_EQ(message_of<InputError>([&] { (void)load_point_file(folder / "bad.ply"); }),
            (folder / "bad.ply").string() + ": line 4: unknown property type 'flaot'");
}

TEST(Vec3, InterleavesThreeColumns) {
  auto file = PlyFile::parse(to_bytes(small_ply), "small.ply");
  EXPECT_EQ(read_vec3(file, {"x", "y", "z"}), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(read_vec3(file, {"nx", "ny", "nz"}), (std::vector<double>{0, 0, 1, 1, 0, 0}));
  write_vec3(file, {"x", "y", "z"}, std::vector<double>{-1, -2, -3, -4, -5, -6});
  EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{-1, -4}));
  EXPECT_EQ(file.read_scalar("z"), (std::vector<double>{-3, -6}));
  // The file type does not matter.
  XyzFile xyz(std::vector<double>{1, 2, 3, 4, 5, 6});
  write_vec3(xyz, {"z", "y", "x"}, std::vector<double>{1, 2, 3, 4, 5, 6});
  EXPECT_EQ(xyz.read_scalar("x"), (std::vector<double>{3, 6}));
}

TEST(Vec3, MissingAttributeChangesNothing) {
  auto file = PlyFile::parse(to_bytes(small_ply), "small.ply");
  EXPECT_TRUE(contains_all(message_of<InputError>([&] {
                             write_vec3(file, {"x", "y", "w"}, std::vector<double>(6));
                           }),
                           {"small.ply", "'w'"}));
  EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{1, 4}));
  EXPECT_THROW(write_vec3(file, {"x", "y", "z"}, std::vector<double>(5)), std::invalid_argument);
  EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)read_vec3(file, {"a", "y", "z"}); }), {"'a'"}));
}

// The batch-by-batch calls agree with the whole-file ones, in PLY (every scalar type
// through io::Column) and XYZ, and refuse ranges past the last point.
TEST(PointFileRanges, AgreeWithTheWholeFileCalls) {
  std::vector<std::unique_ptr<PointFile>> files;
  files.push_back(std::make_unique<PlyFile>(PlyFile::parse(to_bytes(small_ply), "small.ply")));
  files.push_back(
      std::make_unique<XyzFile>(XyzFile::parse(to_bytes("1 2 3 0 0 1\n4 5 6 0 1 0\n7 8 9 1 0 0\n"), "s.xyz")));
  for (auto& file : files) {
    const std::size_t n = file->point_count();
    const std::vector<double> whole = read_vec3(*file, {"x", "y", "z"});
    std::vector<double> tail(3 * (n - 1));
    file->read_vec3_range({"x", "y", "z"}, 1, tail);
    EXPECT_EQ(tail, std::vector<double>(whole.begin() + 3, whole.end()));
    std::vector<double> one(1);
    file->read_scalar_range("nz", n - 1, one);
    EXPECT_EQ(one[0], file->read_scalar("nz")[n - 1]);
    // Writing the last point's position changes only that point.
    file->write_vec3_range({"x", "y", "z"}, n - 1, std::vector<double>{-1, -2, -3});
    std::vector<double> expected = whole;
    std::copy_n(std::vector<double>{-1, -2, -3}.begin(), 3, expected.end() - 3);
    EXPECT_EQ(read_vec3(*file, {"x", "y", "z"}), expected);
    EXPECT_THROW(file->read_scalar_range("x", n, one), std::out_of_range);
    EXPECT_THROW(file->write_scalar_range("x", n - 1, std::vector<double>(2)), std::out_of_range);
  }
}

TEST(PointFileSave, LeavesNoTemporaryFiles) {
  const auto folder = test_support::scratch_folder("save_atomic");
  auto file = load_point_file([&] {
    test_support::write_file(folder / "in.ply", to_bytes(small_ply));
    return folder / "in.ply";
  }());
  file->save(folder / "out.ply");
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(folder)) ++entries;
  EXPECT_EQ(entries, 2u);
  // A folder that does not exist: the path the user gave is wrong (InputError, exit 2),
  // not a fault that retrying could mend; nothing written.
  EXPECT_THROW(file->save(folder / "no" / "out.ply"), InputError);
}

}  // namespace
}  // namespace probedeform::io
