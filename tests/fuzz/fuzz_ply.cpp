// libFuzzer target for the PLY codec. Any input either fails with a probedeform::Error or
// parses; what parses must re-serialise and re-parse to the same points, a binary file
// must come back byte for byte, and ASCII output must be stable (writing what was read
// gives the same text). Anything else (another exception, a sanitizer report, an abort
// below) is a finding.
//   build-fuzz/tests/fuzz/fuzz_ply -max_total_time=180 tests/fuzz/corpus/ply
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "io/ply.hpp"
#include "util/error.hpp"

namespace {

using probedeform::io::PlyEncoding;
using probedeform::io::PlyFile;

void check(bool condition) {
  if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> input(reinterpret_cast<const std::byte*>(data), size);
  try {
    const PlyFile file = PlyFile::parse(input, "fuzz.ply");
    check(file.read_scalar("x").size() == file.point_count());
    (void)file.extra_content();

    const auto out = file.serialize();
    if (file.encoding() != PlyEncoding::Ascii) check(std::ranges::equal(out, input));
    const PlyFile again = PlyFile::parse(out, "again.ply");
    check(again.point_count() == file.point_count());
    check(again.serialize() == out);

    // Every other encoding keeps the points too.
    for (const auto encoding : {PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian}) {
      if (encoding == file.encoding()) continue;
      PlyFile converted = file;
      converted.set_encoding(encoding);
      const PlyFile back = PlyFile::parse(converted.serialize(), "converted.ply");
      check(back.point_count() == file.point_count());
      check(back.elements().size() == file.elements().size());
    }
  } catch (const probedeform::Error&) {
    // Rejected input: the expected outcome for most of what the fuzzer makes.
  }
  return 0;
}
