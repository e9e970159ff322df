#pragma once
// A small ASCII PLY cloud with a mask property `m`, for the tests of inputs kept on the
// device: `shift` moves every point along x, `mask` scales the mask, so that two calls
// give the same points, moved points, or the same points under another mask.
#include <cstddef>
#include <filesystem>
#include <fstream>

namespace probedeform::testing {

inline void write_masked_cloud(const std::filesystem::path& path, std::size_t n, double shift, double mask) {
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\nelement vertex " << n
      << "\nproperty double x\nproperty double y\nproperty double z\nproperty double m\nend_header\n";
  out.precision(17);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(n);
    out << 2.0 * t - 1.0 + shift << ' ' << 0.3 * t << ' ' << 0.5 - t << ' ' << mask * t << '\n';
  }
}

}  // namespace probedeform::testing
