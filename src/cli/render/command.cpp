// `probedeform render` (render_command.hpp): the options checked, the file read and
// deformed into one panel per blend mode, the panels framed by one camera, drawn side by
// side and written as a PNG.
#include "cli/render/command.hpp"

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "cli/deform_command.hpp"
#include "cli/deform_plan.hpp"
#include "cli/mesh_deform.hpp"
#include "cli/render/colours.hpp"
#include "cli/render/geometry.hpp"
#include "cli/render/options.hpp"
#include "cli/render/scene.hpp"
#include "mesh/mesh_deformer.hpp"
#include "pipeline/point_files.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"

namespace probedeform {

int run_render(const RenderOptions& options, std::ostream& log) {
  using namespace detail;
  using render::Rgb;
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
  const Geometry geometry = geometry_of(*file, options.input);
  if (geometry.splats && options.point_size) {
    throw InputError("--point-size: " + options.input +
                     ": Gaussian splats are drawn as their own ellipses (2 standard deviations)");
  }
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
    panels.push_back(make_panel(*file, geometry, deformation ? &*deformation : nullptr, request, {}, options));
  } else {
    for (const PanelChoice& choice : request.compare) {
      panels.push_back(make_panel(*file, geometry, &*deformation, request, choice, options));
    }
  }

  std::vector<std::span<const double>> shown;
  for (const Panel& panel : panels) shown.push_back(panel.values.values);
  const Range range = range_of(shown);
  if (request.colour.kind != Kind::None) {
    log << "probedeform: render: color " << request.colour.text << " in [" << exact(range.low) << ", "
        << exact(range.high) << "]\n";
  }
  const Scene scene = scene_of(panels, !panels.front().title.empty());
  const double diagonal = scene.diagonal;
  const render::Camera camera = request.camera.value_or(
      render::frame_box(scene.box.low, scene.box.high, request.size.width, request.size.height));
  const std::vector<Rgb> own_colours =
      request.colour.kind == Kind::None && !geometry.is_mesh() ? file_colours(*file) : std::vector<Rgb>{};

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
