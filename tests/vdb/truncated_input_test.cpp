// A .vdb file cut short or with bytes flipped: VdbPointFile::load (and check_header, what
// a frame sequence reads of every frame first) must fail with an InputError naming the
// file, never read an empty or partial cache, never crash. OpenVDB itself read a file cut
// inside its header (4 to 61 bytes) as a cache without grids, and a length cut in half
// made it allocate gigabytes (src/vdb/vdb_file_layout.cpp reads the header strictly).
//
// Which cuts must be errors: all of them. A VDB file's descriptors state where each grid
// ends, so no prefix of a file is a smaller valid file.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/test_support.hpp"
#include "util/error.hpp"
#include "vdb/vdb_fixture.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform::vdb {
namespace {

namespace fs = std::filesystem;
namespace fx = probedeform::testing;
using io::test_support::read_file;
using io::test_support::write_file;

// Everything a reader of the cache would touch: every attribute of every point. An
// exception other than InputError says where it came from.
std::size_t read_everything(const fs::path& path) {
  std::unique_ptr<VdbPointFile> file;
  try {
    file = VdbPointFile::load(path);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& error) {
    throw std::runtime_error(std::string("from load(): ") + error.what());
  }
  std::size_t values = 0;
  for (const auto& attribute : file->attributes()) values += file->read_scalar(attribute.name).size();
  (void)file->extra_content();
  return values;
}

// "" when `path` fails to load with a one-line InputError that starts with the path;
// otherwise what happened instead.
std::string unless_rejected(const fs::path& path) {
  try {
    read_everything(path);
  } catch (const InputError& error) {
    const std::string message = error.what();
    if (message.rfind(path.string() + ": ", 0) != 0 || message.find('\n') != std::string::npos) {
      return "a message not naming the file first, or of several lines: " + message;
    }
    return "";
  } catch (const std::exception& error) {
    return std::string("another exception: ") + error.what();
  }
  return "read as a valid file";
}

// A small cache with two point grids, a volume and metadata everywhere: what the header
// reader walks (file metadata, several descriptors, grid metadata, transforms).
struct SmallCache {
  fs::path folder;
  std::vector<std::byte> bytes;
};

SmallCache small_cache(const std::string& name) {
  SmallCache cache;
  cache.folder = io::test_support::scratch_folder(name);
  fx::ZooOptions options;
  options.point_count = 24;
  fx::write_codec_zoo(cache.folder / "whole.vdb", options);
  cache.bytes = read_file(cache.folder / "whole.vdb");
  return cache;
}

// The cut offsets: every byte of the first 4 KiB (the header, the file metadata, the
// first descriptor and grid metadata), then every 97th, and the last 64.
std::set<std::size_t> cuts_of(std::size_t size) {
  std::set<std::size_t> cuts;
  for (std::size_t cut = 0; cut < size && cut < 4096; ++cut) cuts.insert(cut);
  for (std::size_t cut = 4096; cut < size; cut += 97) cuts.insert(cut);
  for (std::size_t back = 1; back <= 64 && back <= size; ++back) cuts.insert(size - back);
  return cuts;
}

TEST(VdbTruncatedInput, TheWholeFileReads) {
  const SmallCache cache = small_cache("vdb_truncated_whole");
  EXPECT_GT(read_everything(cache.folder / "whole.vdb"), 0u);
  EXPECT_NO_THROW(VdbPointFile::check_header(cache.folder / "whole.vdb"));
}

// Every cut is an error naming the file, from load() and from check_header() alike.
TEST(VdbTruncatedInput, EveryCutIsAnErrorNamingTheFile) {
  const SmallCache cache = small_cache("vdb_truncated_cuts");
  const fs::path path = cache.folder / "cut.vdb";
  std::size_t failures = 0;
  for (const std::size_t cut : cuts_of(cache.bytes.size())) {
    write_file(path,
               std::vector<std::byte>(cache.bytes.begin(), cache.bytes.begin() + static_cast<std::ptrdiff_t>(cut)));
    const std::string outcome = unless_rejected(path);
    if (!outcome.empty() && failures++ < 10)
      ADD_FAILURE() << "cut at byte " << cut << " of " << cache.bytes.size() << ": " << outcome;
    try {
      VdbPointFile::check_header(path);
      if (failures++ < 10) ADD_FAILURE() << "check_header passed a cut at byte " << cut;
    } catch (const InputError&) {
    }
  }
  EXPECT_EQ(failures, 0u);
}

// The header's fields one by one: a flipped byte there is rejected or still reads (a
// flipped character of a name, say), but never crashes, hangs or reads as an empty
// cache. Beyond the grids' metadata the bytes are the trees, OpenVDB's to read.
TEST(VdbTruncatedInput, FlippedHeaderBytesNeverReadAsAnEmptyCache) {
  const SmallCache cache = small_cache("vdb_truncated_flips");
  const fs::path path = cache.folder / "flipped.vdb";
  const std::size_t whole = read_everything(cache.folder / "whole.vdb");
  std::size_t failures = 0;
  for (std::size_t at = 0; at < cache.bytes.size() && at < 512; ++at) {
    for (const unsigned mask : {0x01u, 0xffu}) {
      std::vector<std::byte> bytes = cache.bytes;
      bytes[at] ^= static_cast<std::byte>(mask);
      write_file(path, bytes);
      try {
        const std::size_t values = read_everything(path);
        if (values != whole && failures++ < 10) {
          ADD_FAILURE() << "byte " << at << " ^ " << mask << ": read " << values << " values of " << whole;
        }
      } catch (const InputError& error) {
        const std::string message = error.what();
        if (message.rfind(path.string() + ": ", 0) != 0 && failures++ < 10) {
          ADD_FAILURE() << "byte " << at << " ^ " << mask << ": " << message;
        }
      } catch (const std::exception& error) {
        if (failures++ < 10) ADD_FAILURE() << "byte " << at << " ^ " << mask << ": another exception: " << error.what();
      }
    }
  }
  EXPECT_EQ(failures, 0u);
}

// Bytes set in the trees, beyond the header: OpenVDB's to read. What it cannot read must
// still be an InputError naming the file (here a corrupt page size, which OpenVDB reports
// as a RuntimeError while it counts the points), or the file reads. (A wider scan of the
// trees is the fuzz target's: some corrupt pages fail an assertion inside Debian's OpenVDB,
// which aborts the process, and one asked bloscFromStream for terabytes.)
TEST(VdbTruncatedInput, CorruptTreesAreInputErrorsOrRead) {
  const SmallCache cache = small_cache("vdb_truncated_trees");
  const fs::path path = cache.folder / "corrupt.vdb";
  for (const std::size_t at : {70353u}) {
    ASSERT_LE(at + 8, cache.bytes.size());
    for (const unsigned value : {0x02u, 0xffu}) {
      std::vector<std::byte> bytes = cache.bytes;
      for (std::size_t k = 0; k < 8; ++k) bytes[at + k] = static_cast<std::byte>(value);
      write_file(path, bytes);
      EXPECT_EQ(unless_rejected(path), "") << "bytes " << at << "..+8 = " << value;
    }
  }
}

// The fuzz target's first find: two bytes changed in a five-point cache, for which
// OpenVDB's bloscFromStream asked for 108 TB (the compressed size the file states) and a
// later read fails its own size check. Whichever fails first, the file is corrupt and
// the error says so.
TEST(VdbTruncatedInput, AnImpossibleAllocationIsAnInputError) {
  const fs::path path = fs::path(__FILE__).parent_path() / "data" / "huge_blosc_size.vdb";
  ASSERT_TRUE(fs::exists(path)) << path;
  EXPECT_EQ(unless_rejected(path), "");
}

// A length field set to nearly 4 GiB: OpenVDB would allocate what it says and read on.
TEST(VdbTruncatedInput, AHugeLengthIsRejectedQuickly) {
  const SmallCache cache = small_cache("vdb_truncated_length");
  const fs::path path = cache.folder / "long.vdb";
  // Bytes 57..60 are the file metadata's entry count, 61..64 the first name's length.
  for (const std::size_t at : {57u, 61u}) {
    std::vector<std::byte> bytes = cache.bytes;
    for (std::size_t k = 0; k < 4; ++k) bytes[at + k] = std::byte{0xff};
    write_file(path, bytes);
    EXPECT_EQ(unless_rejected(path), "") << "at byte " << at;
  }
}

}  // namespace
}  // namespace probedeform::vdb
