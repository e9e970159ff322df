#include "io/double_columns_file.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "io/index_range.hpp"
#include "io/message.hpp"
#include "util/error.hpp"

namespace probedeform::io::detail {

void DoubleColumnsFile::set_columns(std::vector<std::string> names, std::string source, std::string holder) {
  names_ = std::move(names);
  columns_.assign(names_.size(), {});
  source_ = std::move(source);
  holder_ = std::move(holder);
}

std::vector<AttributeInfo> DoubleColumnsFile::attributes() const {
  std::vector<AttributeInfo> out;
  out.reserve(names_.size());
  for (const auto& name : names_) out.push_back({name, ScalarType::Float64, false});
  return out;
}

std::size_t DoubleColumnsFile::column_index(std::string_view name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it != names_.end()) return static_cast<std::size_t>(it - names_.begin());
  std::string list;
  for (const auto& known : names_) {
    if (!list.empty()) list += ' ';
    list += known;
  }
  throw InputError(source_ + ": no attribute " + quote(name) + " (" + holder_ + " has " + list + ")");
}

std::vector<double> DoubleColumnsFile::read_scalar(std::string_view name) const { return columns_[column_index(name)]; }

void DoubleColumnsFile::write_scalar(std::string_view name, std::span<const double> values) {
  auto& column = columns_[column_index(name)];
  if (values.size() != column.size()) {
    throw std::invalid_argument(source_ + ": write_scalar '" + std::string(name) +
                                "': " + std::to_string(values.size()) + " values for " + std::to_string(column.size()) +
                                " points");
  }
  column.assign(values.begin(), values.end());
}

void DoubleColumnsFile::read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const {
  const auto& column = columns_[column_index(name)];
  check_index_range(begin, out.size(), column.size(), source_ + ": points");
  std::copy_n(column.begin() + static_cast<std::ptrdiff_t>(begin), out.size(), out.begin());
}

void DoubleColumnsFile::write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values) {
  auto& column = columns_[column_index(name)];
  check_index_range(begin, values.size(), column.size(), source_ + ": points");
  std::copy(values.begin(), values.end(), column.begin() + static_cast<std::ptrdiff_t>(begin));
}

}  // namespace probedeform::io::detail
