// A still rig (one probe at rest) gives every text format's input back byte for byte, on
// every backend: numbers keep their spelling (0.44719999999999999, 0.340472, 1e-7, +2.50),
// -0.0000000000 its sign, comments and spacing their place.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::have_vulkan;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

struct TextInput {
  std::string name;
  std::string text;
};

std::vector<TextInput> text_inputs() {
  return {
      {"in.xyz",
       "# scanned by hand\n"
       "0.44719999999999999  0.340472\t-0.0000000000\n"
       "\n"
       "  1e-7 3 -0\r\n"
       "+2.50 1E2 0.1\n"},
      {"in.off",
       "OFF\n"
       "# odd spacing and comments\n"
       "4  1 0\n"
       "0.44719999999999999 0.340472 -0.0000000000\n"
       "1e-7   3 0#red\n"
       "1 -1 0 # tail\n"
       "\t0 0 1\n"
       "4 0 1 2 3\n"},
      {"in.ply",
       "ply\nformat ascii 1.0\ncomment odd spacing\nelement vertex 3\n"
       "property double x\nproperty double y\nproperty double z\nproperty float s\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
       "0.44719999999999999  0.340472 -0.0000000000 1e-7\n"
       "3\t-0 +2 0.1\r\n"
       " 1 2 3   4\n"
       "3 0 1 2\n"},
      {"in.obj",
       "# obj\n"
       "v 0.44719999999999999  0.340472 -0.0000000000\n"
       "v 1e-7 3 -0\n"
       "v\t+2.50 1E2 0.1   # tail\n"
       "f 1 2 3\n"},
  };
}

TEST(StillText, StillRigGivesEveryTextFormatBackByteForByteOnEveryBackend) {
  const fs::path dir = scratch("still_text");
  write_text(dir / "rig.json", R"({"version":1,"probes":[{"name":"a","rest":{"position":[0,0,0]}}]})");
  std::vector<std::string> backends = {"cpu", "simd"};
  if (have_vulkan(dir)) backends.push_back("vulkan");
  for (const TextInput& input : text_inputs()) {
    write_text(dir / input.name, input.text);
    for (const std::string& backend : backends) {
      const fs::path output = dir / ("out_" + backend + "_" + input.name);
      const auto r = run("deform " + (dir / "rig.json").string() + " " + (dir / input.name).string() + " -o " +
                             output.string() + " --backend " + backend + " --quiet",
                         dir);
      ASSERT_EQ(r.status, 0) << input.name << ", " << backend << ": " << r.err;
      EXPECT_EQ(read_file(output), input.text) << input.name << ", " << backend;
    }
  }
}

}  // namespace
}  // namespace probedeform
