// libFuzzer target for VDB input: the bytes as a .vdb file, loaded, decompressed and read
// whole (every attribute, the other grids' summary). Any outcome but a result or a
// probedeform::Error (a crash, a sanitizer report, a hang, another exception type) is a
// finding. OpenVDB reads from a path, so each input is written to a file of this process.
// OpenVDB itself is not instrumented: coverage guides the fuzzer through our code only.
//   build-fuzz/tests/fuzz/fuzz_vdb -max_total_time=60 -rss_limit_mb=4096 tests/fuzz/corpus/vdb
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "util/error.hpp"
#include "vdb/vdb_point_file.hpp"

namespace {

const std::filesystem::path& scratch() {
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("fuzz_vdb_" + std::to_string(::getpid()) + ".vdb");
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream out(scratch(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    probedeform::vdb::VdbPointFile::check_header(scratch());
    const auto file = probedeform::vdb::VdbPointFile::load(scratch());
    for (const auto& attribute : file->attributes()) (void)file->read_scalar(attribute.name);
    (void)file->grids();
    (void)file->extra_content();
  } catch (const probedeform::Error&) {
    // Rejected input, with a message: the expected outcome for most bytes.
  }
  return 0;
}
