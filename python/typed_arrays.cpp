// Typed and splat attributes of an array deformed as a file's (typed_arrays.hpp): an in-memory
// PLY of the rest positions and the attributes, each component a column NAME_0, NAME_1, ...
// (a splat's scale_0..2, rot_0..3, f_rest_0.. as the 3DGS layout names them), through
// api::Deformer, which plans and deforms it as the command line's deform does a file.
#include "typed_arrays.hpp"

#include <pybind11/pybind11.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <utility>

#include "api/handles.hpp"
#include "io/ply.hpp"
#include "points_binding.hpp"
#include "rig/attribute_type.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace probedeform::python {

namespace {

// The column the rig's mask is read from, in the in-memory file only.
constexpr const char* kMaskColumn = "probedeform.mask";

// The type of `name`: the rig's "attributes" where it names it, else the default by name.
AttributeType type_by_name(const Rig& rig, const std::string& name) {
  for (const RigAttribute& a : rig.attributes) {
    if (a.name == name) return a.type;
  }
  return default_attribute_type(name);
}

// Components a point: 1 for (N,), k for (N, k), rows * columns for (N, r, c).
std::size_t components_of(const py::array& a) { return a.ndim() == 1 ? 1 : std::size_t(a.size() / a.shape(0)); }

std::vector<std::string> column_names(const ArrayAttribute& a) {
  const std::size_t k = components_of(a.array);
  if (k == 1 && a.array.ndim() == 1) return {a.name};
  std::vector<std::string> names;
  for (std::size_t c = 0; c < k; ++c) names.push_back(a.name + "_" + std::to_string(c));
  return names;
}

}  // namespace

std::vector<ArrayAttribute> array_attributes(const py::dict& attributes, const api::Rig& rig, std::size_t n,
                                             bool splats) {
  std::vector<ArrayAttribute> out;
  for (const auto& [key, value] : attributes) {
    ArrayAttribute a;
    a.name = py::str(key);
    const std::string what = "attributes: " + a.name;
    py::object array = py::reinterpret_borrow<py::object>(value);
    std::optional<AttributeType> given;
    if (py::isinstance<py::tuple>(value)) {
      const py::tuple pair = value.cast<py::tuple>();
      if (pair.size() != 2 || !py::isinstance<py::str>(pair[1])) {
        throw InputError(what + ": expected an array or (array, 'TYPE')");
      }
      const std::string type = py::str(pair[1]);
      given = parse_attribute_type(type);
      if (!given) throw InputError(what + ": unknown type '" + type + "' (expected " + attribute_type_choices() + ")");
      array = pair[0];
    }
    a.type = given ? *given : type_by_name(rig.impl().rig, a.name);
    if (!py::isinstance<py::array>(array)) {
      if (!py::isinstance<py::list>(array) && !py::isinstance<py::tuple>(array)) {
        throw InputError(what + ": expected an array or (array, 'TYPE')");
      }
    }
    a.array = py::array::ensure(array);
    if (!a.array || a.array.ndim() < 1 || a.array.ndim() > 3 || std::size_t(a.array.shape(0)) != n) {
      const std::string got = a.array ? ", got " + shape_of(a.array) : std::string();
      const auto counts = attribute_component_counts(a.type);
      if (counts.size() == 1) {
        throw InputError(what + ": expected shape (" + std::to_string(n) + ", " + std::to_string(counts[0]) + ")" +
                         got);
      }
      throw InputError(what + ": expected " + std::to_string(n) + " rows, one a point" + got);
    }
    if (a.name == "x" || a.name == "y" || a.name == "z" || a.name == kMaskColumn) {
      throw InputError(what + ": the name is the positions' (give them as points)");
    }
    const std::size_t k = components_of(a.array);
    if (a.type != AttributeType::None && (a.array.ndim() == 1 || !accepts_component_count(a.type, k))) {
      std::string counts;
      for (std::size_t c : attribute_component_counts(a.type))
        counts += (counts.empty() ? "" : " or ") + std::to_string(c);
      throw InputError(what + ": a " + std::string(attribute_type_name(a.type)) + " takes " + counts +
                       " components a point, got shape " + shape_of(a.array));
    }
    out.push_back(std::move(a));
  }
  // A Gaussian splat's scale and rot (and f_rest), as the command line finds them in a file.
  const auto find = [&](const std::string& name) -> ArrayAttribute* {
    for (ArrayAttribute& a : out) {
      if (a.name == name && a.type == AttributeType::None) return &a;
    }
    return nullptr;
  };
  ArrayAttribute* scale = find("scale");
  ArrayAttribute* rot = find("rot");
  if (splats && scale && rot && components_of(scale->array) == 3 && components_of(rot->array) == 4) {
    scale->splat = rot->splat = true;
    if (ArrayAttribute* f_rest = find("f_rest")) f_rest->splat = true;
  }
  return out;
}

bool follows_in_file(const ArrayAttribute& a) {
  return a.splat ||
         (a.type != AttributeType::None && a.type != AttributeType::Vector && a.type != AttributeType::Normal);
}

py::dict deform_file_attributes(const std::vector<ArrayAttribute>& attributes, const api::Rig& rig,
                                std::span<const double> rest, std::span<const double> mask, double frame,
                                const std::string& backend, std::vector<std::string>& notes) {
  const std::size_t n = rest.size() / 3;
  auto file = std::make_unique<io::PlyFile>();
  io::PlyElement& vertex = file->add_element("vertex", n);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    std::vector<double> column(n);
    for (std::size_t i = 0; i < n; ++i) column[i] = rest[3 * i + axis];
    vertex.add_property(std::string(1, "xyz"[axis]), io::Column(std::move(column)));
  }
  if (!mask.empty()) vertex.add_property(kMaskColumn, io::Column(std::vector<double>(mask.begin(), mask.end())));
  api::DeformerOptions options;
  options.backend = backend;
  options.splats = true;
  for (const ArrayAttribute& a : attributes) {
    if (!follows_in_file(a)) continue;
    const py::array rows = a.array.attr("reshape")(py::ssize_t(n), -1);
    const std::vector<std::string> names = column_names(a);
    for (std::size_t c = 0; c < names.size(); ++c) {
      const py::array column = rows[py::make_tuple(py::slice(py::none(), py::none(), py::none()), c)];
      try {
        vertex.add_property(names[c], column_of(column, "attributes: " + a.name));
      } catch (const std::invalid_argument&) {
        throw InputError("attributes: " + a.name + ": its column " + names[c] + " is another attribute's name");
      }
    }
    if (!a.splat) options.attributes.push_back(a.name + "=" + std::string(attribute_type_name(a.type)));
  }
  // The rig with the mask given (or none) and the types resolved above.
  Rig changed = rig.impl().rig;
  changed.attributes.clear();
  changed.weights.mask = mask.empty() ? std::nullopt : std::optional<std::string>(kMaskColumn);
  const api::Rig with_mask(std::make_shared<const api::Rig::Impl>(api::Rig::Impl{std::move(changed), rig.path()}));
  api::Points points(std::make_unique<api::Points::Impl>(api::Points::Impl{std::move(file), "attributes"}));
  {
    py::gil_scoped_release released;
    api::Deformer deformer(with_mask, options);
    deformer.deform(points, frame);
    for (const std::string& note : deformer.notes()) {
      if (std::find(notes.begin(), notes.end(), note) == notes.end()) notes.push_back(note);
    }
  }
  py::dict out;
  const io::PointFile& deformed = *points.impl().file;
  for (const ArrayAttribute& a : attributes) {
    if (!follows_in_file(a)) continue;
    const std::vector<std::string> names = column_names(a);
    py::array_t<double> values({py::ssize_t(n), py::ssize_t(names.size())});
    for (std::size_t c = 0; c < names.size(); ++c) {
      const std::vector<double> column = deformed.read_scalar(names[c]);
      for (std::size_t i = 0; i < n; ++i) values.mutable_at(py::ssize_t(i), py::ssize_t(c)) = column[i];
    }
    const py::object native = a.array.dtype().attr("newbyteorder")("=");
    out[py::str(a.name)] = values.attr("reshape")(a.array.attr("shape")).attr("astype")(native);
  }
  return out;
}

}  // namespace probedeform::python
