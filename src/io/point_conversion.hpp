#pragma once
// A point file of any format as PLY or XYZ (`probedeform convert`), and what such a
// conversion cannot carry.
//
//   - PLY holds everything a PointFile exposes. A PlyFile source is copied whole (other
//     elements, comments, list properties, its encoding and header text). Any other source
//     becomes a binary little-endian file with one "vertex" element holding each scalar
//     attribute as a property of the attribute's own type, in the source's order.
//   - XYZ holds positions x y z and normals nx ny nz (all three present), as Float64.
//
// Values travel as doubles, which hold every ScalarType exactly, so a value written into
// the attribute's own type comes back unchanged.
#include <string>
#include <vector>

#include "io/ply.hpp"
#include "io/point_file.hpp"
#include "io/xyz.hpp"

namespace probedeform::io {

PlyFile ply_from_points(const PointFile& source);

XyzFile xyz_from_points(const PointFile& source);

// The attributes of `source` that ply_from_points / xyz_from_points leave out, in the
// source's order: list attributes of a source that is not a PlyFile (PointFile reads
// scalars only); for XYZ everything but x y z and nx ny nz. `target` is Ply or Xyz
// (std::invalid_argument otherwise).
std::vector<std::string> attributes_lost_in(const PointFile& source, FileFormat target);

}  // namespace probedeform::io
