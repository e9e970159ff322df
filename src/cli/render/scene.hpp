#pragma once
// `render`'s scene: what a rig does to the file (shared by every panel), one panel per blend
// mode (the geometry as drawn, the --color values, the probes), the box the camera frames
// over every panel, and one panel drawn: shaded triangles, points as splats or Gaussian
// splats as their ellipses, the probes, the colour bar and the title.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "cli/render/colours.hpp"
#include "cli/render/command.hpp"
#include "cli/render/geometry.hpp"
#include "cli/render/options.hpp"
#include "cli/render/probes.hpp"
#include "io/point_file.hpp"
#include "math/blend.hpp"
#include "math/types.hpp"
#include "mesh/mesh_deformer.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"
#include "rig/rig.hpp"

namespace probedeform::detail {

// What a rig does to the file, shared by every panel: the mesh deformer's precompute (the
// weights and the factor do not depend on the blend mode) and the mask.
struct Deformation {
  const Rig* rig = nullptr;
  std::string rig_path;
  std::vector<double> mask;
  std::optional<mesh::MeshDeformer> mesh_deformer;
  std::vector<double> face_stiffness;  // α per triangle, or empty (all 1)
};

// α per triangle from --stiffness (a face attribute, else a vertex attribute averaged), or
// empty without it.
std::vector<double> face_stiffness(const RenderOptions& options, const io::PointFile& file, const Geometry& geometry);

struct Panel {
  std::string title;
  std::vector<Vec3> positions;    // per point or vertex, as drawn
  std::vector<Mat3> covariances;  // per Gaussian splat, as drawn; empty for other files
  Values values;                  // what --color shows; empty without it
  std::vector<ProbeDrawing> probes;
};

// The file at rest (`deformation` null: untitled, no probes), or as `choice` says: deformed
// with the rig's blend or choice.blend (which titles the panel), or at rest with the probes
// at their rest frames (titled "rest").
Panel make_panel(const io::PointFile& file, const Geometry& geometry, Deformation* deformation, const Request& request,
                 const PanelChoice& choice, const RenderOptions& options);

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

// What the camera frames: the drawn geometry and the probes' rest and posed centres over
// every panel, then the probes' arms; with titles, room above for them.
struct Scene {
  Box box;
  double diagonal = 0.0;  // of the geometry and the centres, which sets the arms' length
};

Scene scene_of(const std::vector<Panel>& panels, bool titled);

// One panel, request.size large: `own_colours` (the file's, or empty) colour uncoloured
// points; `range` scales the --color values.
render::Image draw_panel(const Panel& panel, const Geometry& geometry, const std::vector<render::Rgb>& own_colours,
                         const Range& range, double diagonal, const render::Camera& camera, const Request& request);

}  // namespace probedeform::detail
