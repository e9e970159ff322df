#pragma once
// Which attributes of a point file the deformer transforms, by naming convention:
// positions x y z; normals nx ny nz (J^-T, scaled back to their length); vectors (J) named by a prefix,
// `v` by default: vx vy vz or v_x v_y v_z. Everything else is carried bit for bit.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "io/point_file.hpp"

namespace probedeform {

using AttributeTriple = std::array<std::string, 3>;

inline const AttributeTriple kPositionNames = {"x", "y", "z"};

// The three attribute names of vector `prefix` present in `file` (NAMEx or NAME_x
// spellings), or nullopt when the file has no such triple.
std::optional<AttributeTriple> find_vector(const io::PointFile& file, const std::string& prefix);

// The normal triple (nx ny nz, or normal_x ...) if present.
std::optional<AttributeTriple> find_normals(const io::PointFile& file);

}  // namespace probedeform
