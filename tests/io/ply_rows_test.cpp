// Binary rows of fixed size kept as read (io/ply.hpp, "How it is stored"): every way into
// and out of the rows gives what a file of columns gives, bit for bit.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "io/ply.hpp"
#include "io/test_support.hpp"
#include "util/error.hpp"

namespace probedeform::io {
namespace {

using test_support::ByteBuilder;
using test_support::to_text;

// A splat-like vertex element (62 floats: x y z nx ny nz f_dc_0..2 f_rest_0..44 opacity
// scale_0..2 rot_0..3) of `count` rows, each value distinct, in either byte order.
std::vector<std::string> splat_names() {
  std::vector<std::string> names{"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int i = 0; i < 45; ++i) names.push_back("f_rest_" + std::to_string(i));
  for (const char* name : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    names.emplace_back(name);
  }
  return names;
}

float splat_value(std::size_t row, std::size_t property) {
  return static_cast<float>(row) * 0.5f - static_cast<float>(property) * 0.03125f + 0.1f;
}

std::vector<std::byte> splat_file(std::size_t count, bool big_endian) {
  const auto names = splat_names();
  ByteBuilder b(big_endian);
  b.text("ply\n").text(big_endian ? "format binary_big_endian 1.0\n" : "format binary_little_endian 1.0\n");
  b.text("element vertex " + std::to_string(count) + "\n");
  for (const auto& name : names) b.text("property float " + name + "\n");
  b.text("end_header\n");
  for (std::size_t r = 0; r < count; ++r) {
    for (std::size_t p = 0; p < names.size(); ++p) b.put(splat_value(r, p));
  }
  return b.bytes();
}

// Rows that do not align their floats: a uchar before them.
std::vector<std::byte> unaligned_file(bool big_endian) {
  ByteBuilder b(big_endian);
  b.text("ply\n").text(big_endian ? "format binary_big_endian 1.0\n" : "format binary_little_endian 1.0\n");
  b.text("element vertex 3\nproperty uchar tag\nproperty float x\nproperty float y\nproperty float z\n");
  b.text("property short s\nend_header\n");
  for (int r = 0; r < 3; ++r) {
    const auto f = static_cast<float>(r);
    b.put(static_cast<std::uint8_t>(200 + r)).put(1.5f * f).put(-2.0f * f).put(0.25f + f);
    b.put(static_cast<std::int16_t>(-300 * r));
  }
  return b.bytes();
}

// The file's data offset: after the header.
std::size_t data_start(const std::vector<std::byte>& bytes) { return to_text(bytes).find("end_header\n") + 11; }

TEST(PlyRows, ASplatFileStaysInItsRowsAndComesBackByteForByte) {
  // 62 float columns read into rows: nothing is gathered by reading, saving or asking for
  // the attributes, and the file is written back exactly, from memory and from disk.
  const auto folder = test_support::scratch_folder("ply_rows_splat");
  for (const bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    const auto bytes = splat_file(1000, big);
    const auto path = folder / (big ? "be.ply" : "le.ply");
    test_support::write_file(path, bytes);
    const PlyFile file = PlyFile::load(path);
    EXPECT_EQ(file.attributes().size(), 62u);
    std::vector<double> x(10);
    file.read_scalar_range("rot_3", 990, x);
    EXPECT_EQ(x[9], splat_value(999, 61));
    file.save(folder / "copy.ply");
    EXPECT_EQ(test_support::read_file(folder / "copy.ply"), bytes);
    EXPECT_EQ(file.serialize(), bytes);
    for (const auto& property : file.find_element("vertex")->properties()) EXPECT_TRUE(property.in_rows());
  }
}

TEST(PlyRows, LoadReadsAnyHeaderAndSaysWhatIsWrongWithTheData) {
  // A header past the first MiB load() looks at (60,000 comments), and data one byte short
  // and one byte long: read as before, with parse()'s words for what is wrong.
  const auto folder = test_support::scratch_folder("ply_rows_load");
  std::string comments;
  for (int i = 0; i < 60000; ++i) comments += "comment line " + std::to_string(i) + " of a long header\n";
  auto bytes = splat_file(30, false);
  const std::size_t magic = std::string("ply\nformat binary_little_endian 1.0\n").size();
  bytes.insert(bytes.begin() + magic, reinterpret_cast<const std::byte*>(comments.data()),
               reinterpret_cast<const std::byte*>(comments.data() + comments.size()));
  ASSERT_GT(data_start(bytes), std::size_t{1} << 20);
  test_support::write_file(folder / "long.ply", bytes);
  const PlyFile file = PlyFile::load(folder / "long.ply");
  EXPECT_EQ(file.comments().size(), 60000u);
  EXPECT_EQ(file.read_scalar("rot_3")[29], splat_value(29, 61));
  EXPECT_EQ(file.serialize(), bytes);

  auto shorter = splat_file(30, false);
  shorter.pop_back();
  test_support::write_file(folder / "short.ply", shorter);
  EXPECT_NE(
      test_support::message_of<InputError>([&] { (void)PlyFile::load(folder / "short.ply"); }).find("1 bytes more"),
      std::string::npos);
  auto longer = splat_file(30, false);
  longer.push_back(std::byte{0});
  test_support::write_file(folder / "long_data.ply", longer);
  EXPECT_NE(test_support::message_of<InputError>([&] {
              (void)PlyFile::load(folder / "long_data.ply");
            }).find("1 bytes after the last element"),
            std::string::npos);
}

TEST(PlyRows, ChangesInPlaceAndThroughPointFileChangeOnlyTheirOwnBytes) {
  for (const bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    const auto bytes = splat_file(50, big);
    auto file = PlyFile::parse(bytes, "splats.ply");
    auto& vertex = *file.find_element("vertex");
    // In place: rot_0 of row 7, a stride of a row (62 floats) from row to row.
    const StridedSpan<float> rot = vertex.find("rot_0")->in_place<float>();
    ASSERT_NE(rot.first, nullptr);
    EXPECT_EQ(rot.stride, 62u);
    EXPECT_EQ(rot[7], splat_value(7, 58));
    rot[7] = 4.0f;
    // Through PointFile: y of rows 10 and 11, rounded into float.
    file.write_scalar_range("y", 10, std::vector<double>{0.1, -3.0});
    EXPECT_TRUE(vertex.find("rot_0")->in_rows());

    auto expected = bytes;
    const auto put = [&](std::size_t row, std::size_t property, float value) {
      ByteBuilder b(big);
      b.put(value);
      std::memcpy(expected.data() + data_start(bytes) + (62 * row + property) * 4, b.bytes().data(), 4);
    };
    put(7, 58, 4.0f);
    put(10, 1, 0.1f);
    put(11, 1, -3.0f);
    EXPECT_EQ(file.serialize(), expected);
    // The same values read back through the column, once gathered.
    EXPECT_EQ(vertex.find("y")->values().values<float>()[10], 0.1f);
    EXPECT_FALSE(vertex.find("y")->in_rows());
    EXPECT_EQ(file.serialize(), expected);
  }
}

TEST(PlyRows, AGatheredColumnIsWhatCountsFromThenOn) {
  // values() gathers the column; later changes go to it (through PointFile too), and the
  // rows' stale bytes for it are never written.
  const auto bytes = splat_file(20, false);
  auto file = PlyFile::parse(bytes, "splats.ply");
  auto& scale = *file.find_element("vertex")->find("scale_1");
  scale.values().values<float>()[3] = -7.0f;
  file.write_scalar_range("scale_1", 4, std::vector<double>{8.0});
  EXPECT_EQ(scale.in_place<float>().stride, 1u);  // the column now
  const auto again = PlyFile::parse(file.serialize(), "again.ply");
  std::vector<double> read(20);
  again.read_scalar_range("scale_1", 0, read);
  for (std::size_t r = 0; r < 20; ++r) {
    const double expected = r == 3 ? -7.0 : r == 4 ? 8.0 : static_cast<double>(splat_value(r, 56));
    EXPECT_EQ(read[r], expected) << r;
  }
}

TEST(PlyRows, UnalignedRowsReadAndWriteThroughTheirBytes) {
  for (const bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    const auto bytes = unaligned_file(big);
    auto file = PlyFile::parse(bytes, "tags.ply");
    auto& vertex = *file.find_element("vertex");
    // x sits one byte into its row: no float* may point at it.
    EXPECT_EQ(vertex.find("x")->in_place<float>().first, nullptr);
    EXPECT_THROW((void)vertex.find("x")->in_place<double>(), std::invalid_argument);
    EXPECT_EQ(file.read_scalar("tag"), (std::vector<double>{200, 201, 202}));
    EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{0.0, 1.5, 3.0}));
    EXPECT_EQ(file.read_scalar("s"), (std::vector<double>{0, -300, -600}));
    EXPECT_EQ(file.serialize(), bytes);
    // An integer rounds and clamps as a column does.
    file.write_scalar("tag", std::vector<double>{-4.0, 254.5, 1e9});
    EXPECT_EQ(file.read_scalar("tag"), (std::vector<double>{0, 255, 255}));
    const auto again = PlyFile::parse(file.serialize(), "again.ply");
    EXPECT_EQ(again.read_scalar("tag"), (std::vector<double>{0, 255, 255}));
    EXPECT_EQ(again.read_scalar("s"), (std::vector<double>{0, -300, -600}));
  }
}

TEST(PlyRows, AddedAndRemovedPropertiesWriteTheNewLayout) {
  // A property added beside the rows (--write-jacobian's) and one removed: the rows are no
  // longer the data as written, and every value lands in its new place.
  const auto bytes = unaligned_file(false);
  auto file = PlyFile::parse(bytes, "tags.ply");
  const auto names = file.add_float_attribute("v", 3);
  file.write_scalar("vy", std::vector<double>{1, 2, 3});
  ASSERT_TRUE(file.find_element("vertex")->remove_property("s"));
  for (const auto encoding : {PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian, PlyEncoding::Ascii}) {
    file.set_encoding(encoding);
    const auto again = PlyFile::parse(file.serialize(), "again.ply");
    EXPECT_EQ(again.read_scalar("x"), (std::vector<double>{0.0, 1.5, 3.0}));
    EXPECT_EQ(again.read_scalar("tag"), (std::vector<double>{200, 201, 202}));
    EXPECT_EQ(again.read_scalar("vy"), (std::vector<double>{1, 2, 3}));
    EXPECT_FALSE(again.has_attribute("s"));
  }
}

TEST(PlyRows, ACloneHasRowsOfItsOwn) {
  const auto bytes = splat_file(10, false);
  auto file = PlyFile::parse(bytes, "splats.ply");
  auto copy = file.clone();
  copy->write_scalar_range("x", 0, std::vector<double>{42.0});
  auto& copied = dynamic_cast<PlyFile&>(*copy);
  copied.find_element("vertex")->find("z")->in_place<float>()[1] = 5.0f;
  EXPECT_EQ(file.serialize(), bytes);
  EXPECT_EQ(copy->read_scalar("x")[0], 42.0);
  EXPECT_EQ(copy->read_scalar("z")[1], 5.0);
  // A copy assigned over another element: its rows too.
  PlyElement element = *file.find_element("vertex");
  element = *copied.find_element("vertex");
  element.find("x")->in_place<float>()[0] = 1.0f;
  EXPECT_EQ(copy->read_scalar("x")[0], 42.0);
}

TEST(PlyRows, ThreadsGatheringOneColumnAtOnceAgree) {
  // values() of a property in its rows is safe from several threads: each sees the whole
  // column, gathered once.
  const auto bytes = splat_file(20000, false);
  const auto file = PlyFile::parse(bytes, "splats.ply");
  const PlyProperty& opacity = *file.find_element("vertex")->find("opacity");
  const float* seen[2] = {nullptr, nullptr};
  std::thread a([&] { seen[0] = opacity.values().values<float>().data(); });
  std::thread b([&] { seen[1] = opacity.values().values<float>().data(); });
  a.join();
  b.join();
  EXPECT_EQ(seen[0], seen[1]);
  EXPECT_EQ(opacity.values().values<float>()[19999], splat_value(19999, 54));
  EXPECT_EQ(file.serialize(), bytes);
}

// Rows of mixed types, unaligned (a uchar first), over several blocks of rows: x float,
// y double, z short (which rounds and clamps).
std::vector<std::byte> mixed_file(std::size_t count, bool big_endian) {
  ByteBuilder b(big_endian);
  b.text("ply\n").text(big_endian ? "format binary_big_endian 1.0\n" : "format binary_little_endian 1.0\n");
  b.text("element vertex " + std::to_string(count) + "\nproperty uchar tag\nproperty float x\n");
  b.text("property double y\nproperty short z\nend_header\n");
  for (std::size_t r = 0; r < count; ++r) {
    b.put(static_cast<std::uint8_t>(r % 251)).put(0.25f * static_cast<float>(r) - 3.0f);
    b.put(-0.1 * static_cast<double>(r)).put(static_cast<std::int16_t>(static_cast<int>(r % 30000) - 15000));
  }
  return b.bytes();
}

TEST(PlyRows, Vec3CallsOnRowsAgreeWithTheAxisByAxisCalls) {
  // The one-pass vec3 calls on rows against the same file whose x, y and z were gathered
  // into columns (which PointFile's axis-by-axis calls serve): the same values read, and
  // the same bytes after the same writes, at ranges that start and end inside blocks.
  const std::array<std::string, 3> names{"x", "y", "z"};
  const std::size_t n = 40000;  // 15-byte rows: about 17,000 a block
  for (const bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    const auto bytes = mixed_file(n, big);
    auto rows = PlyFile::parse(bytes, "mixed.ply");
    auto columns = PlyFile::parse(bytes, "mixed.ply");
    for (const auto& name : names) (void)columns.find_element("vertex")->find(name)->values();
    ASSERT_TRUE(rows.find_element("vertex")->find("y")->in_rows());
    ASSERT_FALSE(columns.find_element("vertex")->find("y")->in_rows());

    const std::size_t begin = 123, count = n - begin - 5;
    std::vector<double> from_rows(3 * count), from_columns(3 * count), axis(count);
    rows.read_vec3_range(names, begin, from_rows);
    columns.read_vec3_range(names, begin, from_columns);
    EXPECT_EQ(from_rows, from_columns);
    rows.read_scalar_range("z", begin, axis);
    for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(from_rows[3 * i + 2], axis[i]) << i;
    EXPECT_EQ(rows.read_vec3(names), columns.read_vec3(names));

    // Values a float and a short round, and beyond a short's range.
    std::vector<double> values(3 * count);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = (static_cast<double>(i) * 0.37 - 20000.0) * 2.5 + 0.1;
    rows.write_vec3_range(names, begin, values);
    columns.write_vec3_range(names, begin, values);
    EXPECT_TRUE(rows.find_element("vertex")->find("x")->in_rows());
    EXPECT_EQ(rows.serialize(), columns.serialize());
    EXPECT_NE(rows.serialize(), bytes);
    rows.read_scalar_range("z", begin, axis);
    EXPECT_EQ(axis[0], -32768.0);         // clamped
    EXPECT_EQ(axis[count - 1], 32767.0);  // clamped
    std::vector<double> all(3 * n);
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<double>(i % 1000) - 0.5;
    rows.write_vec3(names, all);
    columns.write_vec3(names, all);
    EXPECT_EQ(rows.serialize(), columns.serialize());
  }
}

TEST(PlyRows, Vec3CallsOnRowsRefuseWhatTheAxisByAxisCallsRefuse) {
  const auto bytes = mixed_file(100, false);
  auto file = PlyFile::parse(bytes, "mixed.ply");
  // A missing name changes nothing, whichever axis it is.
  EXPECT_TRUE(test_support::contains_all(test_support::message_of<InputError>([&] {
                                           file.write_vec3_range({"x", "y", "w"}, 0, std::vector<double>(300, 1.0));
                                         }),
                                         {"mixed.ply", "'w'"}));
  EXPECT_EQ(file.serialize(), bytes);
  std::vector<double> xyz(6);
  EXPECT_THROW(file.read_vec3_range({"x", "y", "z"}, 99, xyz), std::out_of_range);
  EXPECT_THROW(file.write_vec3_range({"x", "y", "z"}, 99, xyz), std::out_of_range);
  EXPECT_THROW(file.write_vec3({"x", "y", "z"}, xyz), std::invalid_argument);
  EXPECT_EQ(file.serialize(), bytes);
}

TEST(PlyRows, LargeRowsAreReadInPiecesIntoTheirPlaces) {
  // More than 16 MiB of rows: read on every core in pieces of 4 MiB, each at its own offset.
  // Every byte differs from the one a piece (4 MiB) or a row (7 bytes) away, so a piece
  // read to the wrong place would show; the file comes back byte for byte.
  const auto folder = test_support::scratch_folder("ply_rows_large");
  const std::size_t count = (std::size_t{17} << 20) / 7;
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment odd length\nelement vertex ";
  header += std::to_string(count) + "\nproperty uchar x\nproperty ushort y\nproperty uint z\nend_header\n";
  std::vector<std::byte> bytes(header.size() + 7 * count);
  std::memcpy(bytes.data(), header.data(), header.size());
  for (std::size_t k = 0; k < 7 * count; ++k) {
    bytes[header.size() + k] = static_cast<std::byte>((static_cast<std::uint32_t>(k) * 2654435761u) >> 24);
  }
  test_support::write_file(folder / "large.ply", bytes);
  const PlyFile file = PlyFile::load(folder / "large.ply");
  file.save(folder / "copy.ply");
  EXPECT_TRUE(test_support::read_file(folder / "copy.ply") == bytes);
  std::vector<double> a(1);
  file.read_scalar_range("x", count - 1, a);
  EXPECT_EQ(a[0], std::to_integer<int>(bytes[bytes.size() - 7]));
}

}  // namespace
}  // namespace probedeform::io
