#include "io/point_conversion.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "io/test_support.hpp"
#include "util/error.hpp"

namespace probedeform::io {
namespace {

using test_support::same_bits;
using test_support::to_bytes;

template <class T>
using limits = std::numeric_limits<T>;

// A point file that is neither PLY nor XYZ (as a VDB file is to this folder): named
// columns of any type, and one list attribute that PointFile cannot read as scalars.
class ColumnsFile final : public PointFile {
 public:
  explicit ColumnsFile(std::vector<std::pair<std::string, Column>> columns) : columns_(std::move(columns)) {}

  FileFormat format() const override { return FileFormat::Vdb; }
  std::size_t point_count() const override { return columns_.front().second.size(); }
  std::vector<AttributeInfo> attributes() const override {
    std::vector<AttributeInfo> out;
    for (const auto& [name, column] : columns_) out.push_back({name, column.type(), false});
    out.push_back({"indices", ScalarType::Int32, true});
    return out;
  }
  std::vector<double> read_scalar(std::string_view name) const override {
    for (const auto& [own, column] : columns_) {
      if (own == name) return column.to_doubles();
    }
    throw InputError("columns: no attribute " + std::string(name));
  }
  void write_scalar(std::string_view, std::span<const double>) override {}
  void save(const std::filesystem::path&) const override {}
  std::string describe() const override { return "columns"; }
  std::vector<std::string> extra_content() const override { return {}; }
  std::unique_ptr<PointFile> clone() const override { return std::make_unique<ColumnsFile>(*this); }

 private:
  std::vector<std::pair<std::string, Column>> columns_;
};

template <class T>
void expect_same_column(const PlyElement& vertex, const std::string& name, const std::vector<T>& expected) {
  const PlyProperty* property = vertex.find(name);
  ASSERT_NE(property, nullptr) << name;
  ASSERT_EQ(property->type(), scalar_type_of<T>()) << name;
  const auto values = property->values().values<T>();
  ASSERT_EQ(values.size(), expected.size()) << name;
  for (std::size_t i = 0; i < values.size(); ++i)
    EXPECT_TRUE(same_bits(values[i], expected[i])) << name << "[" << i << "]";
}

// Each type's extremes and the values that a detour through another type would change:
// -0.0, a float denormal, 0.1 (not a float), the largest uint32 (not an int32).
const std::vector<std::int8_t> kInt8 = {limits<std::int8_t>::min(), -1, limits<std::int8_t>::max()};
const std::vector<std::uint8_t> kUInt8 = {0, 128, 255};
const std::vector<std::int16_t> kInt16 = {limits<std::int16_t>::min(), 0, limits<std::int16_t>::max()};
const std::vector<std::uint16_t> kUInt16 = {0, 40000, 65535};
const std::vector<std::int32_t> kInt32 = {limits<std::int32_t>::min(), 7, limits<std::int32_t>::max()};
const std::vector<std::uint32_t> kUInt32 = {0, 3000000000u, limits<std::uint32_t>::max()};
const std::vector<float> kFloat = {-0.0f, limits<float>::denorm_min(), limits<float>::max()};
const std::vector<double> kDouble = {0.1, -limits<double>::max(), 1e-310};

ColumnsFile every_type_columns() {
  return ColumnsFile({{"x", Column(kFloat)},
                      {"y", Column(kDouble)},
                      {"z", Column(kFloat)},
                      {"c", Column(kInt8)},
                      {"uc", Column(kUInt8)},
                      {"s", Column(kInt16)},
                      {"us", Column(kUInt16)},
                      {"i", Column(kInt32)},
                      {"ui", Column(kUInt32)}});
}

TEST(PlyFromPoints, EveryScalarKeepsItsTypeOrderAndBits) {
  const ColumnsFile source = every_type_columns();
  const PlyFile ply = ply_from_points(source);
  EXPECT_EQ(ply.encoding(), PlyEncoding::BinaryLittleEndian);
  ASSERT_EQ(ply.elements().size(), 1u);
  const PlyElement& vertex = *ply.find_element("vertex");
  EXPECT_EQ(vertex.count(), 3u);
  // The source's order, without the list (PointFile has no way to read it).
  std::vector<std::string> names;
  for (const auto& property : vertex.properties()) names.push_back(property.name());
  EXPECT_EQ(names, (std::vector<std::string>{"x", "y", "z", "c", "uc", "s", "us", "i", "ui"}));
  EXPECT_EQ(attributes_lost_in(source, FileFormat::Ply), std::vector<std::string>{"indices"});

  // Through the file's bytes too: what is saved reads back the same.
  const PlyFile reread = PlyFile::parse(ply.serialize(), "reread.ply");
  for (const PlyFile* file : {&ply, &reread}) {
    const PlyElement& v = *file->find_element("vertex");
    expect_same_column(v, "x", kFloat);
    expect_same_column(v, "y", kDouble);
    expect_same_column(v, "c", kInt8);
    expect_same_column(v, "uc", kUInt8);
    expect_same_column(v, "s", kInt16);
    expect_same_column(v, "us", kUInt16);
    expect_same_column(v, "i", kInt32);
    expect_same_column(v, "ui", kUInt32);
  }
}

TEST(PlyFromPoints, PlySourceIsCopiedWhole) {
  // Comments, a list on the vertices, another element, ASCII: a PLY source is copied, so
  // nothing is lost and the text comes back as it was.
  const std::string text =
      "ply\nformat ascii 1.0\ncomment scanned\nelement vertex 2\n"
      "property float x\nproperty float y\nproperty float z\nproperty uchar red\n"
      "property list uchar int neighbours\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n0 0 0 255 1 1\n1 0 0 3 1 0\n2 0 1\n";
  const PlyFile source = PlyFile::parse(to_bytes(text), "scan.ply");
  const PlyFile ply = ply_from_points(source);
  EXPECT_EQ(test_support::to_text(ply.serialize()), text);
  EXPECT_EQ(ply.encoding(), PlyEncoding::Ascii);
  EXPECT_TRUE(attributes_lost_in(source, FileFormat::Ply).empty());
}

TEST(PlyFromPoints, BinaryPlySourceIsTheSameBytes) {
  PlyFile built;
  PlyElement& vertex = built.add_element("vertex", 3);
  vertex.add_property("x", Column(kFloat));
  vertex.add_property("y", Column(kFloat));
  vertex.add_property("z", Column(kFloat));
  vertex.add_property("ui", Column(kUInt32));
  built.add_element("face", 1).add_list_property("vertex_indices", ScalarType::UInt8, 3,
                                                 Column(std::vector<std::int32_t>{0, 1, 2}));
  built.add_comment("kept");
  const auto bytes = built.serialize();
  EXPECT_EQ(ply_from_points(PlyFile::parse(bytes, "built.ply")).serialize(), bytes);
}

TEST(XyzFromPoints, RoundTripsThroughPly) {
  // XYZ -> PLY -> XYZ: Float64 columns both ways, so the text comes back exactly.
  const std::string text = "0.1 -2 3e-300 0 0 1\n1e+300 0.30000000000000004 -0 1 0 0\n";
  const XyzFile source = XyzFile::parse(to_bytes(text), "normals.xyz");
  const PlyFile ply = ply_from_points(source);
  for (const auto& attribute : ply.attributes()) EXPECT_EQ(attribute.type, ScalarType::Float64) << attribute.name;
  EXPECT_TRUE(attributes_lost_in(ply, FileFormat::Xyz).empty());
  const XyzFile back = xyz_from_points(ply);
  EXPECT_TRUE(back.has_normals());
  EXPECT_EQ(back.serialize(), text);
  EXPECT_EQ(xyz_from_points(source).serialize(), text);
}

TEST(XyzFromPoints, KeepsPositionsAndWholeNormalsOnly) {
  // nx ny nz are normals only as a triple; without nz, nx and ny are lost like any other
  // attribute.
  const ColumnsFile no_nz({{"x", Column(kFloat)},
                           {"y", Column(kFloat)},
                           {"z", Column(kFloat)},
                           {"nx", Column(kFloat)},
                           {"ny", Column(kFloat)},
                           {"red", Column(kUInt8)}});
  const XyzFile xyz = xyz_from_points(no_nz);
  EXPECT_FALSE(xyz.has_normals());
  EXPECT_EQ(xyz.read_scalar("x"), Column(kFloat).to_doubles());
  EXPECT_EQ(attributes_lost_in(no_nz, FileFormat::Xyz), (std::vector<std::string>{"nx", "ny", "red", "indices"}));

  const ColumnsFile with_normals({{"x", Column(kFloat)},
                                  {"y", Column(kFloat)},
                                  {"z", Column(kFloat)},
                                  {"nz", Column(kDouble)},
                                  {"ny", Column(kFloat)},
                                  {"nx", Column(kFloat)}});
  const XyzFile normals = xyz_from_points(with_normals);
  EXPECT_TRUE(normals.has_normals());
  EXPECT_EQ(normals.read_scalar("nz"), kDouble);
  EXPECT_EQ(attributes_lost_in(with_normals, FileFormat::Xyz), std::vector<std::string>{"indices"});
}

TEST(AttributesLostIn, OnlyPlyAndXyzAreTargets) {
  EXPECT_THROW((void)attributes_lost_in(every_type_columns(), FileFormat::Vdb), std::invalid_argument);
}

}  // namespace
}  // namespace probedeform::io
