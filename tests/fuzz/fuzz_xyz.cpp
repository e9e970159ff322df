// libFuzzer target for the XYZ reader. Any input either fails with a probedeform::Error or
// parses; what parses must re-serialise and re-parse to the same points, and the text must
// be stable (writing what was read gives the same text). Anything else is a finding.
//   build-fuzz/tests/fuzz/fuzz_xyz -max_total_time=180 tests/fuzz/corpus/xyz
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include "io/xyz.hpp"
#include "util/error.hpp"

namespace {

using probedeform::io::XyzFile;

void check(bool condition) {
  if (!condition) std::abort();
}

std::span<const std::byte> as_bytes(const std::string& text) {
  return {reinterpret_cast<const std::byte*>(text.data()), text.size()};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> input(reinterpret_cast<const std::byte*>(data), size);
  try {
    const XyzFile file = XyzFile::parse(input, "fuzz.xyz");
    check(file.read_scalar("z").size() == file.point_count());
    const std::string out = file.serialize();
    const XyzFile again = XyzFile::parse(as_bytes(out), "again.xyz");
    check(again.point_count() == file.point_count());
    check(again.has_normals() == file.has_normals());
    check(again.serialize() == out);
  } catch (const probedeform::Error&) {
    // Rejected input: the expected outcome for most of what the fuzzer makes.
  }
  return 0;
}
