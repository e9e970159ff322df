#include "io/ply.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "io/polygons.hpp"
#include "io/test_support.hpp"
#include "util/error.hpp"

namespace probedeform::io {
namespace {

using test_support::ByteBuilder;
using test_support::contains_all;
using test_support::message_of;
using test_support::to_bytes;
using test_support::to_text;

template <class T>
using limits = std::numeric_limits<T>;

// ----------------------------------------------------------------------------------------
// A binary file with every property type (short names and sized aliases), lists with four
// count types on three elements, an element of zero rows, comments and obj_info. Built
// byte by byte here, not with the writer under test.

constexpr std::string_view every_type_header_body =
    "comment made by hand in ply_test\n"
    "obj_info every type, both byte orders\n"
    "element vertex 3\n"
    "property char c\n"
    "property uchar uc\n"
    "property short s\n"
    "property ushort us\n"
    "property int i\n"
    "property uint ui\n"
    "property float x\n"
    "property double y\n"
    "property float32 z\n"
    "property int8 a8\n"
    "property uint8 b8\n"
    "property int16 a16\n"
    "property uint16 b16\n"
    "property int32 a32\n"
    "property uint32 b32\n"
    "property float64 d64\n"
    "property list uchar int vi\n"
    "comment a comment between elements\n"
    "element face 2\n"
    "property list uchar int vertex_indices\n"
    "property list char ushort flags\n"
    "property list ushort double weights\n"
    "property list uint float tag\n"
    "property int id\n"
    "element edge 1\n"
    "property int vertex1\n"
    "property int vertex2\n"
    "element camera 0\n"
    "property float fov\n"
    "end_header\n";

struct EveryType {
  std::vector<std::int8_t> c{limits<std::int8_t>::min(), 0, limits<std::int8_t>::max()};
  std::vector<std::uint8_t> uc{0, 1, limits<std::uint8_t>::max()};
  std::vector<std::int16_t> s{limits<std::int16_t>::min(), -1, limits<std::int16_t>::max()};
  std::vector<std::uint16_t> us{0, 1234, limits<std::uint16_t>::max()};
  std::vector<std::int32_t> i{limits<std::int32_t>::min(), 0, limits<std::int32_t>::max()};
  std::vector<std::uint32_t> ui{0, 7, limits<std::uint32_t>::max()};
  std::vector<float> x{limits<float>::denorm_min(), -0.0f, limits<float>::max()};
  std::vector<double> y{limits<double>::denorm_min(), -1.5, limits<double>::max()};
  std::vector<float> z{0.1f, limits<float>::lowest(), limits<float>::infinity()};
  std::vector<std::int8_t> a8{-5, 6, -7};
  std::vector<std::uint8_t> b8{200, 201, 202};
  std::vector<std::int16_t> a16{-300, 301, -302};
  std::vector<std::uint16_t> b16{40000, 40001, 40002};
  std::vector<std::int32_t> a32{-70000, 70001, -70002};
  std::vector<std::uint32_t> b32{3000000000u, 3000000001u, 3000000002u};
  std::vector<double> d64{1e-300, -2.5e300, 0.1};
  std::vector<std::vector<std::int32_t>> vi{{1, 2, 3}, {}, {-7}};
  std::vector<std::vector<std::int32_t>> vertex_indices{{0, 1, 2}, {2, 1, 0, 1}};
  std::vector<std::vector<std::uint16_t>> flags{{}, {65535}};
  std::vector<std::vector<double>> weights{{0.25}, {1e300, -0.0}};
  std::vector<std::vector<float>> tag{{1.5f}, {}};
  std::vector<std::int32_t> id{5, 6};
};

std::vector<std::byte> every_type_file(bool big_endian) {
  const EveryType v;
  ByteBuilder b(big_endian);
  b.text("ply\n").text(big_endian ? "format binary_big_endian 1.0\n" : "format binary_little_endian 1.0\n");
  b.text(every_type_header_body);
  for (std::size_t r = 0; r < 3; ++r) {
    b.put(v.c[r]).put(v.uc[r]).put(v.s[r]).put(v.us[r]).put(v.i[r]).put(v.ui[r]);
    b.put(v.x[r]).put(v.y[r]).put(v.z[r]);
    b.put(v.a8[r]).put(v.b8[r]).put(v.a16[r]).put(v.b16[r]).put(v.a32[r]).put(v.b32[r]);
    b.put(v.d64[r]);
    b.put(static_cast<std::uint8_t>(v.vi[r].size()));
    for (const auto value : v.vi[r]) b.put(value);
  }
  for (std::size_t r = 0; r < 2; ++r) {
    b.put(static_cast<std::uint8_t>(v.vertex_indices[r].size()));
    for (const auto value : v.vertex_indices[r]) b.put(value);
    b.put(static_cast<std::int8_t>(v.flags[r].size()));
    for (const auto value : v.flags[r]) b.put(value);
    b.put(static_cast<std::uint16_t>(v.weights[r].size()));
    for (const auto value : v.weights[r]) b.put(value);
    b.put(static_cast<std::uint32_t>(v.tag[r].size()));
    for (const auto value : v.tag[r]) b.put(value);
    b.put(v.id[r]);
  }
  b.put(std::int32_t{0}).put(std::int32_t{2});
  return b.bytes();
}

template <class T>
void expect_column(const PlyElement& element, std::string_view name, const std::vector<T>& expected) {
  const auto* property = element.find(name);
  ASSERT_NE(property, nullptr) << name;
  ASSERT_FALSE(property->is_list()) << name;
  ASSERT_EQ(property->type(), scalar_type_of<T>()) << name;
  const auto values = property->values().values<T>();
  ASSERT_EQ(values.size(), expected.size()) << name;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    // Bitwise, so -0.0 and infinities count.
    EXPECT_TRUE(test_support::same_bits(values[i], expected[i])) << name << "[" << i << "]";
  }
}

template <class T>
void expect_list(const PlyElement& element, std::string_view name, ScalarType count_type,
                 const std::vector<std::vector<T>>& expected) {
  const auto* property = element.find(name);
  ASSERT_NE(property, nullptr) << name;
  ASSERT_TRUE(property->is_list()) << name;
  EXPECT_EQ(property->count_type(), count_type) << name;
  ASSERT_EQ(property->type(), scalar_type_of<T>()) << name;
  const auto values = property->values().values<T>();
  ASSERT_EQ(property->offsets().size(), expected.size() + 1);
  for (std::size_t row = 0; row < expected.size(); ++row) {
    ASSERT_EQ(property->list_size(row), expected[row].size()) << name << " row " << row;
    for (std::size_t k = 0; k < expected[row].size(); ++k) {
      const T got = values[property->offsets()[row] + k];
      EXPECT_TRUE(test_support::same_bits(got, expected[row][k])) << name << " row " << row;
    }
  }
}

void expect_every_type_values(const PlyFile& file) {
  const EveryType v;
  ASSERT_EQ(file.point_count(), 3u);
  const auto& vertex = *file.find_element("vertex");
  expect_column(vertex, "c", v.c);
  expect_column(vertex, "uc", v.uc);
  expect_column(vertex, "s", v.s);
  expect_column(vertex, "us", v.us);
  expect_column(vertex, "i", v.i);
  expect_column(vertex, "ui", v.ui);
  expect_column(vertex, "x", v.x);
  expect_column(vertex, "y", v.y);
  expect_column(vertex, "z", v.z);
  expect_column(vertex, "a8", v.a8);
  expect_column(vertex, "b8", v.b8);
  expect_column(vertex, "a16", v.a16);
  expect_column(vertex, "b16", v.b16);
  expect_column(vertex, "a32", v.a32);
  expect_column(vertex, "b32", v.b32);
  expect_column(vertex, "d64", v.d64);
  expect_list(vertex, "vi", ScalarType::UInt8, v.vi);
  const auto& face = *file.find_element("face");
  EXPECT_EQ(face.count(), 2u);
  expect_list(face, "vertex_indices", ScalarType::UInt8, v.vertex_indices);
  expect_list(face, "flags", ScalarType::Int8, v.flags);
  expect_list(face, "weights", ScalarType::UInt16, v.weights);
  expect_list(face, "tag", ScalarType::UInt32, v.tag);
  expect_column(face, "id", v.id);
  const auto& edge = *file.find_element("edge");
  expect_column(edge, "vertex1", std::vector<std::int32_t>{0});
  expect_column(edge, "vertex2", std::vector<std::int32_t>{2});
  const auto& camera = *file.find_element("camera");
  EXPECT_EQ(camera.count(), 0u);
  expect_column(camera, "fov", std::vector<float>{});
}

TEST(PlyBinary, ReadsEveryTypeInBothByteOrders) {
  for (const bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    const auto file = PlyFile::parse(every_type_file(big), "every.ply");
    EXPECT_EQ(file.encoding(), big ? PlyEncoding::BinaryBigEndian : PlyEncoding::BinaryLittleEndian);
    expect_every_type_values(file);
  }
}

TEST(PlyBinary, RoundTripsByteForByte) {
  // Nothing changed: the verbatim header (aliases, a comment between elements) and the
  // data come back exactly, through memory and through a saved file.
  const auto folder = test_support::scratch_folder("ply_round_trip");
  for (const bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    const auto bytes = every_type_file(big);
    const auto file = PlyFile::parse(bytes, "every.ply");
    EXPECT_EQ(file.serialize(), bytes);

    const auto path = folder / (big ? "be.ply" : "le.ply");
    test_support::write_file(path, bytes);
    PlyFile::load(path).save(folder / "copy.ply");
    EXPECT_EQ(test_support::read_file(folder / "copy.ply"), bytes);
  }
}

TEST(PlyBinary, BothByteOrdersReadToEqualValues) {
  const auto little = PlyFile::parse(every_type_file(false), "le.ply");
  const auto big = PlyFile::parse(every_type_file(true), "be.ply");
  ASSERT_EQ(little.elements().size(), big.elements().size());
  for (std::size_t e = 0; e < little.elements().size(); ++e) {
    const auto& a = little.elements()[e];
    const auto& b = big.elements()[e];
    ASSERT_EQ(a.properties().size(), b.properties().size());
    for (std::size_t p = 0; p < a.properties().size(); ++p) {
      const auto& pa = a.properties()[p];
      const auto& pb = b.properties()[p];
      EXPECT_EQ(pa.name(), pb.name());
      EXPECT_TRUE(std::ranges::equal(pa.values().bytes(), pb.values().bytes())) << pa.name();
      EXPECT_TRUE(std::ranges::equal(pa.offsets(), pb.offsets())) << pa.name();
    }
  }
}

TEST(PlyBinary, ChangingTheEncodingKeepsEveryValue) {
  for (const auto target : {PlyEncoding::BinaryBigEndian, PlyEncoding::BinaryLittleEndian, PlyEncoding::Ascii}) {
    auto file = PlyFile::parse(every_type_file(false), "every.ply");
    file.set_encoding(target);
    const auto again = PlyFile::parse(file.serialize(), "again.ply");
    EXPECT_EQ(again.encoding(), target);
    expect_every_type_values(again);
    EXPECT_EQ(again.comments(), file.comments());
  }
}

TEST(PlyBinary, ChangedValuesKeepTheHeaderVerbatim) {
  const auto bytes = every_type_file(false);
  auto file = PlyFile::parse(bytes, "every.ply");
  file.write_scalar("x", std::vector<double>{1.0, 2.0, 3.0});
  const auto out = file.serialize();
  ASSERT_EQ(out.size(), bytes.size());
  const std::string header = "ply\nformat binary_little_endian 1.0\n" + std::string(every_type_header_body);
  EXPECT_EQ(to_text(out).substr(0, header.size()), header);
  expect_column(*PlyFile::parse(out, "out.ply").find_element("vertex"), "x", std::vector<float>{1.0f, 2.0f, 3.0f});
}

TEST(PlyBinary, ChangedStructureWritesANewHeader) {
  auto file = PlyFile::parse(every_type_file(false), "every.ply");
  file.add_comment("edited");
  const auto text = to_text(file.serialize());
  // The canonical spelling: short type names, comments first.
  EXPECT_EQ(text.find("float32"), std::string::npos);
  EXPECT_NE(text.find("comment edited\n"), std::string::npos);
  const auto again = PlyFile::parse(file.serialize(), "again.ply");
  expect_every_type_values(again);
  EXPECT_EQ(again.comments().back().text, "edited");
}

TEST(PlyBinary, CrLfHeaderIsKept) {
  // Some writers end header lines with \r\n; the data starts after the \n.
  ByteBuilder b;
  b.text(
      "ply\r\nformat binary_little_endian 1.0\r\nelement vertex 1\r\n"
      "property float x\r\nproperty float y\r\nproperty float z\r\nend_header\r\n");
  b.put(1.0f).put(2.0f).put(3.0f);
  const auto file = PlyFile::parse(b.bytes(), "crlf.ply");
  EXPECT_EQ(file.read_scalar("z"), std::vector<double>{3.0});
  EXPECT_EQ(file.serialize(), b.bytes());
}

// ----------------------------------------------------------------------------------------
// ASCII

TEST(PlyAscii, RoundTripsValueExactly) {
  // Edge values of every type, through text and back, compared bit for bit.
  const std::vector<float> f{limits<float>::denorm_min(),
                             -limits<float>::denorm_min(),
                             limits<float>::min(),
                             limits<float>::max(),
                             limits<float>::lowest(),
                             -0.0f,
                             0.0f,
                             0.1f,
                             1.0f / 3.0f,
                             16777216.0f,
                             limits<float>::infinity(),
                             -limits<float>::infinity(),
                             limits<float>::quiet_NaN()};
  const std::size_t n = f.size();
  std::vector<double> d{limits<double>::denorm_min(),
                        limits<double>::min(),
                        limits<double>::max(),
                        limits<double>::lowest(),
                        -0.0,
                        0.1,
                        1.0 / 3.0,
                        9007199254740993.0,
                        1e-310,
                        limits<double>::infinity(),
                        -limits<double>::infinity(),
                        limits<double>::quiet_NaN(),
                        2.5};
  const auto spread = [n](auto low, auto high) {
    using T = decltype(low);
    std::vector<T> out(n, T{0});
    out[0] = low;
    out[1] = high;
    out[2] = static_cast<T>(low + 1);
    out[3] = static_cast<T>(high - 1);
    return out;
  };
  PlyFile file(PlyEncoding::Ascii);
  auto& vertex = file.add_element("vertex", n);
  vertex.add_property("x", Column(f));
  vertex.add_property("y", Column(d));
  vertex.add_property("z", Column(spread(limits<std::int8_t>::min(), limits<std::int8_t>::max())));
  vertex.add_property("uc", Column(spread(limits<std::uint8_t>::min(), limits<std::uint8_t>::max())));
  vertex.add_property("s", Column(spread(limits<std::int16_t>::min(), limits<std::int16_t>::max())));
  vertex.add_property("us", Column(spread(limits<std::uint16_t>::min(), limits<std::uint16_t>::max())));
  vertex.add_property("i", Column(spread(limits<std::int32_t>::min(), limits<std::int32_t>::max())));
  vertex.add_property("ui", Column(spread(limits<std::uint32_t>::min(), limits<std::uint32_t>::max())));
  std::vector<std::uint64_t> offsets(n + 1);
  for (std::size_t r = 0; r < n; ++r) offsets[r + 1] = offsets[r] + r % 3;
  std::vector<float> list_values(offsets.back());
  for (std::size_t k = 0; k < list_values.size(); ++k) list_values[k] = f[k % n];
  vertex.add_list_property("samples", ScalarType::Int32, offsets, Column(list_values));

  const auto text = file.serialize();
  const auto again = PlyFile::parse(text, "again.ply");
  EXPECT_EQ(again.encoding(), PlyEncoding::Ascii);
  const auto& original = file.elements()[0];
  const auto& read = again.elements()[0];
  ASSERT_EQ(read.properties().size(), original.properties().size());
  for (std::size_t p = 0; p < original.properties().size(); ++p) {
    const auto& a = original.properties()[p];
    const auto& b = read.properties()[p];
    EXPECT_EQ(a.type(), b.type()) << a.name();
    EXPECT_TRUE(std::ranges::equal(a.values().bytes(), b.values().bytes())) << a.name();
    EXPECT_TRUE(std::ranges::equal(a.offsets(), b.offsets())) << a.name();
  }
  // And the text is stable: writing what was read gives the same text.
  EXPECT_EQ(again.serialize(), text);
}

TEST(PlyAscii, FloatsAreWrittenShortestInTheirOwnType) {
  // 0.1f printed as a double would be 0.10000000149011612; as a float it is "0.1".
  PlyFile file(PlyEncoding::Ascii);
  auto& vertex = file.add_element("vertex", 1);
  vertex.add_property("x", Column(std::vector<float>{0.1f}));
  vertex.add_property("y", Column(std::vector<double>{0.1}));
  vertex.add_property("z", Column(std::vector<double>{static_cast<double>(0.1f)}));
  const auto text = to_text(file.serialize());
  EXPECT_NE(text.find("end_header\n0.1 0.1 0.10000000149011612\n"), std::string::npos) << text;
}

TEST(PlyAscii, ReadsHandWrittenText) {
  const std::string text =
      "ply\r\n"
      "format ascii 1.0\r\n"
      "comment from a scanner\r\n"
      "element vertex 2\r\n"
      "property float x\r\nproperty float y\r\nproperty float z\r\n"
      "property uchar red\r\n"
      "element face 1\r\n"
      "property list uchar int vertex_indices\r\n"
      "end_header\r\n"
      "0.5 -1e-3 +2 255\r\n"
      "\t1.5e2   3 4 0\r\n"
      "3 0 1 1\r\n";
  const auto file = PlyFile::parse(to_bytes(text), "hand.ply");
  EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{0.5, 150.0}));
  EXPECT_EQ(file.read_scalar("y"), (std::vector<double>{static_cast<double>(-1e-3f), 3.0}));
  EXPECT_EQ(file.read_scalar("red"), (std::vector<double>{255.0, 0.0}));
  expect_list(*file.find_element("face"), "vertex_indices", ScalarType::UInt8,
              std::vector<std::vector<std::int32_t>>{{0, 1, 1}});
  EXPECT_EQ(file.comments().at(0).text, "from a scanner");
  // Written back unchanged: the header and the data verbatim (with their \r\n, tab and
  // spellings such as -1e-3 and +2).
  EXPECT_EQ(to_text(file.serialize()), text);
}

TEST(PlyAscii, TinyFloatsRoundToNearest) {
  // Below float's smallest denormal the nearest float is 0; just above FLT_MAX (but
  // below the midpoint 2^128 - 2^103 = 3.40282357e38) it is FLT_MAX. Neither is an error.
  const auto file = PlyFile::parse(to_bytes("ply\nformat ascii 1.0\nelement vertex 1\n"
                                            "property float x\nproperty float y\n"
                                            "property double z\nend_header\n"
                                            "1e-50 3.40282356e38 1e-400\n"),
                                   "tiny.ply");
  EXPECT_EQ(file.read_scalar("x")[0], 0.0);
  EXPECT_EQ(file.read_scalar("y")[0], static_cast<double>(limits<float>::max()));
  EXPECT_EQ(file.read_scalar("z")[0], 0.0);
}

// ----------------------------------------------------------------------------------------
// Comments and other elements survive an edit

TEST(PlyFileTest, KeepsCommentsAndOtherElements) {
  const std::string text =
      "ply\nformat ascii 1.0\n"
      "comment first\n"
      "obj_info scanner 42\n"
      "element vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
      "element camera 1\nproperty float fov\nproperty list uchar float k\n"
      "comment last\n"
      "end_header\n"
      "0 0 0\n1 1 1\n"
      "45.5 2 0.25 -0.5\n";
  auto file = PlyFile::parse(to_bytes(text), "kept.ply");
  file.write_scalar("x", std::vector<double>{10.0, 20.0});
  const auto folder = test_support::scratch_folder("ply_kept");
  file.save(folder / "out.ply");
  const auto again = PlyFile::load(folder / "out.ply");
  EXPECT_EQ(again.read_scalar("x"), (std::vector<double>{10.0, 20.0}));
  ASSERT_EQ(again.comments().size(), 3u);
  EXPECT_EQ(again.comments()[0], (PlyComment{PlyComment::Kind::Comment, "first"}));
  EXPECT_EQ(again.comments()[1], (PlyComment{PlyComment::Kind::ObjInfo, "scanner 42"}));
  EXPECT_EQ(again.comments()[2], (PlyComment{PlyComment::Kind::Comment, "last"}));
  const auto* camera = again.find_element("camera");
  ASSERT_NE(camera, nullptr);
  expect_column(*camera, "fov", std::vector<float>{45.5f});
  expect_list(*camera, "k", ScalarType::UInt8, std::vector<std::vector<float>>{{0.25f, -0.5f}});
  // The header is unchanged, so it is the original text.
  EXPECT_EQ(to_text(test_support::read_file(folder / "out.ply")).substr(0, text.find("0 0 0")),
            text.substr(0, text.find("0 0 0")));
  EXPECT_EQ(again.extra_content(), (std::vector<std::string>{"comment first", "obj_info scanner 42", "comment last",
                                                             "element camera 1: float fov, list uchar float k"}));
  EXPECT_EQ(again.describe(), "ply ascii");
}

TEST(PlyFileTest, CommentTextSurvivesARewrittenHeader) {
  // Extra \r before the line break and a tab separator: the text is what follows the
  // keyword and one separator, and a rewritten header reads back to the same text.
  auto file = PlyFile::parse(to_bytes("ply\nformat ascii 1.0\ncomment\tx  y \r\r\ncomment\n"
                                      "element vertex 0\nproperty float x\nproperty float y\n"
                                      "property float z\nend_header\n"),
                             "c.ply");
  ASSERT_EQ(file.comments().size(), 2u);
  EXPECT_EQ(file.comments()[0].text, "x  y ");
  EXPECT_EQ(file.comments()[1].text, "");
  file.set_encoding(PlyEncoding::BinaryBigEndian);
  EXPECT_EQ(PlyFile::parse(file.serialize(), "again.ply").comments(), file.comments());
}

TEST(PlyFileTest, AttributesAreTheVertexProperties) {
  const auto file = PlyFile::parse(every_type_file(false), "every.ply");
  const auto attributes = file.attributes();
  ASSERT_EQ(attributes.size(), 17u);
  EXPECT_EQ(attributes[0].name, "c");
  EXPECT_EQ(attributes[0].type, ScalarType::Int8);
  EXPECT_EQ(attributes[6].name, "x");
  EXPECT_EQ(attributes[6].type, ScalarType::Float32);
  EXPECT_EQ(attributes[7].type, ScalarType::Float64);
  EXPECT_TRUE(attributes[16].is_list);
  EXPECT_TRUE(file.has_attribute("d64"));
  EXPECT_FALSE(file.has_attribute("vertex_indices"));  // a face property, not a point's
}

TEST(PlyFileTest, WriteScalarConvertsIntoTheColumnsType) {
  PlyFile file;
  auto& vertex = file.add_element("vertex", 4);
  vertex.add_property("x", Column(ScalarType::Float32, 4));
  vertex.add_property("y", Column(ScalarType::UInt8, 4));
  vertex.add_property("z", Column(ScalarType::Int16, 4));
  // Float: the nearest float, so 0.1 reads back as 0.1f.
  file.write_scalar("x", std::vector<double>{0.1, 1e39, -1e39, 1.0 + 1e-12});
  EXPECT_EQ(file.read_scalar("x"), (std::vector<double>{static_cast<double>(0.1f), limits<double>::infinity(),
                                                        -limits<double>::infinity(), 1.0}));
  // Integers: rounded, then clamped to the type.
  file.write_scalar("y", std::vector<double>{300.0, -4.0, 2.5, 7.49});
  EXPECT_EQ(file.read_scalar("y"), (std::vector<double>{255.0, 0.0, 3.0, 7.0}));
  file.write_scalar("z", std::vector<double>{-1e9, 1e9, -2.5, limits<double>::quiet_NaN()});
  EXPECT_EQ(file.read_scalar("z"), (std::vector<double>{-32768.0, 32767.0, -3.0, 0.0}));
}

TEST(PlyFileTest, MissingOrListAttributesNameThemselves) {
  auto file = PlyFile::parse(every_type_file(false), "every.ply");
  EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)file.read_scalar("w"); }), {"every.ply", "'w'"}));
  EXPECT_TRUE(contains_all(message_of<InputError>([&] { file.write_scalar("w", std::vector<double>(3)); }),
                           {"every.ply", "'w'"}));
  EXPECT_TRUE(
      contains_all(message_of<InputError>([&] { (void)file.read_scalar("vi"); }), {"every.ply", "'vi'", "list"}));
  EXPECT_THROW(file.write_scalar("x", std::vector<double>(2)), std::invalid_argument);
}

TEST(PlyFileTest, CloneIsIndependent) {
  auto file = PlyFile::parse(every_type_file(false), "every.ply");
  const auto copy = file.clone();
  file.write_scalar("y", std::vector<double>{1.0, 2.0, 3.0});
  EXPECT_EQ(copy->read_scalar("y")[1], -1.5);
  EXPECT_EQ(copy->format(), FileFormat::Ply);
}

// ----------------------------------------------------------------------------------------
// Building from scratch (the asset generator's path)

TEST(PlyBuild, GridPlateWithQuadFaces) {
  // A 3 x 2 grid of vertices, 2 quads: the shape of the asset generator's plate.
  constexpr std::size_t columns = 3;
  constexpr std::size_t rows = 2;
  std::vector<float> x, y, z;
  for (std::size_t j = 0; j < rows; ++j) {
    for (std::size_t i = 0; i < columns; ++i) {
      x.push_back(static_cast<float>(i));
      y.push_back(static_cast<float>(j));
      z.push_back(0.0f);
    }
  }
  std::vector<std::int32_t> quads{0, 1, 4, 3, 1, 2, 5, 4};
  PlyFile file(PlyEncoding::BinaryLittleEndian);
  file.add_comment("grid plate");
  auto& vertex = file.add_element("vertex", columns * rows);
  auto& face = file.add_element("face", 2);  // vertex stays valid
  vertex.add_property("x", Column(x));
  vertex.add_property("y", Column(y));
  vertex.add_property("z", Column(z));
  face.add_list_property("vertex_indices", ScalarType::UInt8, 4, Column(quads));

  const auto bytes = file.serialize();
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment grid plate\n"
      "element vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  EXPECT_EQ(to_text(bytes).substr(0, header.size()), header);
  // 6 vertices of 12 bytes, 2 faces of 1 + 16 bytes.
  EXPECT_EQ(bytes.size(), header.size() + std::size_t{6 * 12 + 2 * 17});

  const auto again = PlyFile::parse(bytes, "plate.ply");
  EXPECT_EQ(again.point_count(), 6u);
  expect_list(*again.find_element("face"), "vertex_indices", ScalarType::UInt8,
              std::vector<std::vector<std::int32_t>>{{0, 1, 4, 3}, {1, 2, 5, 4}});
}

TEST(PlyBuild, RejectsInconsistentInput) {
  PlyFile file;
  auto& vertex = file.add_element("vertex", 2);
  EXPECT_THROW(file.add_element("vertex", 1), std::invalid_argument);
  EXPECT_THROW(file.add_element("two words", 1), std::invalid_argument);
  EXPECT_THROW(vertex.add_property("x", Column(ScalarType::Float32, 3)), std::invalid_argument);
  vertex.add_property("x", Column(ScalarType::Float32, 2));
  EXPECT_THROW(vertex.add_property("x", Column(ScalarType::Float32, 2)), std::invalid_argument);
  // 256 values in one row do not fit a uchar count.
  EXPECT_THROW(vertex.add_list_property("l", ScalarType::UInt8, std::vector<std::uint64_t>{0, 256, 256},
                                        Column(ScalarType::Int32, 256)),
               std::invalid_argument);
  EXPECT_THROW(vertex.add_list_property("l", ScalarType::Float32, 1, Column(ScalarType::Int32, 2)),
               std::invalid_argument);
  EXPECT_THROW(vertex.add_list_property("l", ScalarType::UInt8, std::vector<std::uint64_t>{0, 2, 1},
                                        Column(ScalarType::Int32, 1)),
               std::invalid_argument);
  EXPECT_THROW(file.add_comment("two\nlines"), std::invalid_argument);
  // Replacing a column by one of another size is caught when writing.
  vertex.find("x")->values() = Column(ScalarType::Float32, 5);
  EXPECT_THROW((void)file.serialize(), std::logic_error);
}

TEST(PlyBuild, RemovingPropertiesAndElements) {
  auto file = PlyFile::parse(every_type_file(true), "every.ply");
  auto& vertex = *file.find_element("vertex");
  EXPECT_TRUE(vertex.remove_property("vi"));
  EXPECT_FALSE(vertex.remove_property("vi"));
  EXPECT_TRUE(file.remove_element("face"));
  EXPECT_FALSE(file.remove_element("face"));
  const auto again = PlyFile::parse(file.serialize(), "again.ply");
  EXPECT_EQ(again.find_element("face"), nullptr);
  EXPECT_FALSE(again.has_attribute("vi"));
  EXPECT_EQ(again.read_scalar("b32"), file.read_scalar("b32"));
  EXPECT_NE(again.find_element("edge"), nullptr);
}

// Properties and elements are found by name through an index (a header may have 10^5 of
// them): after a removal in the middle, every later one must still be found as itself,
// and a name removed can be added again, at the end.
TEST(PlyBuild, FindingByNameAfterRemovals) {
  PlyFile file;
  for (const char* name : {"vertex", "e1", "e2", "e3"}) file.add_element(name, 1);
  auto& vertex = *file.find_element("vertex");
  for (const char* name : {"x", "y", "z", "a", "b"}) vertex.add_property(name, Column(ScalarType::Float32, 1));
  EXPECT_TRUE(vertex.remove_property("y"));
  for (const char* name : {"x", "z", "a", "b"}) {
    ASSERT_NE(vertex.find(name), nullptr) << name;
    EXPECT_EQ(vertex.find(name)->name(), name);
  }
  EXPECT_EQ(vertex.find("y"), nullptr);
  vertex.add_property("y", Column(ScalarType::Float64, 1));
  EXPECT_EQ(vertex.find("y")->type(), ScalarType::Float64);
  EXPECT_EQ(&vertex.properties().back(), vertex.find("y"));
  EXPECT_TRUE(file.remove_element("e1"));
  EXPECT_EQ(file.find_element("e2")->name(), "e2");
  EXPECT_EQ(file.find_element("e3")->name(), "e3");
  EXPECT_EQ(file.find_element("e1"), nullptr);
  file.add_element("e1", 7);
  EXPECT_EQ(file.find_element("e1")->count(), 7u);
  EXPECT_EQ(&file.elements().back(), file.find_element("e1"));
  // A copy finds its own properties, not the original's.
  const PlyFile copy = file;
  EXPECT_EQ(copy.find_element("vertex")->find("a"), &copy.find_element("vertex")->properties()[2]);
}

TEST(PlyBuild, ReplacingAColumnsTypeChangesTheHeader) {
  auto file = PlyFile::parse(every_type_file(false), "every.ply");
  auto& x = file.find_element("vertex")->find("x")->values();
  x = Column::from_doubles(ScalarType::Float64, x.to_doubles());
  const auto again = PlyFile::parse(file.serialize(), "again.ply");
  EXPECT_EQ(again.find_element("vertex")->find("x")->type(), ScalarType::Float64);
  EXPECT_EQ(again.read_scalar("x"), file.read_scalar("x"));
}

// ----------------------------------------------------------------------------------------
// Errors: InputError, one line, "<source>: <what>"

struct BadText {
  std::string name;
  std::string text;
  std::vector<std::string_view> pieces;
};

const std::string xyz_header = "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n";

TEST(PlyErrors, BadTextNamesTheFileAndTheProblem) {
  const std::vector<BadText> cases = {
      {"not ply", "PLY\nformat ascii 1.0\nend_header\n", {"scan.ply: ", "missing 'ply' magic"}},
      {"empty", "", {"scan.ply: ", "missing 'ply' magic"}},
      {"no end_header", "ply\nformat ascii 1.0\n" + xyz_header, {"scan.ply: ", "missing end_header"}},
      {"unknown type",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\n",
       {"scan.ply: line 4: unknown property type 'flaot'"}},
      {"unknown list type",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar integer i\n",
       {"scan.ply: line 4: unknown property type 'integer'"}},
      {"float count",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int i\n",
       {"scan.ply: line 4: ", "'float'", "not an integer type"}},
      {"bad format", "ply\nformat ascii\nend_header\n", {"scan.ply: line 2: bad format line"}},
      {"bad encoding",
       "ply\nformat binary_middle_endian 1.0\nend_header\n",
       {"scan.ply: line 2: bad format line", "'binary_middle_endian'"}},
      {"bad version", "ply\nformat ascii 2.0\nend_header\n", {"scan.ply: line 2: bad format line", "'2.0'"}},
      {"no format", "ply\nend_header\n", {"scan.ply: ", "missing format line"}},
      {"two formats", "ply\nformat ascii 1.0\nformat ascii 1.0\n", {"scan.ply: line 3: ", "second format"}},
      {"bad count", "ply\nformat ascii 1.0\nelement vertex -2\n", {"scan.ply: line 3: ", "count '-2'"}},
      {"property first",
       "ply\nformat ascii 1.0\nproperty float x\n",
       {"scan.ply: line 3: ", "property before any element"}},
      {"duplicate property",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty int x\n",
       {"scan.ply: line 5: ", "second property 'x'"}},
      {"duplicate element",
       "ply\nformat ascii 1.0\nelement vertex 1\nelement vertex 1\n",
       {"scan.ply: line 4: ", "second element named 'vertex'"}},
      {"unknown keyword",
       "ply\nformat ascii 1.0\nelemnt vertex 1\n",
       {"scan.ply: line 3: ", "unknown header keyword 'elemnt'"}},
      {"no vertex",
       "ply\nformat ascii 1.0\nelement point 0\nproperty float x\nend_header\n",
       {"scan.ply: ", "no 'vertex' element"}},
      {"no y",
       "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float z\nend_header\n",
       {"scan.ply: ", "element 'vertex' has no property 'y'"}},
      {"list x",
       "ply\nformat ascii 1.0\nelement vertex 0\nproperty list uchar float x\n"
       "property float y\nproperty float z\nend_header\n",
       {"scan.ply: ", "'x'", "is a list"}},
      {"too few rows",
       "ply\nformat ascii 1.0\n" + xyz_header + "end_header\n1 2 3\n",
       {"scan.ply: line 8: ", "truncated", "element 'vertex'", "after 1 of 2 rows"}},
      {"partial row",
       "ply\nformat ascii 1.0\n" + xyz_header + "end_header\n1 2 3\n4 5\n",
       {"scan.ply: line 9: ", "truncated", "after 1 of 2 rows"}},
      {"too many rows",
       "ply\nformat ascii 1.0\n" + xyz_header + "end_header\n1 2 3\n4 5 6\n7 8 9\n",
       {"scan.ply: line 10: ", "data after the last element", "'7'"}},
      {"not a number",
       "ply\nformat ascii 1.0\n" + xyz_header + "end_header\n1 2 3\n4 five 6\n",
       {"scan.ply: line 9: 'five' is not a number", "'y'", "'vertex'"}},
      {"not an integer",
       "ply\nformat ascii 1.0\n" + xyz_header + "property uchar red\nend_header\n1 2 3 4\n4 5 6 1.5\n",
       {"scan.ply: line 10: '1.5' is not an integer", "'red'"}},
      {"uchar range",
       "ply\nformat ascii 1.0\n" + xyz_header + "property uchar red\nend_header\n1 2 3 256\n4 5 6 1\n",
       {"scan.ply: line 9: '256' is out of range for uchar", "'red'"}},
      {"char range",
       "ply\nformat ascii 1.0\n" + xyz_header + "property char c\nend_header\n1 2 3 -129\n4 5 6 1\n",
       {"scan.ply: line 9: '-129' is out of range for char"}},
      {"uint negative",
       "ply\nformat ascii 1.0\n" + xyz_header + "property uint u\nend_header\n1 2 3 -1\n4 5 6 1\n",
       {"scan.ply: line 9: '-1' is not an integer"}},
      {"float range",
       "ply\nformat ascii 1.0\n" + xyz_header + "end_header\n1 2 1e39\n4 5 6\n",
       {"scan.ply: line 8: '1e39' is out of range for float", "'z'"}},
      {"double range",
       "ply\nformat ascii 1.0\n" + xyz_header + "property double d\nend_header\n1 2 3 1e999\n4 5 6 1\n",
       {"scan.ply: line 9: '1e999' is out of range for double"}},
      {"negative list count",
       "ply\nformat ascii 1.0\n" + xyz_header +
           "element face 1\nproperty list char int v\nend_header\n1 2 3\n4 5 6\n-3 1 2 3\n",
       {"scan.ply: line 12: negative list count -3", "'v'", "'face'"}},
      {"absurd list count",
       "ply\nformat ascii 1.0\n" + xyz_header +
           "element face 1\nproperty list uint int v\nend_header\n1 2 3\n4 5 6\n4000000000 1 2\n",
       {"scan.ply: line 12: list count 4000000000 is more than the rest of the file holds"}},
      {"absurd row count",
       "ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n1 2 3\n",
       {"scan.ply: ", "truncated", "1000000000000 rows"}},
  };
  for (const auto& bad : cases) {
    SCOPED_TRACE(bad.name);
    const auto message = message_of<InputError>([&] { (void)PlyFile::parse(to_bytes(bad.text), "scan.ply"); });
    for (const auto piece : bad.pieces) {
      EXPECT_NE(message.find(piece), std::string::npos) << "'" << piece << "' not in: " << message;
    }
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

// The counts cannot tell a last ASCII value cut short ("0.5" to "0.") from a complete one,
// so a complete file ends with a line break (or other white space) after its last value.
TEST(PlyErrors, AsciiDataMustEndWithALineBreak) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  EXPECT_EQ(message_of<InputError>([&] { (void)PlyFile::parse(to_bytes(header + "0 0 0\n1 2 0."), "cut.ply"); }),
            "cut.ply: line 9: the last value does not end with a line break: the file may have been cut short "
            "(a complete file ends with one)");
  EXPECT_EQ(PlyFile::parse(to_bytes(header + "0 0 0\n1 2 0.5 "), "c.ply").point_count(), 2u);
  EXPECT_EQ(PlyFile::parse(to_bytes(header + "0 0 0\n1 2 0.5\r\n"), "c.ply").point_count(), 2u);
}

TEST(PlyErrors, TruncatedBinarySaysHowManyBytesAreMissing) {
  // 100 vertices of three floats: 1200 bytes, none present.
  const auto message = message_of<InputError>([] {
    (void)PlyFile::parse(to_bytes("ply\nformat binary_little_endian 1.0\nelement vertex 100\n"
                                  "property float x\nproperty float y\nproperty float z\n"
                                  "end_header\n"),
                         "scan.ply");
  });
  EXPECT_EQ(message, "scan.ply: truncated: element 'vertex' needs 1200 bytes more");
}

TEST(PlyErrors, BinaryCountMismatchesAreCaught) {
  const std::string header =
      "ply\nformat binary_big_endian 1.0\nelement vertex 1\n"
      "property float x\nproperty float y\nproperty float z\n";
  {
    // One spare float after the last element: the counts are wrong.
    ByteBuilder b(true);
    b.text(header + "end_header\n").put(1.0f).put(2.0f).put(3.0f).put(4.0f);
    EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)PlyFile::parse(b.bytes(), "scan.ply"); }),
                             {"scan.ply: 4 bytes after the last element"}));
  }
  {
    // A face row says 3 indices, the file holds 2.
    ByteBuilder b(true);
    b.text(header + "element face 1\nproperty list uchar int v\nend_header\n");
    b.put(1.0f).put(2.0f).put(3.0f).put(std::uint8_t{3}).put(std::int32_t{0}).put(std::int32_t{1});
    EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)PlyFile::parse(b.bytes(), "scan.ply"); }),
                             {"scan.ply: truncated: element 'face' needs 4 bytes more", "row 0"}));
  }
  {
    // A negative count in a signed count type.
    ByteBuilder b(true);
    b.text(header + "element face 1\nproperty list char int v\nend_header\n");
    b.put(1.0f).put(2.0f).put(3.0f).put(std::int8_t{-1});
    EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)PlyFile::parse(b.bytes(), "scan.ply"); }),
                             {"scan.ply: ", "'face'", "negative list count -1"}));
  }
  {
    // An absurd count (4 billion ints) in a tiny file: an error, not a 16 GB allocation.
    ByteBuilder b(true);
    b.text(header + "element face 1\nproperty list uint int v\nend_header\n");
    b.put(1.0f).put(2.0f).put(3.0f).put(std::uint32_t{4000000000u}).put(std::int32_t{0});
    EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)PlyFile::parse(b.bytes(), "scan.ply"); }),
                             {"scan.ply: truncated: element 'face' needs 15999999996 bytes more"}));
  }
  {
    // A row count whose byte size overflows 64 bits.
    ByteBuilder b(true);
    b.text(
        "ply\nformat binary_big_endian 1.0\nelement vertex 18446744073709551615\n"
        "property double x\nproperty double y\nproperty double z\nend_header\n");
    EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)PlyFile::parse(b.bytes(), "scan.ply"); }),
                             {"scan.ply: truncated: element 'vertex'", "more bytes than any file holds"}));
  }
  {
    // Many list rows claimed, few bytes present: refused before anything is reserved.
    ByteBuilder b(true);
    b.text(header + "element face 9000000000000\nproperty list uchar int v\nend_header\n");
    b.put(1.0f).put(2.0f).put(3.0f);
    EXPECT_TRUE(contains_all(message_of<InputError>([&] { (void)PlyFile::parse(b.bytes(), "scan.ply"); }),
                             {"scan.ply: truncated: element 'face' needs 9000000000000 bytes more"}));
  }
}

TEST(PlyErrors, MissingFileIsAnIoError) {
  const auto folder = test_support::scratch_folder("ply_missing");
  EXPECT_EQ(message_of<IoError>([&] { (void)PlyFile::load(folder / "none.ply"); }),
            (folder / "none.ply").string() + ": cannot open: No such file or directory");
}

// ----------------------------------------------------------------------------------------
// Scale

std::vector<std::byte> cloud_file(std::size_t count) {
  ByteBuilder b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(count) +
         "\nproperty float x\nproperty float y\nproperty float z\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n");
  for (std::size_t i = 0; i < count; ++i) {
    const auto f = static_cast<float>(i);
    b.put(f).put(-f).put(f * 0.5f);
    b.put(static_cast<std::uint8_t>(i)).put(static_cast<std::uint8_t>(i >> 8)).put(std::uint8_t{7});
  }
  return b.bytes();
}

TEST(PlyScale, HundredThousandPointsParseQuickly) {
  // Linear work is a few milliseconds; an O(n^2) step would take minutes. The bound is
  // loose for a busy machine and a sanitizer build.
  const auto bytes = cloud_file(100000);
  const auto start = std::chrono::steady_clock::now();
  const auto file = PlyFile::parse(bytes, "cloud.ply");
  const auto out = file.serialize();
  const auto seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(file.point_count(), 100000u);
  EXPECT_EQ(file.read_scalar("y")[99999], -99999.0);
  EXPECT_EQ(out, bytes);
  EXPECT_LT(seconds, 2.0);

  // The same through ASCII.
  auto ascii = file;
  ascii.set_encoding(PlyEncoding::Ascii);
  const auto text_start = std::chrono::steady_clock::now();
  const auto again = PlyFile::parse(ascii.serialize(), "cloud.ply");
  const auto text_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - text_start).count();
  EXPECT_EQ(again.read_scalar("red"), file.read_scalar("red"));
  EXPECT_LT(text_seconds, 5.0);
}

// ----------------------------------------------------------------------------------------
// Meshes: the face element.

// Four vertices of a unit square and its apex; a triangle and a quad with two face
// properties around the index list.
const std::string mesh_ply =
    "ply\nformat ascii 1.0\n"
    "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 2\nproperty uchar red\nproperty list uchar int vertex_indices\nproperty float quality\n"
    "end_header\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n"
    "200 3 0 1 4 0.5\n"
    "10 4 0 1 2 3 0.25\n";

TEST(PlyMesh, PolygonsAreTheFaceIndexList) {
  const auto file = PlyFile::parse(to_bytes(mesh_ply), "mesh.ply");
  const Polygons polygons = file.polygons();
  ASSERT_EQ(polygons.size(), 2u);
  EXPECT_EQ(polygons.offsets, (std::vector<std::size_t>{0, 3, 7}));
  EXPECT_EQ(polygons.indices, (std::vector<std::uint32_t>{0, 1, 4, 0, 1, 2, 3}));
  EXPECT_EQ(polygons.corners(1), 4u);
  // The scalar face properties, in file order; the index list is not one of them.
  EXPECT_EQ(file.face_attributes(), (std::vector<std::string>{"red", "quality"}));
  EXPECT_EQ(file.read_face_scalar("red"), (std::vector<double>{200, 10}));
  EXPECT_EQ(file.read_face_scalar("quality"), (std::vector<double>{0.5, 0.25}));
  EXPECT_EQ(message_of<InputError>([&] { (void)file.read_face_scalar("vertex_indices"); }),
            "mesh.ply: face attribute 'vertex_indices' is a list, not a scalar");
  EXPECT_EQ(message_of<InputError>([&] { (void)file.read_face_scalar("blue"); }), "mesh.ply: no face attribute 'blue'");
  // The faces go back out with the file.
  EXPECT_EQ(PlyFile::parse(file.serialize(), "again.ply").polygons().indices, polygons.indices);
}

// The other spelling, an unsigned index type, binary big-endian.
TEST(PlyMesh, VertexIndexSpellingInBinary) {
  ByteBuilder b(/*big_endian=*/true);
  b.text(
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\n"
      "property double x\nproperty double y\nproperty double z\n"
      "element face 1\nproperty list uchar uint vertex_index\nend_header\n");
  for (int k = 0; k < 9; ++k) b.put(static_cast<double>(k));
  b.put(std::uint8_t{3}).put(std::uint32_t{2}).put(std::uint32_t{0}).put(std::uint32_t{1});
  const auto file = PlyFile::parse(b.bytes(), "tri.ply");
  EXPECT_EQ(file.polygons().indices, (std::vector<std::uint32_t>{2, 0, 1}));
  EXPECT_TRUE(file.face_attributes().empty());
}

TEST(PlyMesh, PointCloudHasNoFaces) {
  const auto file = PlyFile::parse(
      to_bytes("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list uchar int corners\nend_header\n0 0 0\n3 7 8 9\n"),
      "cloud.ply");
  // A face list under another name is kept as data, but is no index list (nor checked).
  EXPECT_EQ(file.polygons().size(), 0u);
  EXPECT_TRUE(file.face_attributes().empty());
  EXPECT_TRUE(
      contains_all(message_of<InputError>([&] { (void)file.read_face_scalar("red"); }), {"cloud.ply: ", "'red'"}));
  EXPECT_TRUE(file.indexed_normals().xyz.empty());
}

TEST(PlyMesh, FaceIndexOutOfRangeNamesTheFaceAndTheIndex) {
  const auto error_with = [](const std::string& list_type, const std::string& faces) {
    const std::string text =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 2\nproperty list uchar " +
        list_type +
        " vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n1 1 0\n0 1 0\n" +
        faces;
    return message_of<InputError>([&] { (void)PlyFile::parse(to_bytes(text), "mesh.ply"); });
  };
  // 4 is one past the last of the 4 vertices.
  EXPECT_EQ(error_with("int", "3 0 1 2\n3 0 2 4\n"), "mesh.ply: face 1 refers to vertex 4; the file has 4 vertices");
  EXPECT_EQ(error_with("int", "3 0 -1 2\n3 0 2 3\n"), "mesh.ply: face 0 refers to vertex -1; the file has 4 vertices");
  EXPECT_EQ(error_with("uint", "3 0 1 2\n4 0 1 2 4000000000\n"),
            "mesh.ply: face 1 refers to vertex 4000000000; the file has 4 vertices");
  EXPECT_EQ(error_with("float", "3 0 1 2\n3 0 1.5 2\n"),
            "mesh.ply: face 1 refers to vertex 1.5; the file has 4 vertices");
  // The last index that fits is fine.
  EXPECT_EQ(PlyFile::parse(to_bytes("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                    "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                    "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 1 2 3\n"),
                           "mesh.ply")
                .polygons()
                .indices,
            (std::vector<std::uint32_t>{1, 2, 3}));
}

}  // namespace
}  // namespace probedeform::io
