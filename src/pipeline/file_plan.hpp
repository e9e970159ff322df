#pragma once
// What the deformer transforms in one point file, decided from its attributes, the rig and
// the caller's options, before any point is deformed (pipeline/attribute_plan.hpp for the
// types of attributes). The command line's deform and the library's Deformer plan alike.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "io/point_file.hpp"
#include "pipeline/attribute_plan.hpp"
#include "pipeline/point_attributes.hpp"
#include "rig/rig.hpp"

namespace probedeform {

// What a caller asks of each file beyond the rig. Errors name the options as the command
// line spells them (--vector, --attribute, --velocity-from-motion, --write-jacobian).
struct FileOptions {
  std::vector<std::string> vectors;           // NAME is a vector (v is by default)
  std::vector<std::string> attributes;        // "NAME=TYPE"
  bool splats = true;                         // false: a Gaussian splat's shape and colour are carried unchanged
  bool velocity_from_motion = false;          // v gets the velocity of the deformation itself
  std::optional<std::string> write_jacobian;  // a new 3x3 attribute of that name: J per point
};

// The rig's mask; the vectors and the normal N, which every backend deforms; and the
// attributes that follow each point's J and R_J (points, quaternions, matrices, other
// normals, splats).
struct FilePlan {
  std::optional<std::string> mask;
  std::vector<AttributeTriple> vectors;
  std::optional<std::size_t> velocity;  // index into vectors of `v`
  std::optional<AttributeTriple> normals;
  AttributePlan typed;
};

// Throws InputError naming `path` for a mask or typed attribute the file lacks, an
// attribute option that is malformed, or velocity_from_motion without a velocity.
FilePlan plan_file(const io::PointFile& file, const Rig& rig, const FileOptions& options, const std::string& path);

// Adds to `file` what the options write and it lacks: a velocity v for velocity_from_motion,
// and the write_jacobian matrix. InputError naming `path` where the format cannot hold them.
void add_written_attributes(io::PointFile& file, const FileOptions& options, const std::string& path);

}  // namespace probedeform
