// An output name of up to NAME_MAX (255) bytes is written, whatever temporary name the
// write goes through on the way; one byte more is one line naming it, exit 2, and nothing
// left behind.
#include <string>

#include <gtest/gtest.h>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::expect_only;
using testing::run;
using testing::scratch;
namespace fs = std::filesystem;

// A file name of `bytes` bytes, its extension included.
std::string name_of(std::size_t bytes, const std::string& extension) {
  return std::string(bytes - extension.size() - 1, 'n') + "." + extension;
}

TEST(LongOutputName, UpToNameMaxIsWritten) {
  for (const std::size_t bytes : {231u, 240u, 255u}) {
    for (const std::string extension : {"ply", "xyz", "vdb"}) {
      const fs::path dir = scratch("long_name");
      const std::string name = name_of(bytes, extension);
      SCOPED_TRACE(std::to_string(bytes) + " bytes, ." + extension);
      const auto r = run("convert " + asset("plate.ply") + " " + (dir / name).string(), dir);
      EXPECT_EQ(r.status, 0) << r.err;
      EXPECT_TRUE(fs::is_regular_file(dir / name));
      expect_only(dir, 1);  // no temporary file beside it
    }
  }
  const fs::path dir = scratch("long_name_deform");
  const std::string name = name_of(255, "ply");
  const auto r = run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " +
                         (dir / name).string() + " --backend cpu",
                     dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / name));
  expect_only(dir, 1);
}

TEST(LongOutputName, PastNameMaxIsRefused) {
  const fs::path dir = scratch("too_long_name");
  const std::string name = name_of(256, "vdb");
  expect_one_error_line(run("convert " + asset("plate.ply") + " " + (dir / name).string(), dir), name);
  expect_only(dir, 0);
}

}  // namespace
}  // namespace probedeform
