// pipeline/row_vectors.hpp: three float properties read into and written from interleaved
// doubles in one pass give the bits of PointFile::read_vec3_range / write_vec3_range, in a
// PLY's rows as read, in its columns, and where a property is a double (PointFile's own).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "io/column.hpp"
#include "io/ply.hpp"
#include "pipeline/row_vectors.hpp"

namespace probedeform::testing {
namespace {

constexpr std::size_t kPoints = 40000;  // a few tasks' worth

io::PlyFile normals_file(bool double_z) {
  io::PlyFile file;
  auto& vertex = file.add_element("vertex", kPoints);
  for (const char* name : {"x", "nx", "ny", "nz", "y", "z"}) {
    std::vector<float> values(kPoints);
    for (std::size_t i = 0; i < kPoints; ++i) values[i] = std::sin(static_cast<float>(i) * 0.37F + name[1]) * 3.0F;
    if (double_z && std::string(name) == "nz") {
      vertex.add_property(name, io::Column(std::vector<double>(values.begin(), values.end())));
    } else {
      vertex.add_property(name, io::Column(values));
    }
  }
  return file;
}

void expect_same(const io::PlyFile& a, const io::PlyFile& b) {
  for (const char* name : {"x", "nx", "ny", "nz", "y", "z"}) {
    const std::vector<double> x = a.read_scalar(name), y = b.read_scalar(name);
    EXPECT_EQ(std::memcmp(x.data(), y.data(), x.size() * sizeof(double)), 0) << name;
  }
}

TEST(RowVectors, ReadAndWriteAsPointFileDoes) {
  const std::array<std::string, 3> names = {"nx", "ny", "nz"};
  const fs::path dir = scratch("row_vectors");
  for (const bool double_z : {false, true}) {
    normals_file(double_z).save(dir / "n.ply");
    for (const bool rows : {true, false}) {
      SCOPED_TRACE(std::string(rows ? "rows" : "columns") + (double_z ? ", nz a double" : ""));
      io::PlyFile ours = rows ? io::PlyFile::load(dir / "n.ply") : normals_file(double_z);
      io::PlyFile theirs = ours;
      if (rows) {
        theirs = io::PlyFile::load(dir / "n.ply");
        ASSERT_TRUE(ours.find_element("vertex")->find("ny")->in_rows());
      }
      constexpr std::size_t kBegin = 7, kCount = kPoints - 20;
      std::vector<double> read(3 * kCount), expected(3 * kCount);
      read_vec3_rows(ours, names, kBegin, read);
      theirs.read_vec3_range(names, kBegin, expected);
      EXPECT_EQ(std::memcmp(read.data(), expected.data(), read.size() * sizeof(double)), 0);
      // Values to round, beyond float's range, NaN, and the smallest denormals.
      for (std::size_t i = 0; i < read.size(); ++i) read[i] = read[i] * 1.0000001 + 1e-9 * static_cast<double>(i);
      read[4] = 1e39;
      read[5] = -1e300;
      read[6] = std::numeric_limits<double>::quiet_NaN();
      read[7] = 1e-46;
      write_vec3_rows(ours, names, kBegin, read);
      theirs.write_vec3_range(names, kBegin, read);
      expect_same(ours, theirs);
      EXPECT_NE(ours.read_scalar("ny")[kBegin + 1], normals_file(double_z).read_scalar("ny")[kBegin + 1]);
    }
  }
}

}  // namespace
}  // namespace probedeform::testing
