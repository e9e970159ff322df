#pragma once
// Which attributes of a point file follow the deformation, and how (docs/math.md,
// "Attributes carried by a point"): every attribute has a type, by default from its name
// (Houdini's: v up accel force are vectors, N a normal, orient a quaternion, transform a
// matrix; anything else is carried bit for bit), overridden by the rig's "attributes",
// then by --attribute NAME=TYPE; --vector NAME adds NAME as a vector.
//
// An attribute is a run of scalars in the file, found by its spellings: a 3-component one
// as NAMEx NAMEy NAMEz, NAME_x NAME_y NAME_z, NAME_0 .. NAME_2 or NAME[0] .. NAME[2] (N:
// nx ny nz; v: vx vy vz); a quaternion as NAME_x .. NAME_w, NAME_0 .. NAME_3 or
// NAME[0] .. NAME[3], in its type's stored order; a matrix as NAME_00 .. NAME_22 (or
// NAME_33), NAME_0 .. NAME_8 (or NAME_15) or NAME[0] ..., row by row.
//
// Gaussian splats (3D Gaussian splatting PLY): a file with scale_0..2 and rot_0..3, whose
// covariance and spherical harmonics follow J and R_J (math/splat_covariance.hpp,
// math/sh_rotation.hpp), unless turned off.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/point_file.hpp"
#include "math/attribute_rules.hpp"
#include "rig/rig.hpp"

namespace probedeform {

struct TypedAttribute {
  std::string name;
  AttributeType type = AttributeType::None;
  std::vector<std::string> components;  // the file's scalars, in the type's order
};

struct SplatAttributes {
  std::vector<std::string> scale;   // scale_0 .. scale_2 (log standard deviations)
  std::vector<std::string> rot;     // rot_0 .. rot_3 (w x y z)
  std::vector<std::string> f_rest;  // 3K coefficients, channel after channel
  int degree = 0;                   // of the spherical harmonics: K = 0, 3, 8, 15
};

struct AttributeRequest {
  std::vector<RigAttribute> overrides;  // the rig's, then the command line's (later wins)
  std::vector<std::string> vectors;     // --vector NAME
  bool splats = true;                   // --splats auto; false: off
};

struct AttributePlan {
  std::vector<TypedAttribute> attributes;  // every attribute that follows (type not None)
  std::optional<SplatAttributes> splats;
  std::vector<std::string> jacobian;  // --write-jacobian: J's 9 scalars, row by row, or none

  bool empty() const { return attributes.empty() && !splats && jacobian.empty(); }
};

// Throws InputError naming `path` and the attribute for an override or --vector naming an
// attribute the file lacks, or one whose components do not fit its type.
AttributePlan plan_attributes(const io::PointFile& file, const AttributeRequest& request, const std::string& path);

// "--attribute NAME=TYPE" parsed; InputError naming the option otherwise.
RigAttribute parse_attribute_option(const std::string& option);

// The scalar names of attribute `name` with `count` components in `file`, in the first
// spelling the file has, or nothing.
std::optional<std::vector<std::string>> find_components(const io::PointFile& file, const std::string& name,
                                                        std::size_t count);

}  // namespace probedeform
