// io/bulk_write.hpp: a large buffer after a header, through an AtomicFile, comes out byte
// for byte whether its address lets it go to the disk directly or not, and a disk that
// fills during the direct part leaves nothing behind.
#include "io/bulk_write.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "io/test_support.hpp"
#include "support/small_file_system.hpp"
#include "util/error.hpp"

namespace probedeform::io {
namespace {

// `size` bytes of a pattern that repeats at no block size, starting at `phase` bytes into a
// 4 KiB-aligned allocation.
struct Buffer {
  Buffer(std::size_t size, std::size_t phase)
      : memory(static_cast<std::byte*>(std::aligned_alloc(kDirectBlock, size + 2 * kDirectBlock)), &std::free),
        bytes(memory.get() + phase, size) {
    for (std::size_t i = 0; i < size; ++i) bytes[i] = static_cast<std::byte>((i * 7 + i / 4099) & 0xff);
  }
  std::unique_ptr<std::byte, decltype(&std::free)> memory;
  std::span<std::byte> bytes;
};

TEST(BulkWrite, AHeaderAndALargeBufferComeOutByteForByte) {
  const auto folder = test_support::scratch_folder("bulk_write");
  const std::string header = "ply\nformat binary_little_endian 1.0\nend_header\n";  // 47 bytes
  // 9 MiB + 123: a head before the first block, whole blocks, a tail after them. At phase
  // 47 the buffer meets the file's blocks (the direct path); at 0 and 1 it does not.
  for (const std::size_t phase : {header.size(), std::size_t{0}, std::size_t{1}}) {
    SCOPED_TRACE("phase " + std::to_string(phase));
    const Buffer buffer((std::size_t{9} << 20) + 123, phase);
    const auto path = folder / "out.bin";
    AtomicFile file(path);
    file.stream() << header;
    write_bulk(file, buffer.bytes, path.string());
    file.stream() << "after";  // the stream goes on where the buffer ended
    file.commit();
    const auto written = test_support::read_file(path);
    ASSERT_EQ(written.size(), header.size() + buffer.bytes.size() + 5);
    EXPECT_EQ(test_support::to_text(written).substr(0, header.size()), header);
    EXPECT_TRUE(std::equal(buffer.bytes.begin(), buffer.bytes.end(), written.begin() + header.size()));
    EXPECT_EQ(test_support::to_text(written).substr(written.size() - 5), "after");
  }
}

TEST(BulkWrite, ASmallBufferIsAnOrdinaryWrite) {
  const auto folder = test_support::scratch_folder("bulk_write_small");
  const Buffer buffer(10000, 0);
  const auto path = folder / "small.bin";
  AtomicFile file(path);
  write_bulk(file, buffer.bytes, path.string());
  file.commit();
  const auto written = test_support::read_file(path);
  EXPECT_TRUE(std::equal(buffer.bytes.begin(), buffer.bytes.end(), written.begin(), written.end()));
}

// Whether the file system under `folder` takes O_DIRECT writes (tmpfs does from Linux 6.6;
// before, the direct part falls back to ordinary writes, and the test below checks those).
bool takes_direct_writes(const std::filesystem::path& folder) {
  const auto probe = folder / "direct_probe";
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_DIRECT, 0600);
  if (fd >= 0) ::close(fd);
  std::filesystem::remove(probe);
  return fd >= 0;
}

// 9 MiB meant for a 4 MiB disk, at the phase that takes the direct path: the system's reason
// naming the destination, and once the uncommitted file is dropped nothing is left.
TEST(BulkWrite, ADiskThatFillsDuringTheDirectPartLeavesNothing) {
  const auto folder = test_support::scratch_folder("bulk_write_full") / "disk";
  std::filesystem::create_directories(folder);
  const probedeform::testing::SmallFileSystem disk(folder, "4m");
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  if (!takes_direct_writes(folder)) std::printf("note: this kernel's tmpfs refuses O_DIRECT; the fallback is tested\n");
  const std::string header = "ply\nformat binary_little_endian 1.0\nend_header\n";
  const Buffer buffer((std::size_t{9} << 20) + 123, header.size());
  const auto path = folder / "out.bin";
  {
    AtomicFile file(path);
    file.stream() << header;
    try {
      write_bulk(file, buffer.bytes, path.string());
      FAIL() << "9 MiB fitted on a 4 MiB disk";
    } catch (const EnvironmentError& error) {
      const std::string what = error.what();
      EXPECT_NE(what.find(path.string()), std::string::npos) << what;
      EXPECT_NE(what.find("No space left on device"), std::string::npos) << what;
    }
  }
  EXPECT_TRUE(std::filesystem::is_empty(folder));
}

}  // namespace
}  // namespace probedeform::io
