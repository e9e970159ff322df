#pragma once
// How an OpenVDB point grid's attributes appear as the named scalar attributes of a
// io::PointFile (what `deform`, `compare` and `convert` see), and back:
//   - P (positions, world space)    -> x y z
//   - v                             -> vx vy vz
//   - N                             -> nx ny nz
//   - any other 3-vector NAME       -> NAME_x NAME_y NAME_z
//   - a quaternion NAME (quats)     -> NAME_x NAME_y NAME_z NAME_w (Houdini's order)
//   - a matrix NAME (mat3s, mat4s)  -> NAME_00 NAME_01 ... NAME_22 (or ... NAME_33), row by row
//   - a stride-k array NAME         -> NAME_0 ... NAME_{k-1} (each element spelled as above)
//   - group NAME                    -> group:NAME (uint8, 0 or 1)
//   - scalars keep their name.
// The same spellings are the ones the PLY side uses (x y z, nx ny nz, vx vy vz, and the
// Gaussian-splat files' scale_0 f_rest_44), so a cache converted to PLY and back keeps its
// attributes, and every name is one OpenVDB accepts (it refuses brackets: "orient[0]").
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace probedeform::vdb {

inline constexpr std::string_view kGroupPrefix = "group:";

// The three scalar names of 3-vector attribute `name`.
std::array<std::string, 3> vector_component_names(std::string_view name);

// The scalar names of quaternion attribute `name`: x, y, z, w.
std::array<std::string, 4> quaternion_component_names(std::string_view name);

// The scalar names of `size` x `size` matrix attribute `name` (3 or 4), row by row.
std::vector<std::string> matrix_component_names(std::string_view name, unsigned size);

// The name of element `index` of a strided array attribute: NAME_index.
std::string array_element_name(std::string_view name, unsigned index);

// The 3-vector attribute whose component `scalar` is, and which component (0..2), if
// `scalar` is spelled as one: "x" -> (P, 0), "vy" -> (v, 1), "Cd_z" -> (Cd, 2).
struct VectorComponent {
  std::string vector;
  unsigned component;
};
std::optional<VectorComponent> as_vector_component(std::string_view scalar);

}  // namespace probedeform::vdb
