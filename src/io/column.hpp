#pragma once
// Column: the N values of one attribute, stored contiguously in one of the eight scalar
// types (structure of arrays). A PLY element is a set of columns, so the deformer reads
// "x" as one std::span<const float> and never pays a per-value type dispatch.
//
// Conversions to and from double (read_scalar / write_scalar) follow one rule:
//   - reading: exact (every stored type fits a double);
//   - writing into a float column: IEEE round to nearest (beyond float's range: +-inf);
//   - writing into an integer column: round half away from zero (std::round), clamp to the
//     type's range; NaN becomes 0.
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "io/scalar_type.hpp"

namespace probedeform::io {

// The C++ type stored for each ScalarType.
template <ScalarType type>
struct ScalarOf;
template <>
struct ScalarOf<ScalarType::Int8> {
  using type = std::int8_t;
};
template <>
struct ScalarOf<ScalarType::UInt8> {
  using type = std::uint8_t;
};
template <>
struct ScalarOf<ScalarType::Int16> {
  using type = std::int16_t;
};
template <>
struct ScalarOf<ScalarType::UInt16> {
  using type = std::uint16_t;
};
template <>
struct ScalarOf<ScalarType::Int32> {
  using type = std::int32_t;
};
template <>
struct ScalarOf<ScalarType::UInt32> {
  using type = std::uint32_t;
};
template <>
struct ScalarOf<ScalarType::Float32> {
  using type = float;
};
template <>
struct ScalarOf<ScalarType::Float64> {
  using type = double;
};

// The ScalarType of a C++ type (only the eight above).
template <class T>
constexpr ScalarType scalar_type_of() {
  if constexpr (std::is_same_v<T, std::int8_t>)
    return ScalarType::Int8;
  else if constexpr (std::is_same_v<T, std::uint8_t>)
    return ScalarType::UInt8;
  else if constexpr (std::is_same_v<T, std::int16_t>)
    return ScalarType::Int16;
  else if constexpr (std::is_same_v<T, std::uint16_t>)
    return ScalarType::UInt16;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return ScalarType::Int32;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return ScalarType::UInt32;
  else if constexpr (std::is_same_v<T, float>)
    return ScalarType::Float32;
  else {
    static_assert(std::is_same_v<T, double>, "not one of the eight PLY scalar types");
    return ScalarType::Float64;
  }
}

// Calls f(T{}) with the C++ type of `type`: one switch at the entry point, then typed code.
template <class F>
decltype(auto) visit_scalar_type(ScalarType type, F&& f) {
  switch (type) {
    case ScalarType::Int8:
      return std::forward<F>(f)(std::int8_t{});
    case ScalarType::UInt8:
      return std::forward<F>(f)(std::uint8_t{});
    case ScalarType::Int16:
      return std::forward<F>(f)(std::int16_t{});
    case ScalarType::UInt16:
      return std::forward<F>(f)(std::uint16_t{});
    case ScalarType::Int32:
      return std::forward<F>(f)(std::int32_t{});
    case ScalarType::UInt32:
      return std::forward<F>(f)(std::uint32_t{});
    case ScalarType::Float32:
      return std::forward<F>(f)(float{});
    case ScalarType::Float64:
      break;
  }
  return std::forward<F>(f)(double{});
}

// One double converted into T by the rule in the header comment.
template <class T>
T convert_from_double(double value);

class Column {
 public:
  // Alternatives in ScalarType order, so storage_.index() is the ScalarType.
  using Storage = std::variant<std::vector<std::int8_t>, std::vector<std::uint8_t>, std::vector<std::int16_t>,
                               std::vector<std::uint16_t>, std::vector<std::int32_t>, std::vector<std::uint32_t>,
                               std::vector<float>, std::vector<double>>;

  // An empty Float32 column.
  Column() : storage_(std::vector<float>{}) {}
  // `size` zeros of `type`.
  Column(ScalarType type, std::size_t size);
  // Takes the values as they are; T is one of the eight scalar types.
  template <class T>
  explicit Column(std::vector<T> values) : storage_(std::move(values)) {}
  // `values` converted into `type` (rounding and clamping as above).
  static Column from_doubles(ScalarType type, std::span<const double> values);

  ScalarType type() const { return static_cast<ScalarType>(storage_.index()); }
  std::size_t size() const;
  bool empty() const { return size() == 0; }

  // The typed values. T must be the column's type (std::bad_variant_access otherwise).
  template <class T>
  std::span<const T> values() const {
    return std::get<std::vector<T>>(storage_);
  }
  template <class T>
  std::span<T> values() {
    return std::get<std::vector<T>>(storage_);
  }
  // The values' bytes in native byte order (size() * scalar_size(type())).
  std::span<const std::byte> bytes() const;

  // One value as a double; a switch per call, so loops should use values<T>() or
  // to_doubles().
  double value(std::size_t index) const;
  std::vector<double> to_doubles() const;
  // Overwrites every value; values.size() must equal size() (std::invalid_argument).
  void assign_doubles(std::span<const double> values);
  // Values [begin, begin + out.size()) as doubles, and overwritten from doubles (the range
  // must lie in the column: std::out_of_range otherwise).
  void to_doubles(std::size_t begin, std::span<double> out) const;
  void assign_doubles(std::size_t begin, std::span<const double> values);

  // Calls f(std::vector<T>&) for the column's type.
  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit(std::forward<F>(f), storage_);
  }
  template <class F>
  decltype(auto) visit(F&& f) {
    return std::visit(std::forward<F>(f), storage_);
  }

 private:
  Storage storage_;
};

}  // namespace probedeform::io
