// `render`'s colour values and their range (render_colours.hpp).
#include "cli/render/colours.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "deform/point_scale.hpp"
#include "math/blend.hpp"
#include "mesh/triangle_mesh.hpp"
#include "pipeline/point_attributes.hpp"
#include "render/annotation.hpp"
#include "util/error.hpp"
#include "weights/point_weights.hpp"

namespace probedeform::detail {

using render::Rgb;

namespace {

std::string attribute_list(const io::PointFile& file) {
  std::string list;
  for (const io::AttributeInfo& info : file.attributes()) {
    if (info.is_list) continue;
    list += (list.empty() ? "" : ", ") + info.name;
  }
  for (const std::string& name : file.face_attributes()) list += (list.empty() ? "" : ", ") + ("face " + name);
  return list.empty() ? "none" : list;
}

}  // namespace

Values attribute_values(const io::PointFile& file, const Geometry& geometry, const std::string& name,
                        const std::string& option, const std::string& path) {
  const auto faces = file.face_attributes();
  if (geometry.is_mesh() && std::find(faces.begin(), faces.end(), name) != faces.end()) {
    const std::vector<double> per_polygon = file.read_face_scalar(name);
    Values result{std::vector<double>(geometry.polygon_of.size()), true};
    for (std::size_t t = 0; t < geometry.polygon_of.size(); ++t) result.values[t] = per_polygon[geometry.polygon_of[t]];
    return result;
  }
  const auto attributes = file.attributes();
  const auto found = std::find_if(attributes.begin(), attributes.end(),
                                  [&](const io::AttributeInfo& info) { return info.name == name && !info.is_list; });
  if (found == attributes.end()) {
    throw InputError(option + ": " + path + " has no scalar attribute '" + name + "' (it has: " + attribute_list(file) +
                     ")");
  }
  return {file.read_scalar(name), false};
}

std::vector<Rgb> file_colours(const io::PointFile& file) {
  std::optional<AttributeTriple> names;
  bool unit_range = true;
  if (file.has_attribute("red") && file.has_attribute("green") && file.has_attribute("blue")) {
    names = AttributeTriple{"red", "green", "blue"};
    for (const io::AttributeInfo& info : file.attributes()) {
      if (info.name == "red") unit_range = io::is_floating(info.type);
    }
  } else {
    names = find_vector(file, "Cd");
  }
  if (!names) return {};
  const std::vector<double> rgb = file.read_vec3(*names);
  const double scale = unit_range ? 255.0 : 1.0;
  auto channel = [&](double value) {
    const double v = std::isfinite(value) ? std::clamp(value * scale, 0.0, 255.0) : 0.0;
    return static_cast<std::uint8_t>(std::lround(v));
  };
  std::vector<Rgb> colours(rgb.size() / 3);
  for (std::size_t i = 0; i < colours.size(); ++i) {
    colours[i] = Rgb{channel(rgb[3 * i]), channel(rgb[3 * i + 1]), channel(rgb[3 * i + 2])};
  }
  return colours;
}

std::size_t probe_index(const Rig& rig, const ColourMode& colour) {
  std::string names;
  for (std::size_t i = 0; i < rig.probes.size(); ++i) {
    if (rig.probes[i].name == colour.name) return i;
    names += (i ? ", " : "") + rig.probes[i].name;
  }
  throw InputError("--color: " + colour.text + ": the rig has no probe '" + colour.name + "' (probes: " + names + ")");
}

std::vector<double> point_weight_values(const Rig& rig, const DeformFrame& frame, const Geometry& geometry,
                                        std::span<const double> mask, std::size_t probe) {
  const std::size_t n = geometry.rest.size() / 3, count = frame.weight_probes.size();
  std::vector<double> scratch(count), weights(count), values(n);
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3 x(geometry.rest[3 * v], geometry.rest[3 * v + 1], geometry.rest[3 * v + 2]);
    point_weights(rig.weights.rotation, frame.weight_probes, x, point_scale(frame, mask, v), scratch, weights);
    values[v] = weights[probe];
  }
  return values;
}

std::vector<double> face_energies(const mesh::MeshDeformer& deformer, const DeformFrame& frame,
                                  std::span<const double> stiffness) {
  const mesh::TriangleMesh& rest = deformer.rest();
  const auto maps = deformer.solver()->face_maps();
  std::vector<double> energies(rest.triangles.size());
  for (std::size_t t = 0; t < energies.size(); ++t) {
    const Mat3 target = blend(frame.blend, frame.probes, deformer.weights().triangles.at(t)).linear;
    const double area = 0.5 * mesh::area_vector(rest, rest.triangles[t]).norm();
    const double alpha = stiffness.empty() ? 1.0 : stiffness[t];
    energies[t] = alpha * area * (target - maps[t]).squaredNorm();
  }
  return energies;
}

std::vector<double> displacement_values(const Geometry& geometry, const std::vector<Vec3>& positions) {
  std::vector<double> values(positions.size());
  for (std::size_t v = 0; v < positions.size(); ++v) {
    const Vec3 rest(geometry.rest[3 * v], geometry.rest[3 * v + 1], geometry.rest[3 * v + 2]);
    values[v] = (positions[v] - rest).norm();
  }
  return values;
}

Range range_of(std::span<const std::span<const double>> panels) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const std::span<const double> values : panels) {
    for (double v : values) {
      if (!std::isfinite(v)) continue;
      low = std::min(low, v);
      high = std::max(high, v);
    }
  }
  return low <= high ? Range{low, high} : Range{};
}

std::string exact(double value) {
  char text[64];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

Rgb value_colour(double value, const Range& range) {
  if (!std::isfinite(value)) return render::colour_map(std::numeric_limits<double>::quiet_NaN());
  return render::colour_map(range.high > range.low ? (value - range.low) / (range.high - range.low) : 0.5);
}

}  // namespace probedeform::detail
