// probedeform.Points, load and save: a point file of any format in memory, each attribute a
// NumPy array in its own type (PLY's eight; the text formats' float64).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "api/handles.hpp"
#include "bindings.hpp"
#include "io/ply.hpp"
#include "pipeline/point_attributes.hpp"
#include "pipeline/point_files.hpp"
#include "points_binding.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace probedeform::python {

namespace {

template <typename T>
py::array typed_array(const std::vector<double>& values, std::vector<py::ssize_t> shape) {
  py::array_t<T> out(shape);
  T* data = out.mutable_data();
  for (std::size_t i = 0; i < values.size(); ++i) data[i] = static_cast<T>(values[i]);
  return std::move(out);
}

// `values` (doubles, exact for every type a file holds) as an array of `type`.
py::array array_of(io::ScalarType type, const std::vector<double>& values, std::vector<py::ssize_t> shape) {
  switch (type) {
    case io::ScalarType::Int8:
      return typed_array<std::int8_t>(values, shape);
    case io::ScalarType::UInt8:
      return typed_array<std::uint8_t>(values, shape);
    case io::ScalarType::Int16:
      return typed_array<std::int16_t>(values, shape);
    case io::ScalarType::UInt16:
      return typed_array<std::uint16_t>(values, shape);
    case io::ScalarType::Int32:
      return typed_array<std::int32_t>(values, shape);
    case io::ScalarType::UInt32:
      return typed_array<std::uint32_t>(values, shape);
    case io::ScalarType::Float32:
      return typed_array<float>(values, shape);
    case io::ScalarType::Float64:
      return typed_array<double>(values, shape);
  }
  return typed_array<double>(values, shape);
}

const io::AttributeInfo* find_info(const std::vector<io::AttributeInfo>& infos, const std::string& name) {
  for (const io::AttributeInfo& info : infos) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

// The positions' type: x's, where y and z share it; float64 otherwise.
io::ScalarType position_type(const io::PointFile& file) {
  const std::vector<io::AttributeInfo> infos = file.attributes();
  const io::AttributeInfo* x = find_info(infos, "x");
  const io::AttributeInfo* y = find_info(infos, "y");
  const io::AttributeInfo* z = find_info(infos, "z");
  if (x && y && z && x->type == y->type && x->type == z->type) return x->type;
  return io::ScalarType::Float64;
}

// `values` as doubles, checked to hold `count` values of `width` (1 or 3) each.
std::vector<double> doubles_of(const py::array& values, std::size_t count, std::size_t width, const std::string& what) {
  const auto in = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values);
  if (!in) throw InputError(what + ": expected a numeric array");
  const bool shape_ok = width == 1 ? (in.ndim() == 1 && std::size_t(in.shape(0)) == count)
                                   : (in.ndim() == 2 && std::size_t(in.shape(0)) == count && in.shape(1) == 3);
  if (!shape_ok) {
    throw InputError(what + ": expected shape (" + std::to_string(count) + (width == 3 ? ", 3)" : ",)") + ", got " +
                     shape_of(in));
  }
  return std::vector<double>(in.data(), in.data() + in.size());
}

template <typename T>
io::Column typed_column(const py::array& values) {
  const auto typed = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(values);
  return io::Column(std::vector<T>(typed.data(), typed.data() + typed.size()));
}

}  // namespace

// A column of the array's own type; InputError naming it for a type no file holds.
io::Column column_of(const py::array& values, const std::string& what) {
  const char kind = values.dtype().kind();
  const std::size_t size = std::size_t(values.itemsize());
  if (kind == 'f' && size == 4) return typed_column<float>(values);
  if (kind == 'f' && size == 8) return typed_column<double>(values);
  if (kind == 'i' && size == 1) return typed_column<std::int8_t>(values);
  if (kind == 'u' && size == 1) return typed_column<std::uint8_t>(values);
  if (kind == 'i' && size == 2) return typed_column<std::int16_t>(values);
  if (kind == 'u' && size == 2) return typed_column<std::uint16_t>(values);
  if (kind == 'i' && size == 4) return typed_column<std::int32_t>(values);
  if (kind == 'u' && size == 4) return typed_column<std::uint32_t>(values);
  throw InputError(what + ": expected int8, uint8, int16, uint16, int32, uint32, float32 or float64, got " +
                   std::string(py::str(values.dtype())));
}

namespace {

// A binary PLY in memory from {"positions": (N, 3), name: (N,) ...} and triangles.
api::Points points_from_dict(const py::dict& values, const std::optional<py::array>& faces, const std::string& name) {
  if (!values.contains("positions")) throw InputError(name + ": expected a 'positions' array of shape (N, 3)");
  const py::array positions = py::array::ensure(values["positions"]);
  if (!positions || positions.ndim() != 2 || positions.shape(1) != 3) {
    throw InputError(name + ": positions: expected shape (N, 3)");
  }
  const std::size_t n = std::size_t(positions.shape(0));
  auto file = std::make_unique<io::PlyFile>();
  io::PlyElement& vertex = file->add_element("vertex", n);
  for (py::ssize_t axis = 0; axis < 3; ++axis) {
    const py::array column = positions[py::make_tuple(py::slice(py::none(), py::none(), py::none()), axis)];
    vertex.add_property(std::string(1, "xyz"[axis]), column_of(column, name + ": positions"));
  }
  for (const auto& [key, value] : values) {
    const std::string attribute = py::str(key);
    if (attribute == "positions") continue;
    const py::array column = py::array::ensure(value);
    if (!column || column.ndim() != 1 || std::size_t(column.shape(0)) != n) {
      throw InputError(name + ": " + attribute + ": expected shape (" + std::to_string(n) + ",)");
    }
    if (attribute == "x" || attribute == "y" || attribute == "z") {
      throw InputError(name + ": " + attribute + ": x, y and z are the positions' (give them as positions)");
    }
    vertex.add_property(attribute, column_of(column, name + ": " + attribute));
  }
  if (faces) {
    const auto triangles = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(*faces);
    if (!triangles || triangles.ndim() != 2 || triangles.shape(1) != 3) {
      throw InputError(name + ": faces: expected shape (F, 3)");
    }
    std::vector<std::int32_t> indices(std::size_t(triangles.size()));
    for (std::size_t i = 0; i < indices.size(); ++i) {
      const std::int64_t index = triangles.data()[i];
      if (index < 0 || std::size_t(index) >= n) {
        throw InputError(name + ": faces: vertex " + std::to_string(index) + " of " + std::to_string(n));
      }
      indices[i] = std::int32_t(index);
    }
    file->add_element("face", std::size_t(triangles.shape(0)))
        .add_list_property("vertex_indices", io::ScalarType::UInt8, 3, io::Column(std::move(indices)));
  }
  return api::Points(std::make_unique<api::Points::Impl>(api::Points::Impl{std::move(file), name}));
}

}  // namespace

std::string shape_of(const py::array& a) {
  std::string shape;
  for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
  return "(" + shape + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtype_name(io::ScalarType type) {
  switch (type) {
    case io::ScalarType::Int8:
      return "int8";
    case io::ScalarType::UInt8:
      return "uint8";
    case io::ScalarType::Int16:
      return "int16";
    case io::ScalarType::UInt16:
      return "uint16";
    case io::ScalarType::Int32:
      return "int32";
    case io::ScalarType::UInt32:
      return "uint32";
    case io::ScalarType::Float32:
      return "float32";
    case io::ScalarType::Float64:
      return "float64";
  }
  return "float64";
}

py::array positions_of(const api::Points& points) {
  const io::PointFile& file = *points.impl().file;
  const std::vector<double> xyz = naming_file(points.path(), [&] { return file.read_vec3(kPositionNames); });
  return array_of(position_type(file), xyz, {py::ssize_t(file.point_count()), 3});
}

api::Points clone_points(const api::Points& points) {
  return api::Points(
      std::make_unique<api::Points::Impl>(api::Points::Impl{points.impl().file->clone(), points.path()}));
}

void bind_points(py::module_& m) {
  py::class_<api::Points>(m, "Points",
                          "A point file in memory, as read by probedeform.load: every attribute the file has,\n"
                          "kept in its own type. points['positions'] is (N, 3); points[name] one attribute (N,).")
      .def("__len__", &api::Points::point_count, "The number of points.")
      .def_property_readonly("path", &api::Points::path, "The file it was read from, which messages name.")
      .def_property_readonly("format", &api::Points::format, "'ply', 'xyz', 'obj', 'off' or 'vdb'.")
      .def_property_readonly(
          "dtypes",
          [](const api::Points& points) {
            py::dict types;
            for (const io::AttributeInfo& info : points.impl().file->attributes()) {
              types[py::str(info.name)] = dtype_name(info.type) + (info.is_list ? " list" : "");
            }
            return types;
          },
          "Each attribute's name (x, y, z included) and NumPy type, in file order; a PLY list is 'TYPE list'.")
      .def_property(
          "positions", [](const api::Points& points) { return positions_of(points); },
          [](api::Points& points, const py::array& xyz) {
            io::PointFile& file = *points.impl().file;
            const std::vector<double> values = doubles_of(xyz, file.point_count(), 3, points.path() + ": positions");
            naming_file(points.path(), [&] { file.write_vec3(kPositionNames, values); });
          },
          "x y z of every point, (N, 3), in the type of x. Assigning writes them back rounded to the file's type.")
      .def(
          "__getitem__",
          [](const api::Points& points, const std::string& name) -> py::array {
            if (name == "positions") return positions_of(points);
            const io::PointFile& file = *points.impl().file;
            const std::vector<io::AttributeInfo> infos = file.attributes();
            const io::AttributeInfo* info = find_info(infos, name);
            const std::vector<double> values = points.attribute(name);  // InputError naming it where absent
            return array_of(info ? info->type : io::ScalarType::Float64, values, {py::ssize_t(values.size())});
          },
          py::arg("name"),
          "One attribute as an (N,) array in its own type ('positions': (N, 3)). InputError naming it where absent.")
      .def(
          "__setitem__",
          [](api::Points& points, const std::string& name, const py::array& values) {
            io::PointFile& file = *points.impl().file;
            if (name == "positions") {
              const std::vector<double> xyz = doubles_of(values, file.point_count(), 3, points.path() + ": positions");
              naming_file(points.path(), [&] { file.write_vec3(kPositionNames, xyz); });
              return;
            }
            if (!file.has_attribute(name)) {
              throw InputError(points.path() + ": no attribute '" + name + "' (assignment changes existing ones)");
            }
            const std::vector<double> scalars = doubles_of(values, file.point_count(), 1, points.path() + ": " + name);
            naming_file(points.path(), [&] { file.write_scalar(name, scalars); });
          },
          py::arg("name"), py::arg("values"),
          "Writes an existing attribute back, each value rounded (and, for integers, clamped) to its type.")
      .def("__contains__",
           [](const api::Points& points, const std::string& name) {
             return name == "positions" || points.impl().file->has_attribute(name);
           })
      .def(
          "to_dict",
          [](const api::Points& points) {
            py::dict out;
            out["positions"] = positions_of(points);
            for (const io::AttributeInfo& info : points.impl().file->attributes()) {
              if (info.is_list || info.name == "x" || info.name == "y" || info.name == "z") continue;
              const std::vector<double> values = points.attribute(info.name);
              out[py::str(info.name)] = array_of(info.type, values, {py::ssize_t(values.size())});
            }
            return out;
          },
          "{'positions': (N, 3), name: (N,) ...}: every attribute but PLY lists, each in its own type.")
      .def_property_readonly(
          "faces",
          [](const api::Points& points) {
            const io::Polygons polygons = points.impl().file->polygons();
            std::vector<std::uint32_t> corners;
            for (std::size_t f = 0; f < polygons.size(); ++f) {
              const std::uint32_t* corner = polygons.indices.data() + polygons.offsets[f];
              for (std::size_t k = 2; k < polygons.corners(f); ++k) {
                corners.insert(corners.end(), {corner[0], corner[k - 1], corner[k]});
              }
            }
            py::array_t<std::uint32_t> out({py::ssize_t(corners.size() / 3), py::ssize_t(3)});
            std::copy(corners.begin(), corners.end(), out.mutable_data());
            return out;
          },
          "The mesh's faces as triangles (F, 3) uint32, each polygon fanned from its first corner as the\n"
          "mesh deformer fans it; (0, 3) for a point cloud.")
      .def_static("from_dict", &points_from_dict, py::arg("values"), py::arg("faces") = py::none(),
                  py::arg("name") = "points",
                  "A point file in memory (binary PLY) from {'positions': (N, 3), name: (N,) ...}, each\n"
                  "attribute in its array's type (int8 .. uint32, float32, float64), and faces (F, 3) if\n"
                  "given: what to_dict gives back, for save to any format. Messages name it `name`.")
      .def("copy", &clone_points, "An independent copy.")
      .def("__repr__", [](const api::Points& points) {
        return "<probedeform.Points " + points.path() + ": " + std::to_string(points.point_count()) + " points, " +
               points.format() + ">";
      });

  m.def("load", &api::load_points, py::arg("path"),
        "Reads a point file by its extension (.ply .xyz .obj .off .vdb, any case) into a Points.\n"
        "Raises IoError for a missing file, InputError naming the file for a malformed one.");
  m.def(
      "save", [](const std::string& path, const api::Points& points) { api::save_points(points, path); },
      py::arg("path"), py::arg("points"),
      "Writes points in the format of path's extension, whole or not at all. The format read keeps\n"
      "every byte it can; to .ply, .xyz or .vdb it is a conversion (InputError where an attribute\n"
      "cannot be held). OBJ and OFF are written only from OBJ and OFF.");
}

}  // namespace probedeform::python
