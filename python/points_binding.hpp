#pragma once
// What the deformer's bindings share with the point file's (points_binding.cpp).
#include <pybind11/numpy.h>

#include <string>

#include "io/column.hpp"
#include "io/scalar_type.hpp"
#include "probedeform/probedeform.hpp"

namespace probedeform::python {

// An array's shape as NumPy prints it: "(5, 2)", "(3,)".
std::string shape_of(const pybind11::array& a);
// NumPy's name of a file's type: "uint8", "float32", ...
std::string dtype_name(io::ScalarType type);
// x y z of every point, (N, 3), in the type of x.
pybind11::array positions_of(const api::Points& points);
// A file's column of the array's own type (any byte order, any strides); InputError naming
// `what` for a type no file holds.
io::Column column_of(const pybind11::array& values, const std::string& what);
// An independent copy of a loaded file.
api::Points clone_points(const api::Points& points);

}  // namespace probedeform::python
