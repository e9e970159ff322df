// libFuzzer target for the OFF reader, in particular its counts (vertices, faces, corners
// per face) against what the text holds. Any input either fails with a probedeform::Error
// or parses; what parses must save byte for byte, every face index must name a vertex,
// and the counts must be what the text holds. Anything else is a finding.
//   build-fuzz/tests/fuzz/fuzz_off -max_total_time=60 tests/fuzz/corpus/off
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "io/off.hpp"
#include "util/error.hpp"

namespace {

using probedeform::io::OffFile;

void check(bool condition) {
  if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const OffFile file = OffFile::parse(text, "fuzz.off");
    const auto polygons = file.polygons();
    for (const auto index : polygons.indices) check(index < file.point_count());
    for (std::size_t face = 0; face < polygons.size(); ++face) check(polygons.corners(face) >= 3);
    check(file.read_scalar("x").size() == file.point_count());
    (void)file.extra_content();
    check(file.serialize() == text);
  } catch (const probedeform::Error&) {
    // Rejected input: the expected outcome for most of what the fuzzer makes.
  }
  return 0;
}
