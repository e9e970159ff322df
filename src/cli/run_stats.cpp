#include "cli/run_stats.hpp"

#include <sys/resource.h>

#include <cstdio>

#include "io/scalar_type.hpp"

namespace probedeform {

namespace {

constexpr double kMiB = 1024.0 * 1024.0;
constexpr double kGiB = 1024.0 * kMiB;

}  // namespace

std::string frame_stats_line(double frame, const FrameTimes& times) {
  char line[200];
  std::snprintf(line, sizeof line,
                "probedeform: stats: frame %g: read %.3f s, deform %.3f s, move %.3f s, write %.3f s", frame,
                times.read, times.deform, times.move, times.write);
  return line;
}

std::uint64_t decoded_attribute_bytes(const io::PointFile& file) {
  std::uint64_t per_point = 0;
  for (const auto& attribute : file.attributes()) per_point += io::scalar_size(attribute.type);
  return per_point * file.point_count();
}

std::uint64_t peak_resident_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

std::string gpu_stats_line(const gpu::GpuTimings& timings) {
  char line[400];
  std::snprintf(line, sizeof line,
                "probedeform: stats: vulkan: rest positions sent with %zu of %zu chunks (%zu found on the device), "
                "probe records read from the uniform block by %zu, the storage buffer by %zu, texel views by %zu, "
                "upload %.3f s, dispatch %.3f s, download %.3f s",
                timings.rest_uploads, timings.chunks, timings.rest_kept, timings.uniform_chunks,
                timings.storage_chunks(), timings.texel_chunks, timings.upload, timings.dispatch, timings.download);
  return line;
}

std::string memory_stats_line(std::uint64_t peak, std::uint64_t decoded) {
  // GiB for caches, MiB below: a small file's attributes would read "0.00 GiB".
  auto size = [](std::uint64_t bytes) {
    char text[32];
    const double b = static_cast<double>(bytes);
    if (b >= kGiB) {
      std::snprintf(text, sizeof text, "%.2f GiB", b / kGiB);
    } else {
      std::snprintf(text, sizeof text, "%.1f MiB", b / kMiB);
    }
    return std::string(text);
  };
  const double ratio = decoded ? static_cast<double>(peak) / static_cast<double>(decoded) : 0.0;
  char line[200];
  std::snprintf(line, sizeof line, "probedeform: stats: peak memory %s, %.2fx the decoded attributes (%s)",
                size(peak).c_str(), ratio, size(decoded).c_str());
  return line;
}

}  // namespace probedeform
