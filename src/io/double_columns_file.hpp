#pragma once
// DoubleColumnsFile: the part of a PointFile that the text formats share (io/obj.hpp,
// io/off.hpp, io/xyz.hpp): the attributes as named columns of doubles, one value per
// point (structure of arrays, all Float64), and the PointFile calls on them. Each format
// reads its text into the columns and says which names it has; this does the rest.
//
// Errors, each starting with the source name:
//   InputError             "<source>: no attribute 'w' (<holder> has x y z)"
//   std::invalid_argument  "<source>: write_scalar 'x': 4 values for 5 points"
//   std::out_of_range      "<source>: points [4, 6) of 5" (io/index_range.hpp)
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/point_file.hpp"

namespace probedeform::io::detail {

class DoubleColumnsFile : public PointFile {
 public:
  // The values per column (every column has as many); 0 without columns.
  std::size_t point_count() const final { return columns_.empty() ? 0 : columns_.front().size(); }
  std::vector<AttributeInfo> attributes() const final;
  std::vector<double> read_scalar(std::string_view name) const final;
  void write_scalar(std::string_view name, std::span<const double> values) final;
  void read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const final;
  void write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values) final;

 protected:
  DoubleColumnsFile() = default;

  // One empty column per name, in that order, in place of any there were. `source` starts
  // every message; `holder` is how the "no attribute" message names the file: "this OFF
  // file" gives "(this OFF file has x y z)".
  void set_columns(std::vector<std::string> names, std::string source, std::string holder);

  // The columns in the order of the names; the readers fill them.
  const std::vector<std::vector<double>>& columns() const { return columns_; }
  std::vector<double>& column(std::size_t k) { return columns_[k]; }
  const std::string& source_name() const { return source_; }

 private:
  // Index of the column `name`, or InputError naming it and the names there are.
  std::size_t column_index(std::string_view name) const;

  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;
  std::string source_;
  std::string holder_;
};

}  // namespace probedeform::io::detail
