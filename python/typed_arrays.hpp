#pragma once
// Attributes given beside an array's positions (probedeform.deform(..., attributes={...})):
// each an array, or (array, "TYPE"), typed as the command line types a file's attribute: the
// type given, else the rig's "attributes", else Houdini's default by name (math.md
// "Attributes carried by a point"). Vectors and normals follow the backend with the
// positions (deform_binding.cpp); points, quaternions, matrices and Gaussian splats go
// through the library's file deformer, what `probedeform deform` runs on a file.
#include <pybind11/numpy.h>

#include <span>
#include <string>
#include <vector>

#include "math/attribute_rules.hpp"
#include "probedeform/probedeform.hpp"

namespace probedeform::python {

struct ArrayAttribute {
  std::string name;
  AttributeType type = AttributeType::None;
  bool splat = false;  // scale, rot or f_rest of a splat (scale and rot both given, splats on)
  pybind11::array array;
};

// InputError "attributes: NAME: ..." for a value that is no array or (array, type), an
// unknown type, or a shape that does not fit the type (N points).
std::vector<ArrayAttribute> array_attributes(const pybind11::dict& attributes, const api::Rig& rig, std::size_t n,
                                             bool splats);

// True for what deform_file_attributes deforms: neither vector, normal nor none, or a splat's.
bool follows_in_file(const ArrayAttribute& a);

// The attributes (those follows_in_file) deformed at `frame` by the file deformer on
// `backend` ("simd" or "cpu"), from the rest positions (3N) and the mask (N, or empty), each
// returned in its own shape and dtype (native byte order). `notes` gets the deformer's.
pybind11::dict deform_file_attributes(const std::vector<ArrayAttribute>& attributes, const api::Rig& rig,
                                      std::span<const double> rest, std::span<const double> mask, double frame,
                                      const std::string& backend, std::vector<std::string>& notes);

}  // namespace probedeform::python
