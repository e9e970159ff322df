#pragma once
// How an OpenVDB point grid's attributes appear as the named scalar attributes of a
// io::PointFile (what `deform`, `compare` and `convert` see), and back:
//   - P (positions, world space)    -> x y z
//   - v                             -> vx vy vz
//   - N                             -> nx ny nz
//   - any other 3-vector NAME       -> NAME_x NAME_y NAME_z
//   - any other k-element value or stride-k array NAME -> NAME[0] ... NAME[k-1]
//   - group NAME                    -> group:NAME (uint8, 0 or 1)
//   - scalars keep their name.
// The same spellings are the ones the PLY side uses (x y z, nx ny nz, vx vy vz), so a scan
// converted to VDB and back keeps its property names.
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace probedeform::vdb {

inline constexpr std::string_view kGroupPrefix = "group:";

// The three scalar names of 3-vector attribute `name`.
std::array<std::string, 3> vector_component_names(std::string_view name);

// The k-th scalar name of a k-element (non-3-vector) or strided attribute.
std::string element_name(std::string_view name, unsigned index);

// The 3-vector attribute whose component `scalar` is, and which component (0..2), if
// `scalar` is spelled as one: "x" -> (P, 0), "vy" -> (v, 1), "Cd_z" -> (Cd, 2).
struct VectorComponent {
  std::string vector;
  unsigned component;
};
std::optional<VectorComponent> as_vector_component(std::string_view scalar);

}  // namespace probedeform::vdb
