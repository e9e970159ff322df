// `render`'s scene: the deformation, the panels, their framing and drawing (render_scene.hpp).
#include "cli/render/scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "cli/mesh_deform.hpp"
#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "mesh/face_stiffness.hpp"
#include "render/annotation.hpp"
#include "render/rasteriser.hpp"
#include "util/error.hpp"

namespace probedeform::detail {

using render::Rgb;

namespace {

constexpr Rgb kMeshColour{150, 166, 194};  // neutral grey-blue
constexpr Rgb kPointColour{104, 128, 178};
// Default splat radius: about kSplatCoverage of the picture's area per point, within
// [kSmallestSplat, kLargestSplat] pixels: a few pixels for a handful of points, one pixel
// for a hundred thousand in a small picture.
constexpr double kSplatCoverage = 0.5, kSmallestSplat = 1.0, kLargestSplat = 4.0;
constexpr int kTitleScale = 2, kTitleMargin = 8;
// Titled panels frame a box this fraction of its diagonal taller, which leaves the title room.
constexpr double kTitleRoom = 0.12;

// Errors about probes come from the maths ("probe 'tip': ..."); say which rig they are in.
template <typename Make>
DeformFrame frame_of(Make make, const Rig& rig, double frame, const std::string& rig_path) {
  try {
    return make(rig, frame);
  } catch (const InputError& error) {
    throw InputError(rig_path + ": " + error.what());
  }
}

// Probe `probe`'s weight at every vertex, as the mesh deformer holds it.
std::vector<double> vertex_weight_values(const mesh::MeshDeformer& deformer, std::size_t probe) {
  const mesh::ElementWeights& weights = deformer.weights().vertices;
  std::vector<double> values(weights.probe_count == 0 ? 0 : weights.rotation.size() / weights.probe_count);
  for (std::size_t v = 0; v < values.size(); ++v) values[v] = weights.rotation[v * weights.probe_count + probe];
  return values;
}

double default_splat_radius(std::size_t points, const PictureSize& size) {
  const double area = static_cast<double>(size.width) * size.height;
  const double radius =
      std::sqrt(kSplatCoverage * area / static_cast<double>(std::max<std::size_t>(points, 1)) / std::numbers::pi);
  return std::clamp(radius, kSmallestSplat, kLargestSplat);
}

}  // namespace

std::vector<double> face_stiffness(const RenderOptions& options, const io::PointFile& file, const Geometry& geometry) {
  if (!options.stiffness) return {};
  const Values values = attribute_values(file, geometry, *options.stiffness, "--stiffness", options.input);
  if (values.per_face) return values.values;
  return mesh::stiffness_from_vertices(geometry.mesh, values.values);
}

Panel make_panel(const io::PointFile& file, const Geometry& geometry, Deformation* deformation, const Request& request,
                 const PanelChoice& choice, const RenderOptions& options) {
  using Kind = ColourMode::Kind;
  Panel panel;
  const ColourMode& colour = request.colour;
  if (!deformation || choice.rest) {
    panel.positions = to_vec3(geometry.rest);
    if (geometry.splats) panel.covariances = geometry.splats->covariance;
    if (colour.kind == Kind::Attribute || colour.kind == Kind::Stiffness) {
      panel.values = attribute_values(file, geometry, colour.name, "--color", options.input);
    }
    if (!deformation) return panel;
  }
  Rig rig = *deformation->rig;
  if (choice.blend) {
    rig.blend = *choice.blend;
    panel.title = std::string(blend_mode_name(*choice.blend));
  }
  try {
    panel.probes = probe_drawings(rig, request.frame);
  } catch (const InputError& error) {
    throw InputError(deformation->rig_path + ": " + error.what());
  }
  std::optional<std::size_t> probe;
  if (colour.kind == Kind::Weight) probe = probe_index(rig, colour);
  if (choice.rest) {
    // Nothing moves: the probes at their rest frames, every displacement 0, the weights
    // those of the deformed panels.
    panel.title = "rest";
    for (ProbeDrawing& drawing : panel.probes) drawing.posed = drawing.rest;
    if (probe && deformation->mesh_deformer) {
      panel.values.values = vertex_weight_values(*deformation->mesh_deformer, *probe);
    } else if (probe) {
      const DeformFrame frame = frame_of(make_deform_frame, rig, request.frame, deformation->rig_path);
      panel.values.values = point_weight_values(rig, frame, geometry, deformation->mask, *probe);
    }
    if (colour.kind == Kind::Displacement) panel.values.values.assign(panel.positions.size(), 0.0);
    return panel;
  }
  if (deformation->mesh_deformer) {
    mesh::MeshDeformer& deformer = *deformation->mesh_deformer;
    const DeformFrame frame = frame_of(make_mesh_deform_frame, rig, request.frame, deformation->rig_path);
    mesh::MeshFrame out;
    deformer.deform(frame, out);
    panel.positions = std::move(out.positions);
    if (probe) panel.values.values = vertex_weight_values(deformer, *probe);
    if (colour.kind == Kind::Energy) panel.values = {face_energies(deformer, frame, deformation->face_stiffness), true};
  } else {
    const DeformFrame frame = frame_of(make_deform_frame, rig, request.frame, deformation->rig_path);
    std::vector<double> deformed(geometry.rest.size());
    std::vector<double> linear_maps(geometry.splats ? 3 * geometry.rest.size() : 0);  // J per splat
    deform_points(frame, PointBuffers{geometry.rest, deformed, deformation->mask, {}, {}, linear_maps});
    panel.positions = to_vec3(deformed);
    if (geometry.splats) panel.covariances = deformed_covariances(geometry.splats->covariance, linear_maps);
    if (probe) panel.values.values = point_weight_values(rig, frame, geometry, deformation->mask, *probe);
  }
  if (colour.kind == Kind::Displacement) {
    panel.values.values = displacement_values(geometry, panel.positions);
  }
  if (colour.kind == Kind::Attribute || colour.kind == Kind::Stiffness) {
    panel.values = attribute_values(file, geometry, colour.name, "--color", options.input);
  }
  return panel;
}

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
        corners[k] = !coloured               ? kMeshColour
                     : panel.values.per_face ? value_colour(values[t], range)
                                             : value_colour(values[tri[k]], range);
      }
      scene.triangle(panel.positions[tri[0]], panel.positions[tri[1]], panel.positions[tri[2]], corners[0], corners[1],
                     corners[2]);
    }
  } else if (geometry.splats) {
    // Far to near, so that each ellipse is blended over those behind it; ties in file order.
    const render::Projection projection(camera, request.size.width, request.size.height);
    std::vector<double> depth(panel.positions.size());
    std::vector<std::size_t> order(panel.positions.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
      order[i] = i;
      depth[i] = (panel.positions[i] - camera.from).dot(projection.forward());
      // A point that is not finite is not drawn; -inf keeps the order strict.
      if (std::isnan(depth[i])) depth[i] = -std::numeric_limits<double>::infinity();
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return depth[a] > depth[b]; });
    const Splats& splats = *geometry.splats;
    for (const std::size_t i : order) {
      const Rgb colour = coloured ? value_colour(values[i], range) : splats.colour[i];
      scene.gaussian(panel.positions[i], panel.covariances[i], colour, splats.opacity[i]);
    }
  } else {
    const double radius = request.point_size.value_or(default_splat_radius(panel.positions.size(), request.size));
    for (std::size_t i = 0; i < panel.positions.size(); ++i) {
      const Rgb colour = coloured              ? value_colour(values[i], range)
                         : own_colours.empty() ? kPointColour
                                               : own_colours[i];
      scene.splat(panel.positions[i], radius, colour);
    }
  }
  render::Image picture = scene.image();
  draw_probes(picture, panel.probes, diagonal, camera, request.background);
  if (coloured) render::draw_colour_bar(picture, range.low, range.high, request.colour.text, request.text_colour);
  if (!panel.title.empty()) {
    // Centred, or at the left where the colour bar's label takes the top right.
    const int x = coloured ? kTitleMargin : (picture.width() - render::text_width(panel.title, kTitleScale)) / 2;
    render::draw_text(picture, x, kTitleMargin, panel.title, request.text_colour, kTitleScale);
  }
  return picture;
}

}  // namespace probedeform::detail
