// `render`'s Gaussian splats: covariances, colours and opacities (render_splats.hpp).
#include "cli/render/splats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "math/splat_covariance.hpp"
#include "pipeline/attribute_plan.hpp"

namespace probedeform::detail {

namespace {

// Y_0^0, the degree-0 spherical harmonic: 3DGS's colour is kSh0 f_dc + 0.5.
constexpr double kSh0 = 0.28209479177387814;

std::uint8_t unit_channel(double value) {
  const double v = std::isfinite(value) ? std::clamp(value, 0.0, 1.0) : 0.0;
  return static_cast<std::uint8_t>(std::lround(255.0 * v));
}

}  // namespace

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

std::optional<Splats> read_splats(const io::PointFile& file, const std::string& path) {
  const std::optional<SplatAttributes> names = plan_attributes(file, AttributeRequest{}, path).splats;
  if (!names) return std::nullopt;
  const std::size_t n = file.point_count();
  std::vector<std::vector<double>> scale, rot, dc;
  for (const std::string& name : names->scale) scale.push_back(file.read_scalar(name));
  for (const std::string& name : names->rot) rot.push_back(file.read_scalar(name));
  for (const char* name : {"f_dc_0", "f_dc_1", "f_dc_2"}) {
    dc.push_back(file.has_attribute(name) ? file.read_scalar(name) : std::vector<double>(n, 0.0));
  }
  const std::vector<double> opacity = file.has_attribute("opacity")
                                          ? file.read_scalar("opacity")
                                          : std::vector<double>(n, std::numeric_limits<double>::infinity());
  Splats splats;
  splats.covariance.resize(n);
  splats.colour.resize(n);
  splats.opacity.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const SplatShape shape{Vec3(scale[0][i], scale[1][i], scale[2][i]),
                           Vec4(rot[0][i], rot[1][i], rot[2][i], rot[3][i])};
    splats.covariance[i] = splat_covariance(shape);
    splats.colour[i] = {unit_channel(kSh0 * dc[0][i] + 0.5), unit_channel(kSh0 * dc[1][i] + 0.5),
                        unit_channel(kSh0 * dc[2][i] + 0.5)};
    splats.opacity[i] = std::isnan(opacity[i]) ? 0.0 : sigmoid(opacity[i]);
  }
  return splats;
}

std::vector<Mat3> deformed_covariances(const std::vector<Mat3>& rest, std::span<const double> linear_maps) {
  std::vector<Mat3> deformed(rest.size());
  for (std::size_t i = 0; i < rest.size(); ++i) {
    Mat3 j;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) j(r, c) = linear_maps[9 * i + static_cast<std::size_t>(3 * r + c)];
    }
    deformed[i] = j * rest[i] * j.transpose();
  }
  return deformed;
}

}  // namespace probedeform::detail
