// CLI11's parse errors in the contract's form (src/cli/usage_message.cpp), run as a user would.
#include <gtest/gtest.h>

#include <string>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::run;
using testing::scratch;

// Arguments too long for a string's inline buffer: the list they are cut from once went
// out of scope before they were read, and the message named bytes of freed memory.
TEST(UsageMessage, NamesTheFirstOfSeveralLongUnexpectedArguments) {
  const auto dir = scratch("usage_message_extras");
  const std::string first(48, 'a'), second = "--" + std::string(48, 'b'), third(48, 'c');
  const auto r = run("deform " + asset("rigs/plate_bend.json") + " " + asset("plate.ply") + " -o " +
                         (dir / "o.ply").string() + " " + first + " " + second + " " + third,
                     dir);
  expect_one_error_line(r, first + ": unexpected argument of deform (and 2 more)");
  EXPECT_EQ(r.err.rfind("probedeform: error: " + first + ": ", 0), 0u) << r.err;
}

}  // namespace
}  // namespace probedeform
