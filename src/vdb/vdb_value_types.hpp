#pragma once
// The attribute value types OpenVDB registers in openvdb::initialize() (other than groups
// and strings), as C++ types, and their elements as doubles. Included only by the .cpp
// files of src/vdb, after the OpenVDB headers.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <type_traits>

#include <openvdb/openvdb.h>

#include "io/scalar_type.hpp"

namespace probedeform::vdb {

// How many doubles one value of T is, and its elements read and written as doubles.
template <class T>
struct ValueElements {
  static constexpr unsigned count = 1;
  static double get(const T& value, unsigned) { return static_cast<double>(value); }
  static void set(T& value, unsigned, double element) {
    if constexpr (std::is_same_v<T, bool>) {
      value = element != 0.0;
    } else if constexpr (std::is_integral_v<T>) {
      // Round half away from zero and clamp, as io::Column does; NaN becomes 0.
      if (std::isnan(element)) {
        value = 0;
        return;
      }
      const double lowest = static_cast<double>(std::numeric_limits<T>::lowest());
      const double highest = static_cast<double>(std::numeric_limits<T>::max());
      const double rounded = std::round(element);
      value = rounded <= lowest    ? std::numeric_limits<T>::lowest()
              : rounded >= highest ? std::numeric_limits<T>::max()
                                   : static_cast<T>(rounded);
    } else {
      value = static_cast<T>(element);
    }
  }
};

template <class U>
struct ValueElements<openvdb::math::Vec3<U>> {
  static constexpr unsigned count = 3;
  static double get(const openvdb::math::Vec3<U>& value, unsigned e) { return static_cast<double>(value[e]); }
  static void set(openvdb::math::Vec3<U>& value, unsigned e, double element) {
    ValueElements<U>::set(value[e], 0, element);
  }
};

template <class U>
struct ValueElements<openvdb::math::Quat<U>> {
  static constexpr unsigned count = 4;
  static double get(const openvdb::math::Quat<U>& value, unsigned e) {
    return static_cast<double>(value[static_cast<int>(e)]);
  }
  static void set(openvdb::math::Quat<U>& value, unsigned e, double element) {
    value[static_cast<int>(e)] = static_cast<U>(element);
  }
};

template <class U>
struct ValueElements<openvdb::math::Mat3<U>> {
  static constexpr unsigned count = 9;
  static double get(const openvdb::math::Mat3<U>& value, unsigned e) {
    return static_cast<double>(value.asPointer()[e]);
  }
  static void set(openvdb::math::Mat3<U>& value, unsigned e, double element) {
    value.asPointer()[e] = static_cast<U>(element);
  }
};

template <class U>
struct ValueElements<openvdb::math::Mat4<U>> {
  static constexpr unsigned count = 16;
  static double get(const openvdb::math::Mat4<U>& value, unsigned e) {
    return static_cast<double>(value.asPointer()[e]);
  }
  static void set(openvdb::math::Mat4<U>& value, unsigned e, double element) {
    value.asPointer()[e] = static_cast<U>(element);
  }
};

// The scalar type one element of T is shown as. OpenVDB has no unsigned integers (bool
// aside); int64 is shown as a double, exact up to 2^53.
template <class T>
constexpr io::ScalarType element_scalar_type() {
  if constexpr (ValueElements<T>::count > 1) {
    return element_scalar_type<typename T::value_type>();
  } else if constexpr (std::is_same_v<T, bool>) {
    return io::ScalarType::UInt8;
  } else if constexpr (std::is_same_v<T, std::int8_t>) {
    return io::ScalarType::Int8;
  } else if constexpr (std::is_same_v<T, std::int16_t>) {
    return io::ScalarType::Int16;
  } else if constexpr (std::is_same_v<T, std::int32_t>) {
    return io::ScalarType::Int32;
  } else if constexpr (std::is_same_v<T, float>) {
    return io::ScalarType::Float32;
  } else {
    return io::ScalarType::Float64;  // int64, double
  }
}

// Calls f(T{}) for the value type named `type` (Descriptor::type(i).first) and returns
// true, or returns false for a name that is not one of these.
template <class F>
bool visit_value_type(std::string_view type, F&& f) {
  using namespace openvdb;
  if (type == "bool") {
    f(bool{});
    return true;
  }
  if (type == "int8") {
    f(std::int8_t{});
    return true;
  }
  if (type == "int16") {
    f(std::int16_t{});
    return true;
  }
  if (type == "int32") {
    f(std::int32_t{});
    return true;
  }
  if (type == "int64") {
    f(std::int64_t{});
    return true;
  }
  if (type == "float") {
    f(float{});
    return true;
  }
  if (type == "double") {
    f(double{});
    return true;
  }
  if (type == "vec3i") {
    f(Vec3i{});
    return true;
  }
  if (type == "vec3s") {
    f(Vec3f{});
    return true;
  }
  if (type == "vec3d") {
    f(Vec3d{});
    return true;
  }
  if (type == "quats") {
    f(math::Quats{});
    return true;
  }
  if (type == "quatd") {
    f(math::Quatd{});
    return true;
  }
  if (type == "mat3s") {
    f(math::Mat3s{});
    return true;
  }
  if (type == "mat3d") {
    f(math::Mat3d{});
    return true;
  }
  if (type == "mat4s") {
    f(math::Mat4s{});
    return true;
  }
  if (type == "mat4d") {
    f(math::Mat4d{});
    return true;
  }
  return false;
}

}  // namespace probedeform::vdb
