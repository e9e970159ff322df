#include "io/column.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "io/index_range.hpp"

namespace probedeform::io {

template <class T>
T convert_from_double(double value) {
  if constexpr (std::is_same_v<T, double>) {
    return value;
  } else if constexpr (std::is_same_v<T, float>) {
    // Doubles past FLT_MAX round to FLT_MAX up to the midpoint 2^128 - 2^103 and to
    // infinity from there (FLT_MAX's last mantissa bit is odd, so the tie goes up). Done
    // by hand because converting an out-of-range double is undefined in C++.
    constexpr double max = std::numeric_limits<float>::max();
    constexpr double midpoint = 0x1.ffffffp+127;
    const double magnitude = std::fabs(value);
    if (magnitude > max && !std::isnan(value)) {
      const float rounded = magnitude >= midpoint ? std::numeric_limits<float>::infinity() : static_cast<float>(max);
      return std::signbit(value) ? -rounded : rounded;
    }
    return static_cast<float>(value);
  } else {
    if (std::isnan(value)) return T{0};
    const double rounded = std::round(value);
    // Both limits are exact in a double for every type up to 32 bits.
    constexpr double low = static_cast<double>(std::numeric_limits<T>::min());
    constexpr double high = static_cast<double>(std::numeric_limits<T>::max());
    if (rounded <= low) return std::numeric_limits<T>::min();
    if (rounded >= high) return std::numeric_limits<T>::max();
    return static_cast<T>(rounded);
  }
}

template std::int8_t convert_from_double<std::int8_t>(double);
template std::uint8_t convert_from_double<std::uint8_t>(double);
template std::int16_t convert_from_double<std::int16_t>(double);
template std::uint16_t convert_from_double<std::uint16_t>(double);
template std::int32_t convert_from_double<std::int32_t>(double);
template std::uint32_t convert_from_double<std::uint32_t>(double);
template float convert_from_double<float>(double);
template double convert_from_double<double>(double);

Column::Column(ScalarType type, std::size_t size) {
  visit_scalar_type(type, [&](auto tag) {
    using T = decltype(tag);
    storage_ = std::vector<T>(size);
  });
}

Column Column::from_doubles(ScalarType type, std::span<const double> values) {
  Column column(type, values.size());
  column.assign_doubles(values);
  return column;
}

std::size_t Column::size() const {
  return visit([](const auto& vector) { return vector.size(); });
}

std::span<const std::byte> Column::bytes() const {
  return visit([](const auto& vector) { return std::as_bytes(std::span(vector)); });
}

double Column::value(std::size_t index) const {
  return visit([&](const auto& vector) { return static_cast<double>(vector.at(index)); });
}

std::vector<double> Column::to_doubles() const {
  return visit([](const auto& vector) {
    std::vector<double> out(vector.size());
    for (std::size_t i = 0; i < vector.size(); ++i) out[i] = static_cast<double>(vector[i]);
    return out;
  });
}

void Column::assign_doubles(std::span<const double> values) {
  visit([&](auto& vector) {
    using T = typename std::remove_reference_t<decltype(vector)>::value_type;
    if (values.size() != vector.size()) {
      throw std::invalid_argument("Column::assign_doubles: " + std::to_string(values.size()) +
                                  " values for a column of " + std::to_string(vector.size()));
    }
    for (std::size_t i = 0; i < vector.size(); ++i) vector[i] = convert_from_double<T>(values[i]);
  });
}

void Column::to_doubles(std::size_t begin, std::span<double> out) const {
  visit([&](const auto& vector) {
    check_index_range(begin, out.size(), vector.size(), "Column: values");
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<double>(vector[begin + i]);
  });
}

void Column::assign_doubles(std::size_t begin, std::span<const double> values) {
  visit([&](auto& vector) {
    using T = typename std::remove_reference_t<decltype(vector)>::value_type;
    check_index_range(begin, values.size(), vector.size(), "Column: values");
    for (std::size_t i = 0; i < values.size(); ++i) vector[begin + i] = convert_from_double<T>(values[i]);
  });
}

}  // namespace probedeform::io
