// Positions handed over (write_positions) are moved in their own memory, which the move
// overwrites on the way (the new offsets in voxels take its first half): the file must
// come out byte for byte as when the positions are only lent (write_vec3), and the content
// UUID must follow the content alone.
#include <gtest/gtest.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "io/test_support.hpp"
#include "util/huge_page_allocator.hpp"
#include "vdb/vdb_fixture.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform::vdb {
namespace {

namespace fs = std::filesystem;
namespace fx = probedeform::testing;
using io::test_support::read_file;

const std::array<std::string, 3> kPositionNames = {"x", "y", "z"};
// More points than the move places in order before it goes parallel (2^16), so that the
// blocks that overwrite positions read by earlier blocks are exercised.
constexpr std::size_t kPoints = 150'000;
// The UUID's place in a .vdb header: after the magic, the versions and the offsets flag.
constexpr std::size_t kUuidOffset = 21, kUuidLength = 36;

fs::path test_folder() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return io::test_support::scratch_folder(std::string(info->test_suite_name()) + "." + info->name());
}

// A move that takes points across voxels and leaves, differently per point.
std::vector<double> moved(std::vector<double> xyz) {
  for (std::size_t p = 0; p < xyz.size() / 3; ++p) {
    double* at = &xyz[3 * p];
    const double x = at[0], y = at[1], z = at[2];
    at[0] = 1.3 * x + 0.4 * std::sin(3.0 * y) + 0.05;
    at[1] = 0.9 * y - 0.2 * z;
    at[2] = z + 0.7 * std::cos(2.0 * x);
  }
  return xyz;
}

std::string uuid_of(const std::vector<std::byte>& bytes) {
  std::string uuid;
  for (std::size_t i = kUuidOffset; i < kUuidOffset + kUuidLength; ++i) uuid += static_cast<char>(bytes[i]);
  return uuid;
}

class HandOverPositions : public ::testing::TestWithParam<std::string> {};

TEST_P(HandOverPositions, GiveTheBytesOfLentOnes) {
  const fs::path folder = test_folder();
  fx::write_codec_zoo(folder / "zoo.vdb", {.position_codec = GetParam(), .point_count = kPoints});
  auto lent = VdbPointFile::load(folder / "zoo.vdb");
  auto handed = VdbPointFile::load(folder / "zoo.vdb");
  const std::vector<double> target = moved(lent->read_vec3(kPositionNames));

  lent->write_vec3(kPositionNames, target);
  HugePageVector<double> positions(target.begin(), target.end());
  handed->write_positions(std::move(positions));
  EXPECT_TRUE(positions.empty()) << "the handed-over positions were not released";

  // Both in memory: the same positions, in the same (new) order.
  const std::vector<double> lent_xyz = lent->read_vec3(kPositionNames), handed_xyz = handed->read_vec3(kPositionNames);
  ASSERT_EQ(lent_xyz.size(), handed_xyz.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < lent_xyz.size(); ++i) differing += lent_xyz[i] != handed_xyz[i];
  EXPECT_EQ(differing, 0u) << "of " << lent_xyz.size() << " coordinates";
  // And on disk, every byte (the UUID included: it comes from the content).
  lent->save(folder / "lent.vdb");
  handed->save(folder / "handed.vdb");
  const std::vector<std::byte> lent_bytes = read_file(folder / "lent.vdb");
  EXPECT_TRUE(lent_bytes == read_file(folder / "handed.vdb")) << "the two files differ";
  // The move happened: the file differs from the input beyond its UUID.
  const std::vector<std::byte> input = read_file(folder / "zoo.vdb");
  EXPECT_NE(uuid_of(input), uuid_of(lent_bytes));
}

INSTANTIATE_TEST_SUITE_P(PositionCodecs, HandOverPositions, ::testing::Values("null", "fxpt16"));

TEST(ContentUuid, FollowsTheContentAlone) {
  const fs::path folder = test_folder();
  fx::write_codec_zoo(folder / "zoo.vdb", {.point_count = 2000});
  auto file = VdbPointFile::load(folder / "zoo.vdb");
  file->save(folder / "a.vdb");
  file->save(folder / "b.vdb");
  const std::vector<std::byte> a = read_file(folder / "a.vdb");
  // OpenVDB writes a random UUID: two saves of the same grids would differ there.
  EXPECT_TRUE(a == read_file(folder / "b.vdb"));
  const std::string uuid = uuid_of(a);
  for (std::size_t i = 0; i < uuid.size(); ++i) {
    const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
    EXPECT_TRUE(dash ? uuid[i] == '-' : std::isxdigit(static_cast<unsigned char>(uuid[i]))) << uuid;
  }
  // One point one code over: another UUID.
  std::vector<double> xyz = file->read_vec3(kPositionNames);
  xyz[0] += 0.05;
  file->write_vec3(kPositionNames, xyz);
  file->save(folder / "c.vdb");
  EXPECT_NE(uuid, uuid_of(read_file(folder / "c.vdb")));
}

}  // namespace
}  // namespace probedeform::vdb
