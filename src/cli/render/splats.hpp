#pragma once
// What `render` draws of a Gaussian-splat file (math.md "Gaussian splats"): each splat's
// covariance Σ = R(q) diag(e^{2 s}) R(q)ᵀ, at rest or deformed (Σ' = J Σ Jᵀ, J the blended
// linear part at the splat), its colour from degree 0 of its spherical harmonics
// (0.28209479 f_dc + 0.5, clamped to [0, 1]; grey without f_dc) and its opacity
// sigmoid(opacity) (opaque without it).
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "io/point_file.hpp"
#include "math/types.hpp"
#include "render/image.hpp"

namespace probedeform::detail {

struct Splats {
  std::vector<Mat3> covariance;  // at rest
  std::vector<render::Rgb> colour;
  std::vector<double> opacity;  // 0..1
};

// The file's splats, or nothing where it is not a Gaussian-splat file (no scale_0..2 and
// rot_0..3, or f_rest of no SH degree).
std::optional<Splats> read_splats(const io::PointFile& file, const std::string& path);

// J Σ Jᵀ per splat, J given row by row (9 per splat).
std::vector<Mat3> deformed_covariances(const std::vector<Mat3>& rest, std::span<const double> linear_maps);

// 1 / (1 + e^-x).
double sigmoid(double x);

}  // namespace probedeform::detail
