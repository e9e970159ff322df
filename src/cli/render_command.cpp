#include "cli/render_command.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <string_view>
#include <vector>

#include "cli/deform_command.hpp"
#include "cli/deform_plan.hpp"
#include "cli/file_mesh.hpp"
#include "cli/mesh_deform.hpp"
#include "cli/point_attributes.hpp"
#include "cli/point_files.hpp"
#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "math/probe.hpp"
#include "mesh/face_stiffness.hpp"
#include "mesh/mesh_deformer.hpp"
#include "render/annotation.hpp"
#include "render/image.hpp"
#include "render/rasteriser.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"
#include "weights/point_weights.hpp"

namespace probedeform {

namespace {

using render::Rgb;

constexpr int kLargestPicture = 16384;  // render::Image's limit, which --compare-blends must respect
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kDark{26, 28, 34};
constexpr Rgb kMeshColour{150, 166, 194};   // neutral grey-blue
constexpr Rgb kPointColour{104, 128, 178};
// The probes' axes, as in the paper's Figure 1: x red, y green, z blue.
constexpr std::array<Rgb, 3> kAxisColours = {Rgb{225, 40, 40}, Rgb{30, 170, 60}, Rgb{40, 90, 235}};
constexpr double kRestAxisWidth = 1.5;   // pixels: thin
constexpr double kPosedAxisWidth = 3.5;  // pixels: thick
// Axis length: half the probe's radius, kept between these fractions of the scene's
// diagonal so that a huge or tiny radius still gives a visible, uncluttered gizmo.
constexpr double kShortestAxis = 0.04, kLongestAxis = 0.15;
// Default splat radius: about kSplatCoverage of the picture's area per point, within
// [kSmallestSplat, kLargestSplat] pixels: a few pixels for a handful of points, one pixel
// for a hundred thousand in a small picture.
constexpr double kSplatCoverage = 0.5, kSmallestSplat = 1.0, kLargestSplat = 4.0;
constexpr double kLargestPointSize = 256.0;
constexpr int kTitleScale = 2, kTitleMargin = 8;
// Titled panels frame a box this fraction of its diagonal taller, which leaves the title room.
constexpr double kTitleRoom = 0.12;

// ---- options ----------------------------------------------------------------------------

std::optional<double> parse_double(std::string_view token) {
  while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
  while (!token.empty() && token.back() == ' ') token.remove_suffix(1);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double value = 0.0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (token.empty() || error != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return value;
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  for (std::size_t begin = 0;;) {
    const std::size_t end = text.find(separator, begin);
    parts.push_back(text.substr(begin, end == std::string_view::npos ? std::string_view::npos : end - begin));
    if (end == std::string_view::npos) return parts;
    begin = end + 1;
  }
}

Rgb parse_background(const std::optional<std::string>& text) {
  if (!text || *text == "white") return kWhite;
  if (*text == "dark") return kDark;
  throw InputError("--background: expected white or dark, got '" + *text + "'");
}

// What --color asks for.
struct ColourMode {
  enum class Kind { None, Weight, Displacement, Energy, Stiffness, Attribute };
  Kind kind = Kind::None;
  std::string name;  // the probe (weight) or attribute (attribute, stiffness)
  std::string text;  // as written, for the label and the range line
};

ColourMode parse_colour_mode(const std::optional<std::string>& text, const std::optional<std::string>& stiffness) {
  using Kind = ColourMode::Kind;
  if (!text) return {};
  const std::string& mode = *text;
  auto named = [&](std::string_view prefix) -> std::optional<std::string> {
    if (mode.rfind(prefix, 0) != 0) return std::nullopt;
    std::string name = mode.substr(prefix.size());
    if (name.empty()) throw InputError("--color: " + mode + ": expected a name after '" + std::string(prefix) + "'");
    return name;
  };
  if (auto probe = named("weight:")) return {Kind::Weight, *probe, mode};
  if (auto attribute = named("attribute:")) return {Kind::Attribute, *attribute, mode};
  if (mode == "displacement") return {Kind::Displacement, "", mode};
  if (mode == "energy") return {Kind::Energy, "", mode};
  if (mode == "stiffness") return {Kind::Stiffness, stiffness.value_or("stiffness"), mode};
  throw InputError("--color: unknown mode '" + mode +
                   "' (weight:NAME, displacement, energy, stiffness, attribute:NAME)");
}

std::vector<BlendMode> parse_blend_list(const std::string& text) {
  std::vector<BlendMode> modes;
  for (std::string_view name : split(text, ',')) {
    const auto mode = parse_blend_mode(name);
    if (!mode) {
      throw InputError("--compare-blends: unknown mode '" + std::string(name) +
                       "' (lie, lie-origin, se3, log3, log4, quat, dq, linear)");
    }
    modes.push_back(*mode);
  }
  return modes;
}

// Everything the command line asks for that needs no file: checked before anything is read.
struct Request {
  PictureSize size;
  Rgb background;
  Rgb text_colour;
  std::optional<render::Camera> camera;
  ColourMode colour;
  std::vector<BlendMode> compare;  // empty: one panel with the rig's blend
  std::optional<double> point_size;
  double frame = 1.0;
};

Request parse_request(const RenderOptions& options) {
  Request request;
  std::string extension = std::filesystem::path(options.output).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
  if (extension != ".png") throw InputError("-o: " + options.output + ": the picture is a PNG file: expected a .png path");
  if (options.size) request.size = parse_picture_size(*options.size);
  request.background = parse_background(options.background);
  request.text_colour = request.background == kWhite ? Rgb{20, 20, 24} : Rgb{232, 232, 236};
  if (options.camera) request.camera = parse_camera(*options.camera);
  request.colour = parse_colour_mode(options.color, options.stiffness);
  if (options.point_size) {
    const double size = *options.point_size;
    if (!(size > 0.0 && size <= kLargestPointSize)) {
      throw InputError("--point-size: expected a radius in pixels in (0, 256]");
    }
    request.point_size = size;
  }
  if (options.frame && !std::isfinite(*options.frame)) throw InputError("--frame: expected a finite number");
  request.frame = options.frame.value_or(1.0);
  if (!options.rig) {
    if (options.frame) throw InputError("--frame: only means something with --rig");
    if (options.compare_blends) throw InputError("--compare-blends: needs --rig");
    if (options.blend) throw InputError("--blend: needs --rig");
    if (options.weights) throw InputError("--weights: needs --rig");
    if (options.arap) throw InputError("--arap: needs --rig");
    using Kind = ColourMode::Kind;
    if (request.colour.kind == Kind::Weight || request.colour.kind == Kind::Displacement ||
        request.colour.kind == Kind::Energy) {
      throw InputError("--color: " + request.colour.text + ": needs --rig");
    }
  }
  if (!options.arap) {
    if (options.iterations) throw InputError("--iterations: only means something with --arap");
    if (options.stiffness && request.colour.kind != ColourMode::Kind::Stiffness) {
      throw InputError("--stiffness: only means something with --arap (or --color stiffness)");
    }
    if (request.colour.kind == ColourMode::Kind::Energy) {
      throw InputError("--color: energy: the ARAP energy per face needs --arap (and a mesh)");
    }
  }
  if (options.iterations && *options.iterations < 1) throw InputError("--iterations: expected a whole number >= 1");
  if (options.compare_blends) {
    if (options.blend) throw InputError("--blend: cannot be combined with --compare-blends");
    request.compare = parse_blend_list(*options.compare_blends);
    if (static_cast<long>(request.compare.size()) * request.size.width > kLargestPicture) {
      throw InputError("--compare-blends: " + std::to_string(request.compare.size()) + " panels " +
                       std::to_string(request.size.width) + " pixels wide make a picture wider than " +
                       std::to_string(kLargestPicture) + " pixels");
    }
  }
  return request;
}

// ---- the file ---------------------------------------------------------------------------

// The points of the file, and its polygons fanned into triangles (v0 v1 v2, v0 v2 v3, ...)
// with each triangle's polygon, so that per-face attributes reach the triangles.
struct Geometry {
  std::vector<double> rest;   // 3N, interleaved
  mesh::TriangleMesh mesh;    // vertices = rest; triangles empty for a point cloud
  std::vector<std::size_t> polygon_of;
  bool is_mesh() const { return !mesh.triangles.empty(); }
};

Geometry geometry_of(const io::PointFile& file) {
  Geometry geometry;
  geometry.rest = file.read_vec3(kPositionNames);
  FileMesh faces = file_mesh(file, geometry.rest);
  if (!faces.mesh.triangles.empty()) {
    geometry.mesh = std::move(faces.mesh);
    geometry.polygon_of = std::move(faces.polygon_of);
  }
  return geometry;
}

std::string attribute_list(const io::PointFile& file) {
  std::string list;
  for (const io::AttributeInfo& info : file.attributes()) {
    if (info.is_list) continue;
    list += (list.empty() ? "" : ", ") + info.name;
  }
  for (const std::string& name : file.face_attributes()) list += (list.empty() ? "" : ", ") + ("face " + name);
  return list.empty() ? "none" : list;
}

// A scalar attribute: per triangle when the file has it on its faces, else per point.
struct Values {
  std::vector<double> values;
  bool per_face = false;
};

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
    throw InputError(option + ": " + path + " has no scalar attribute '" + name + "' (it has: " + attribute_list(file) + ")");
  }
  return {file.read_scalar(name), false};
}

// The file's own colours: red green blue (0-255 in an integer type, 0-1 in a float type),
// or Cd (0-1); empty without either.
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

// α per triangle from --stiffness (a face attribute, else a vertex attribute averaged), or
// empty without it.
std::vector<double> face_stiffness(const RenderOptions& options, const io::PointFile& file, const Geometry& geometry) {
  if (!options.stiffness) return {};
  const Values values = attribute_values(file, geometry, *options.stiffness, "--stiffness", options.input);
  if (values.per_face) return values.values;
  return mesh::stiffness_from_vertices(geometry.mesh, values.values);
}

// ---- the rig ----------------------------------------------------------------------------

// A probe as drawn: its rest and posed frames.
struct ProbeDrawing {
  Mat4 rest, posed;
  double radius = 1.0;
};

std::vector<ProbeDrawing> probe_drawings(const Rig& rig, double frame) {
  const std::vector<ProbeAtFrame> posed = evaluate_rig(rig, frame);
  std::vector<ProbeDrawing> drawings;
  for (std::size_t i = 0; i < rig.probes.size(); ++i) {
    const Mat4& rest = rig.probes[i].rest;
    drawings.push_back({rest, compose(posed[i].parameters) * rest, rig.probes[i].radius});  // M = A M0
  }
  return drawings;
}

// Errors about probes come from the maths ("probe 'tip': ..."); say which rig they are in.
template <typename Make>
DeformFrame frame_of(Make make, const Rig& rig, double frame, const std::string& rig_path) {
  try {
    return make(rig, frame);
  } catch (const InputError& error) {
    throw InputError(rig_path + ": " + error.what());
  }
}

std::size_t probe_index(const Rig& rig, const ColourMode& colour) {
  std::string names;
  for (std::size_t i = 0; i < rig.probes.size(); ++i) {
    if (rig.probes[i].name == colour.name) return i;
    names += (i ? ", " : "") + rig.probes[i].name;
  }
  throw InputError("--color: " + colour.text + ": the rig has no probe '" + colour.name + "' (probes: " + names + ")");
}

// ---- one panel --------------------------------------------------------------------------

struct Panel {
  std::string title;
  std::vector<Vec3> positions;   // per point or vertex, as drawn
  Values values;                 // what --color shows; empty without it
  std::vector<ProbeDrawing> probes;
};

std::vector<Vec3> to_vec3(std::span<const double> xyz) {
  std::vector<Vec3> points(xyz.size() / 3);
  for (std::size_t i = 0; i < points.size(); ++i) points[i] = Vec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return points;
}

// What a rig does to the file, shared by every panel: the mesh deformer's precompute (the
// weights and the factor do not depend on the blend mode) and the mask.
struct Deformation {
  const Rig* rig = nullptr;
  std::string rig_path;
  std::vector<double> mask;
  std::optional<mesh::MeshDeformer> mesh_deformer;
  std::vector<double> face_stiffness;  // α per triangle, or empty (all 1)
};

// The weight of probe `probe` at every point, as the vertex deformer sees it: distance
// weights of the rotation component, times the mask and the envelope.
std::vector<double> point_weight_values(const Rig& rig, const DeformFrame& frame, const Geometry& geometry,
                                        std::span<const double> mask, std::size_t probe) {
  const std::size_t n = geometry.rest.size() / 3, count = frame.weight_probes.size();
  std::vector<double> scratch(count), weights(count), values(n);
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3 x(geometry.rest[3 * v], geometry.rest[3 * v + 1], geometry.rest[3 * v + 2]);
    const double scale = (mask.empty() ? 1.0 : std::clamp(mask[v], 0.0, 1.0)) * rig.weights.envelope;
    point_weights(rig.weights.rotation, frame.weight_probes, x, scale, scratch, weights);
    values[v] = weights[probe];
  }
  return values;
}

// α a |Â - B̂|² per triangle of the last solve: the blended target against the solved map
// (the first iteration's target: later iterations aim some faces at R(B̂) S(Â) instead).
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

Panel make_panel(const io::PointFile& file, const Geometry& geometry, Deformation* deformation, const Request& request,
                 std::optional<BlendMode> blend, const RenderOptions& options) {
  using Kind = ColourMode::Kind;
  Panel panel;
  const ColourMode& colour = request.colour;
  if (!deformation) {
    panel.positions = to_vec3(geometry.rest);
    if (colour.kind == Kind::Attribute || colour.kind == Kind::Stiffness) {
      panel.values = attribute_values(file, geometry, colour.name, "--color", options.input);
    }
    return panel;
  }
  Rig rig = *deformation->rig;
  if (blend) {
    rig.blend = *blend;
    panel.title = std::string(blend_mode_name(*blend));
  }
  try {
    panel.probes = probe_drawings(rig, request.frame);
  } catch (const InputError& error) {
    throw InputError(deformation->rig_path + ": " + error.what());
  }
  std::optional<std::size_t> probe;
  if (colour.kind == Kind::Weight) probe = probe_index(rig, colour);
  if (deformation->mesh_deformer) {
    mesh::MeshDeformer& deformer = *deformation->mesh_deformer;
    const DeformFrame frame = frame_of(make_mesh_deform_frame, rig, request.frame, deformation->rig_path);
    mesh::MeshFrame out;
    deformer.deform(frame, out);
    panel.positions = std::move(out.positions);
    if (probe) {
      const mesh::ElementWeights& weights = deformer.weights().vertices;
      panel.values.values.resize(panel.positions.size());
      for (std::size_t v = 0; v < panel.positions.size(); ++v) {
        panel.values.values[v] = weights.rotation[v * weights.probe_count + *probe];
      }
    }
    if (colour.kind == Kind::Energy) panel.values = {face_energies(deformer, frame, deformation->face_stiffness), true};
  } else {
    const DeformFrame frame = frame_of(make_deform_frame, rig, request.frame, deformation->rig_path);
    std::vector<double> deformed(geometry.rest.size());
    deform_points(frame, PointBuffers{geometry.rest, deformed, deformation->mask, {}, {}});
    panel.positions = to_vec3(deformed);
    if (probe) panel.values.values = point_weight_values(rig, frame, geometry, deformation->mask, *probe);
  }
  if (colour.kind == Kind::Displacement) {
    panel.values.values.resize(panel.positions.size());
    for (std::size_t v = 0; v < panel.positions.size(); ++v) {
      const Vec3 rest(geometry.rest[3 * v], geometry.rest[3 * v + 1], geometry.rest[3 * v + 2]);
      panel.values.values[v] = (panel.positions[v] - rest).norm();
    }
  }
  if (colour.kind == Kind::Attribute || colour.kind == Kind::Stiffness) {
    panel.values = attribute_values(file, geometry, colour.name, "--color", options.input);
  }
  return panel;
}

// ---- drawing ----------------------------------------------------------------------------

struct Range {
  double low = 0.0, high = 0.0;
};

// The finite values' [min, max] over every panel ([0, 0] when there is none).
Range range_of(const std::vector<Panel>& panels) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const Panel& panel : panels) {
    for (double v : panel.values.values) {
      if (!std::isfinite(v)) continue;
      low = std::min(low, v);
      high = std::max(high, v);
    }
  }
  return low <= high ? Range{low, high} : Range{};
}

// The shortest text that reads back to the same double.
std::string exact(double value) {
  char text[64];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

Rgb value_colour(double value, const Range& range) {
  if (!std::isfinite(value)) return render::colour_map(std::numeric_limits<double>::quiet_NaN());
  return render::colour_map(range.high > range.low ? (value - range.low) / (range.high - range.low) : 0.5);
}

Rgb mix(Rgb a, Rgb b, double t) {
  auto channel = [t](std::uint8_t x, std::uint8_t y) {
    return static_cast<std::uint8_t>(std::lround((1.0 - t) * x + t * y));
  };
  return Rgb{channel(a.r, b.r), channel(a.g, b.g), channel(a.b, b.b)};
}

struct Box {
  Vec3 low = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 high = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void add(const Vec3& p) {
    if (!p.allFinite()) return;
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  bool empty() const { return !(low.array() <= high.array()).all(); }
};

// Probe axis `axis`'s arm at its rest or posed frame: half the probe's radius long (kept
// between kShortestAxis and kLongestAxis of the scene's diagonal) at rest, and the pose's
// stretch of that when posed.
Vec3 probe_arm(const ProbeDrawing& probe, bool posed, int axis, double diagonal) {
  const double length = std::clamp(0.5 * probe.radius, kShortestAxis * diagonal, kLongestAxis * diagonal);
  const Mat4& frame = posed ? probe.posed : probe.rest;
  return linear_part(frame).col(axis) * (length / linear_part(probe.rest).col(axis).norm());
}

// What the camera frames: the drawn geometry and the probes' rest and posed centres over
// every panel, then the probes' arms; with titles, room above for them.
struct Scene {
  Box box;
  double diagonal = 0.0;  // of the geometry and the centres, which sets the arms' length
};

Scene scene_of(const std::vector<Panel>& panels, bool titled) {
  Scene scene;
  Box& box = scene.box;
  for (const Panel& panel : panels) {
    for (const Vec3& p : panel.positions) box.add(p);
    for (const ProbeDrawing& probe : panel.probes) {
      box.add(translation_part(probe.rest));
      box.add(translation_part(probe.posed));
    }
  }
  if (box.empty()) box.low = box.high = Vec3::Zero();
  // A single point (or none): a unit box around it, so that the camera has something to frame.
  if ((box.high - box.low).norm() == 0.0) {
    box.low -= Vec3::Constant(0.5);
    box.high += Vec3::Constant(0.5);
  }
  scene.diagonal = (box.high - box.low).norm();
  for (const Panel& panel : panels) {
    for (const ProbeDrawing& probe : panel.probes) {
      for (const bool posed : {false, true}) {
        const Vec3 centre = translation_part(posed ? probe.posed : probe.rest);
        for (int axis = 0; axis < 3; ++axis) box.add(centre + probe_arm(probe, posed, axis, scene.diagonal));
      }
    }
  }
  if (titled) box.high.z() += kTitleRoom * (box.high - box.low).norm();
  return scene;
}

double default_splat_radius(std::size_t points, const PictureSize& size) {
  const double area = static_cast<double>(size.width) * size.height;
  const double radius = std::sqrt(kSplatCoverage * area / static_cast<double>(std::max<std::size_t>(points, 1)) / std::numbers::pi);
  return std::clamp(radius, kSmallestSplat, kLargestSplat);
}

// The probes as Figure 1: three segments from each centre along the frame's columns,
// thin and dim at rest, thick and bright posed; drawn over the scene (a probe is often
// inside the surface it deforms).
void draw_probes(render::Image& picture, const std::vector<ProbeDrawing>& probes, double diagonal,
                 const render::Camera& camera, const Request& request) {
  if (probes.empty()) return;
  render::Rasteriser overlay(camera, picture.width(), picture.height(), request.background);
  for (const bool posed : {false, true}) {
    for (const ProbeDrawing& probe : probes) {
      const Vec3 centre = translation_part(posed ? probe.posed : probe.rest);
      for (int axis = 0; axis < 3; ++axis) {
        const Vec3 arm = probe_arm(probe, posed, axis, diagonal);
        const Rgb colour = posed ? kAxisColours[axis] : mix(kAxisColours[axis], request.background, 0.55);
        overlay.segment(centre, centre + arm, posed ? kPosedAxisWidth : kRestAxisWidth, colour);
      }
    }
  }
  const render::Image& drawn = overlay.image();
  for (int y = 0; y < picture.height(); ++y) {
    for (int x = 0; x < picture.width(); ++x) {
      if (!(drawn.at(x, y) == request.background)) picture.at(x, y) = drawn.at(x, y);
    }
  }
}

render::Image draw_panel(const Panel& panel, const Geometry& geometry, const std::vector<Rgb>& own_colours,
                         const Range& range, double diagonal, const render::Camera& camera, const Request& request) {
  const bool coloured = request.colour.kind != ColourMode::Kind::None;
  render::Rasteriser scene(camera, request.size.width, request.size.height, request.background);
  const auto& values = panel.values.values;
  if (geometry.is_mesh()) {
    const auto& triangles = geometry.mesh.triangles;
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const mesh::Triangle& tri = triangles[t];
      std::array<Rgb, 3> corners;
      for (int k = 0; k < 3; ++k) {
        corners[k] = !coloured                ? kMeshColour
                     : panel.values.per_face ? value_colour(values[t], range)
                                             : value_colour(values[tri[k]], range);
      }
      scene.triangle(panel.positions[tri[0]], panel.positions[tri[1]], panel.positions[tri[2]], corners[0], corners[1],
                     corners[2]);
    }
  } else {
    const double radius = request.point_size.value_or(default_splat_radius(panel.positions.size(), request.size));
    for (std::size_t i = 0; i < panel.positions.size(); ++i) {
      const Rgb colour = coloured ? value_colour(values[i], range) : own_colours.empty() ? kPointColour : own_colours[i];
      scene.splat(panel.positions[i], radius, colour);
    }
  }
  render::Image picture = scene.image();
  draw_probes(picture, panel.probes, diagonal, camera, request);
  if (coloured) render::draw_colour_bar(picture, range.low, range.high, request.colour.text, request.text_colour);
  if (!panel.title.empty()) {
    // Centred, or at the left where the colour bar's label takes the top right.
    const int x = coloured ? kTitleMargin : (picture.width() - render::text_width(panel.title, kTitleScale)) / 2;
    render::draw_text(picture, x, kTitleMargin, panel.title, request.text_colour, kTitleScale);
  }
  return picture;
}

}  // namespace

PictureSize parse_picture_size(const std::string& text) {
  const auto fail = [&] {
    return InputError("--size: expected WxH with " + std::to_string(kSmallestSide) + " <= W, H <= " +
                      std::to_string(kLargestSide) + ", got '" + text + "'");
  };
  const auto parts = split(text, 'x');
  if (parts.size() != 2) throw fail();
  std::array<int, 2> sides{};
  for (int k = 0; k < 2; ++k) {
    const std::string_view part = parts[k];
    const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), sides[k]);
    if (part.empty() || error != std::errc() || end != part.data() + part.size()) throw fail();
    if (sides[k] < kSmallestSide || sides[k] > kLargestSide) throw fail();
  }
  return {sides[0], sides[1]};
}

render::Camera parse_camera(const std::string& text) {
  const auto parts = split(text, ',');
  std::vector<double> numbers;
  for (std::string_view part : parts) {
    const auto number = parse_double(part);
    if (!number) {
      throw InputError("--camera: '" + std::string(part) + "' is not a number (expected FX,FY,FZ,AX,AY,AZ,UX,UY,UZ,FOV)");
    }
    numbers.push_back(*number);
  }
  if (numbers.size() != 10) {
    throw InputError("--camera: expected 10 numbers FX,FY,FZ,AX,AY,AZ,UX,UY,UZ,FOV, got " + std::to_string(numbers.size()));
  }
  render::Camera camera;
  camera.from = Vec3(numbers[0], numbers[1], numbers[2]);
  camera.at = Vec3(numbers[3], numbers[4], numbers[5]);
  camera.up = Vec3(numbers[6], numbers[7], numbers[8]);
  camera.fov_degrees = numbers[9];
  render::check_camera(camera);
  return camera;
}

int run_render(const RenderOptions& options, std::ostream& log) {
  using Kind = ColourMode::Kind;
  const Request request = parse_request(options);
  std::optional<Rig> rig;
  if (options.rig) {
    DeformOptions overrides;
    overrides.rig = *options.rig;
    overrides.blend = options.blend;
    overrides.weights = options.weights;
    rig = load_rig_with_overrides(overrides);
  }
  const std::unique_ptr<io::PointFile> file = open_point_file(options.input);
  const Geometry geometry = geometry_of(*file);
  if (!geometry.is_mesh()) {
    if (options.arap) throw InputError("--arap: " + options.input + ": no faces: the mesh deformer needs a mesh");
    if (request.colour.kind == Kind::Energy) {
      throw InputError("--color: energy: " + options.input + ": no faces: the ARAP energy is per face of a mesh");
    }
  }

  std::optional<Deformation> deformation;
  if (rig) {
    deformation.emplace();
    deformation->rig = &*rig;
    deformation->rig_path = *options.rig;
    if (rig->weights.mask) {
      if (!file->has_attribute(*rig->weights.mask)) {
        throw InputError(options.input + ": the rig's weights.mask names attribute '" + *rig->weights.mask +
                         "', which this file does not have");
      }
      deformation->mask = file->read_scalar(*rig->weights.mask);
    }
    DeformOptions mesh_options;
    mesh_options.arap = options.arap;
    if (geometry.is_mesh() && needs_mesh_deformer(mesh_options, *rig)) {
      mesh::MeshDeformSettings settings;
      settings.arap = options.arap;
      settings.iterations = options.iterations.value_or(1);
      if (options.arap) deformation->face_stiffness = face_stiffness(options, *file, geometry);
      settings.face_stiffness = deformation->face_stiffness;
      try {
        deformation->mesh_deformer.emplace(geometry.mesh, *rig, deformation->mask, settings);
      } catch (const InputError& error) {
        throw InputError(*options.rig + ": " + error.what());
      }
    }
  }

  std::vector<Panel> panels;
  if (request.compare.empty()) {
    panels.push_back(make_panel(*file, geometry, deformation ? &*deformation : nullptr, request, std::nullopt, options));
  } else {
    for (BlendMode mode : request.compare) {
      panels.push_back(make_panel(*file, geometry, &*deformation, request, mode, options));
    }
  }

  const Range range = range_of(panels);
  if (request.colour.kind != Kind::None) {
    log << "probedeform: render: color " << request.colour.text << " in [" << exact(range.low) << ", "
        << exact(range.high) << "]\n";
  }
  const Scene scene = scene_of(panels, !panels.front().title.empty());
  const double diagonal = scene.diagonal;
  const render::Camera camera = request.camera.value_or(
      render::frame_box(scene.box.low, scene.box.high, request.size.width, request.size.height));
  const std::vector<Rgb> own_colours = request.colour.kind == Kind::None && !geometry.is_mesh() ? file_colours(*file) : std::vector<Rgb>{};

  const int count = static_cast<int>(panels.size());
  render::Image picture(request.size.width * count, request.size.height, request.background);
  for (int i = 0; i < count; ++i) {
    picture.paste(draw_panel(panels[i], geometry, own_colours, range, diagonal, camera, request),
                  i * request.size.width, 0);
  }
  render::write_png(picture, options.output);
  return 0;
}

}  // namespace probedeform
