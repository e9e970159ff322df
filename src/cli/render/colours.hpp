#pragma once
// The values `render --color` shows (a probe's weight, the displacement, the ARAP energy
// per face, a stiffness or any scalar attribute), their range over every panel and the
// colour each takes on the map; and the file's own colours, for uncoloured points.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "cli/render/geometry.hpp"
#include "cli/render/options.hpp"
#include "deform/deform_frame.hpp"
#include "io/point_file.hpp"
#include "math/types.hpp"
#include "mesh/mesh_deformer.hpp"
#include "render/image.hpp"
#include "rig/rig.hpp"

namespace probedeform::detail {

// A scalar attribute: per triangle when the file has it on its faces, else per point.
struct Values {
  std::vector<double> values;
  bool per_face = false;
};

// Attribute `name`, per face where the file has it on its faces. Throws InputError
// "OPTION: PATH has no scalar attribute ..." listing the attributes it has.
Values attribute_values(const io::PointFile& file, const Geometry& geometry, const std::string& name,
                        const std::string& option, const std::string& path);

// The file's own colours: red green blue (0-255 in an integer type, 0-1 in a float type),
// or Cd (0-1); empty without either.
std::vector<render::Rgb> file_colours(const io::PointFile& file);

// The index of --color weight:NAME's probe. Throws InputError listing the rig's probes.
std::size_t probe_index(const Rig& rig, const ColourMode& colour);

// The weight of probe `probe` at every point, as the vertex deformer sees it: distance
// weights of the rotation component, times the mask and the envelope.
std::vector<double> point_weight_values(const Rig& rig, const DeformFrame& frame, const Geometry& geometry,
                                        std::span<const double> mask, std::size_t probe);

// α a |Â - B̂|² per triangle of the last solve: the blended target against the solved map
// (the first iteration's target: later iterations aim some faces at R(B̂) S(Â) instead).
std::vector<double> face_energies(const mesh::MeshDeformer& deformer, const DeformFrame& frame,
                                  std::span<const double> stiffness);

// |x - x0| per point: how far each point moved from its rest position.
std::vector<double> displacement_values(const Geometry& geometry, const std::vector<Vec3>& positions);

struct Range {
  double low = 0.0, high = 0.0;
};

// The finite values' [min, max] over every panel's values ([0, 0] when there is none).
Range range_of(std::span<const std::span<const double>> panels);

// The shortest text that reads back to the same double.
std::string exact(double value);

// `value` on the colour map, scaled to `range` (the map's middle for an empty range).
render::Rgb value_colour(double value, const Range& range);

}  // namespace probedeform::detail
