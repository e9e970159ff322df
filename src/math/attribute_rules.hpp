#pragma once
// How each attribute of a point follows the deformation at that point (math.md "Attributes
// carried by a point"). At a point the deformer applies x -> J x + offset; R_J is J's
// rotation (exactly exp([ω̄]x) in lie mode, the right polar factor otherwise), passed in by
// the caller. Every rule returns its input unchanged, bit for bit (-0 included), where J
// (or, for quaternions, R_J) is exactly the identity, so a still rig or one that only
// translates leaves every attribute but points as it was.
//
// Matrices are in the column-vector convention of math/types.hpp; as spans of components
// they are row-major (math.md: files store matrices row-major).
#include <cstddef>
#include <span>
#include <string_view>

#include "math/types.hpp"

namespace probedeform {

// The types of math.md's table. Their names in rigs and on the command line ("point",
// "vector", "normal", "quaternion", "quaternion-wxyz", "matrix", "none") are
// rig/attribute_type.hpp's.
enum class AttributeType {
  Point,           // deformed like P: J p + offset
  Vector,          // J v
  Normal,          // J^-T n, scaled back to |n|
  QuaternionXyzw,  // "quaternion": q(R_J) ⊗ q, stored x y z w (Houdini's order)
  QuaternionWxyz,  // the same, stored w x y z (3DGS's rot_0..3)
  Matrix,          // 3x3: J M; 4x4: linear part J L(M), translation like a point
  None,            // carried bit for bit
};

// The type an attribute has by default, from its (Houdini) name, case-sensitive: v, up,
// accel, force -> vector; N -> normal; orient -> quaternion; transform -> matrix; anything
// else (rest, pscale, scale, Cd, id, ...) -> none. Format spellings (PLY's nx ny nz) are the
// reader's to map to these names.
AttributeType default_attribute_type(std::string_view attribute_name);

// The component counts the type takes: {3}, {4} or {9, 16}; empty for none (any count).
std::span<const std::size_t> attribute_component_counts(AttributeType type);
bool accepts_component_count(AttributeType type, std::size_t components);

// The rules one by one: the reference.
Vec3 deform_point(const Affine& map, const Vec3& p);
Vec3 deform_vector(const Mat3& j, const Vec3& v);
// J^-T n through the cofactor matrix (a singular J still gives a direction), scaled to |n|:
// a unit normal stays unit, a zero normal stays zero. Where the cofactor maps n to zero
// (J of rank <= 1), zero.
Vec3 deform_normal(const Mat3& j, const Vec3& n);
// q(R_J) ⊗ q with the input's length (q(R_J) is unit, so only rounding is removed) and the
// input's hemisphere: w >= 0 stays w >= 0, w < 0 stays w <= 0. Zero stays zero.
Vec4 deform_quaternion_xyzw(const Mat3& r_j, const Vec4& q);
Vec4 deform_quaternion_wxyz(const Mat3& r_j, const Vec4& q);
Mat3 deform_matrix(const Mat3& j, const Mat3& m);
// Linear part J L(M), translation J T(M) + offset, last row kept: A M for an affine M.
Mat4 deform_matrix(const Affine& map, const Mat4& m);

// One point's linear map and its rotation, what deform_attribute needs.
struct AttributeFrame {
  Affine map;                        // x -> map.linear x + map.offset, map.linear = J
  Mat3 rotation = Mat3::Identity();  // R_J
};

// The rule of `type` applied in place to one point's components (3, 4, 9 or 16 numbers,
// matrices row-major). Throws std::invalid_argument when the type does not take that many
// components (accepts_component_count); the caller checks names and counts up front.
void deform_attribute(AttributeType type, const AttributeFrame& at, std::span<double> components);

}  // namespace probedeform
