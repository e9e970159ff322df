#include "math/attribute_rules.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "math/rotation_quaternion.hpp"

namespace probedeform {
namespace {

struct DefaultName {
  std::string_view attribute;
  AttributeType type;
};

// Houdini's type info for its standard attribute names.
constexpr std::array<DefaultName, 7> kDefaultTypes = {{
    {"v", AttributeType::Vector},
    {"up", AttributeType::Vector},
    {"accel", AttributeType::Vector},
    {"force", AttributeType::Vector},
    {"N", AttributeType::Normal},
    {"orient", AttributeType::QuaternionXyzw},
    {"transform", AttributeType::Matrix},
}};

constexpr std::array<std::size_t, 1> kThree = {3};
constexpr std::array<std::size_t, 1> kFour = {4};
constexpr std::array<std::size_t, 2> kMatrix = {9, 16};

bool is_identity(const Mat3& m) { return m == Mat3::Identity(); }

// The quaternion rule on (w, x, y, z).
detail::QuatOf<double> rotate_quaternion(const Mat3& r_j, const detail::QuatOf<double>& q) {
  const double length2 = detail::squared_norm(q);
  if (is_identity(r_j) || length2 == 0.0) return q;
  const detail::QuatOf<double> p = detail::hamilton_product(detail::quaternion_of(detail::rows_of(r_j)), q);
  double scale = std::sqrt(length2 / detail::squared_norm(p));
  // Same hemisphere as the input: the sign of w (w >= 0, -0 included, counts as one side).
  if ((q.w >= 0.0) != (p.w >= 0.0) && p.w != 0.0) scale = -scale;
  return {p.w * scale, p.x * scale, p.y * scale, p.z * scale};
}

}  // namespace

AttributeType default_attribute_type(std::string_view attribute_name) {
  for (const DefaultName& entry : kDefaultTypes) {
    if (entry.attribute == attribute_name) return entry.type;
  }
  return AttributeType::None;
}

std::span<const std::size_t> attribute_component_counts(AttributeType type) {
  switch (type) {
    case AttributeType::Point:
    case AttributeType::Vector:
    case AttributeType::Normal:
      return kThree;
    case AttributeType::QuaternionXyzw:
    case AttributeType::QuaternionWxyz:
      return kFour;
    case AttributeType::Matrix:
      return kMatrix;
    case AttributeType::None:
      break;
  }
  return {};
}

bool accepts_component_count(AttributeType type, std::size_t components) {
  if (type == AttributeType::None) return true;
  for (std::size_t count : attribute_component_counts(type)) {
    if (count == components) return true;
  }
  return false;
}

Vec3 deform_point(const Affine& map, const Vec3& p) {
  if (!is_identity(map.linear)) return map.apply(p);
  // J = I: p + offset, and where the offset is 0 the component keeps its bits (-0 + 0 = +0).
  Vec3 result = p;
  for (int i = 0; i < 3; ++i) {
    if (map.offset[i] != 0.0) result[i] += map.offset[i];
  }
  return result;
}

Vec3 deform_vector(const Mat3& j, const Vec3& v) { return is_identity(j) ? v : Vec3(j * v); }

Vec3 deform_normal(const Mat3& j, const Vec3& n) {
  const double length = n.norm();
  if (is_identity(j) || length == 0.0) return n;
  // cof(J) = det(J) J^-T: the direction of J^-T n up to the sign of det J.
  Mat3 cofactor;
  cofactor.col(0) = j.col(1).cross(j.col(2));
  cofactor.col(1) = j.col(2).cross(j.col(0));
  cofactor.col(2) = j.col(0).cross(j.col(1));
  const Vec3 result = cofactor * n;
  const double result_length = result.norm();
  if (result_length == 0.0) return Vec3::Zero();
  const double scale = (j.determinant() < 0.0 ? -length : length) / result_length;
  return result * scale;
}

Vec4 deform_quaternion_xyzw(const Mat3& r_j, const Vec4& q) {
  const detail::QuatOf<double> p = rotate_quaternion(r_j, {q[3], q[0], q[1], q[2]});
  return {p.x, p.y, p.z, p.w};
}

Vec4 deform_quaternion_wxyz(const Mat3& r_j, const Vec4& q) {
  const detail::QuatOf<double> p = rotate_quaternion(r_j, {q[0], q[1], q[2], q[3]});
  return {p.w, p.x, p.y, p.z};
}

Mat3 deform_matrix(const Mat3& j, const Mat3& m) { return is_identity(j) ? m : Mat3(j * m); }

Mat4 deform_matrix(const Affine& map, const Mat4& m) {
  Mat4 result = m;
  result.topLeftCorner<3, 3>() = deform_matrix(map.linear, linear_part(m));
  result.topRightCorner<3, 1>() = deform_point(map, translation_part(m));
  return result;
}

void deform_attribute(AttributeType type, const AttributeFrame& at, std::span<double> c) {
  if (!accepts_component_count(type, c.size())) {
    throw std::invalid_argument("deform_attribute: " + std::to_string(c.size()) +
                                " components do not fit the attribute's type");
  }
  const auto store3 = [&](const Vec3& v) {
    for (int i = 0; i < 3; ++i) c[static_cast<std::size_t>(i)] = v[i];
  };
  const auto store4 = [&](const Vec4& v) {
    for (int i = 0; i < 4; ++i) c[static_cast<std::size_t>(i)] = v[i];
  };
  switch (type) {
    case AttributeType::Point:
      store3(deform_point(at.map, Vec3(c[0], c[1], c[2])));
      return;
    case AttributeType::Vector:
      store3(deform_vector(at.map.linear, Vec3(c[0], c[1], c[2])));
      return;
    case AttributeType::Normal:
      store3(deform_normal(at.map.linear, Vec3(c[0], c[1], c[2])));
      return;
    case AttributeType::QuaternionXyzw:
      store4(deform_quaternion_xyzw(at.rotation, Vec4(c[0], c[1], c[2], c[3])));
      return;
    case AttributeType::QuaternionWxyz:
      store4(deform_quaternion_wxyz(at.rotation, Vec4(c[0], c[1], c[2], c[3])));
      return;
    case AttributeType::Matrix:
      if (c.size() == 9) {
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> m(c.data());
        m = deform_matrix(at.map.linear, Mat3(m));
      } else {
        Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> m(c.data());
        m = deform_matrix(at.map, Mat4(m));
      }
      return;
    case AttributeType::None:
      return;
  }
}

}  // namespace probedeform
