// libFuzzer target for the OBJ reader. Any input either fails with a probedeform::Error or
// parses; what parses must save byte for byte, re-parse to the same vertices and faces,
// and every face index must name a vertex (indices past 2^32 once wrapped to another).
// Anything else (another exception, a sanitizer report, an abort below) is a finding.
//   build-fuzz/tests/fuzz/fuzz_obj -max_total_time=60 tests/fuzz/corpus/obj
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "io/obj.hpp"
#include "util/error.hpp"

namespace {

using probedeform::io::ObjFile;

void check(bool condition) {
  if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ObjFile file = ObjFile::parse(text, "fuzz.obj");
    const auto polygons = file.polygons();
    for (const auto index : polygons.indices) check(index < file.point_count());
    check(file.read_scalar("x").size() == file.point_count());
    (void)file.extra_content();
    check(file.serialize() == text);
    const ObjFile again = ObjFile::parse(file.serialize(), "again.obj");
    check(again.point_count() == file.point_count());
    check(again.polygons().indices == polygons.indices);
  } catch (const probedeform::Error&) {
    // Rejected input: the expected outcome for most of what the fuzzer makes.
  }
  return 0;
}
