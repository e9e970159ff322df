#pragma once
// Writing P at the nearest code of its codec. OpenVDB's fixed-point encoder truncates, so a
// decoded offset written back can drop by one code (4 points in 10 in a plain identity
// pass). We hand it an offset a quarter of a code past the nearest code instead: truncation
// then lands on that code, a point that did not move keeps its code, and one that moved is
// off by at most half a quantum. Internal to src/vdb.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

namespace probedeform::vdb {

// The largest code of P's fixed-point codecs, or nullopt for the others (null, trnc).
inline std::optional<double> fixed_point_max(const std::string& codec) {
  if (codec == "fxpt16") return 65535.0;
  if (codec == "fxpt8") return 255.0;
  return std::nullopt;
}

// The voxel-space offset (in [-0.5, 0.5]) to store so that the codec keeps the nearest code.
inline float offset_for_nearest_code(double offset, std::optional<double> code_max) {
  if (!code_max) return static_cast<float>(offset);
  const double code = std::clamp(std::round((offset + 0.5) * *code_max), 0.0, *code_max);
  return static_cast<float>(std::min((code + 0.25) / *code_max - 0.5, 0.5));
}

}  // namespace probedeform::vdb
