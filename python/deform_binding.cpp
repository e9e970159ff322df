// probedeform.Rig, Deformer, deform and devices: the deformer on a NumPy array (through the
// backends themselves, batch by batch as the command line, so that the positions are the
// same bits) or on a loaded file (through the library's Deformer, every attribute with it).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "api/handles.hpp"
#include "bindings.hpp"
#include "deform/non_finite_point.hpp"
#include "deform/point_isolation.hpp"
#include "gpu/device_list.hpp"
#include "pipeline/backend.hpp"
#include "points_binding.hpp"
#include "rig/rig.hpp"
#include "typed_arrays.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace probedeform::python {

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The rig at `frame`; errors about probes named with the rig's file, as the command line does.
DeformFrame frame_of(const api::Rig& rig, double frame) {
  try {
    return make_deform_frame(rig.impl().rig, frame);
  } catch (const InputError& error) {
    throw InputError(rig.path() + ": " + error.what());
  }
}

// A vector or normal given beside an array's positions, deformed in a copy of doubles.
struct CarriedAttribute {
  std::string name;
  bool normal = false;
  bool is_float = false;  // returned as float32 (else float64)
  std::vector<double> values;
};

// The vectors and normals of `attributes` (N, 3 each), which follow the backend with the positions.
std::vector<CarriedAttribute> carried_of(const std::vector<ArrayAttribute>& attributes, std::size_t n) {
  std::vector<CarriedAttribute> carried;
  for (const ArrayAttribute& given : attributes) {
    if (given.type != AttributeType::Vector && given.type != AttributeType::Normal) continue;
    CarriedAttribute a;
    a.name = given.name;
    a.normal = given.type == AttributeType::Normal;
    if (given.array.ndim() != 2 || given.array.shape(1) != 3) {
      throw InputError("attributes: " + a.name + ": expected shape (" + std::to_string(n) + ", 3), got " +
                       shape_of(given.array));
    }
    a.is_float = given.array.dtype().kind() == 'f' && given.array.itemsize() == 4;
    const DoubleArray values = DoubleArray::ensure(given.array);
    if (!values) throw InputError("attributes: " + a.name + ": expected a numeric array");
    a.values.assign(values.data(), values.data() + 3 * n);
    carried.push_back(std::move(a));
  }
  return carried;
}

py::array array_of_values(const std::vector<double>& values, bool as_float) {
  const py::ssize_t n = py::ssize_t(values.size() / 3);
  if (!as_float) {
    py::array_t<double> out({n, py::ssize_t(3)});
    std::copy(values.begin(), values.end(), out.mutable_data());
    return std::move(out);
  }
  py::array_t<float> out({n, py::ssize_t(3)});
  float* data = out.mutable_data();
  for (std::size_t i = 0; i < values.size(); ++i) data[i] = static_cast<float>(values[i]);
  return std::move(out);
}

struct DeformOptions {
  std::string backend = "auto";
  std::optional<std::string> device;
  std::vector<std::string> vectors, attributes;
  bool splats = true;
  bool velocity_from_motion = false;
  std::optional<std::string> write_jacobian;
};

// One rig on one backend: the Python Deformer, and what probedeform.deform makes per call.
class Deformer {
 public:
  Deformer(api::Rig rig, DeformOptions options) : rig_(std::move(rig)), options_(std::move(options)) {
    Backend::check_name(options_.backend);
    std::optional<std::string> name;
    if (options_.backend != "auto") name = options_.backend;
    backend_.emplace(Backend::choose({name, options_.device}, *log_));
    take_log();
  }

  std::string backend() const { return backend_->description(); }
  std::vector<std::string> notes() const { return notes_; }

  // (N, 3) float32 or float64 in, the same type out; J (N, 3, 3) float64 beside it, and the
  // attributes given deformed.
  py::object deform_array(const py::array& input, double frame, bool jacobian, const std::optional<py::array>& mask,
                          const std::optional<py::array>& out, const std::optional<py::dict>& attributes) {
    // Any byte order: a non-native one ('>f8' on x86) is converted, as a strided array is.
    const bool is_double = input.dtype().kind() == 'f' && input.itemsize() == 8;
    if (!is_double && !(input.dtype().kind() == 'f' && input.itemsize() == 4)) {
      throw InputError("points: expected a float32 or float64 array, got " + std::string(py::str(input.dtype())));
    }
    if (input.ndim() != 2 || input.shape(1) != 3) {
      throw InputError("points: expected shape (N, 3), got " + shape_of(input));
    }
    const std::size_t n = std::size_t(input.shape(0));
    // Contiguous float64 is read where it lies; anything else once into doubles.
    DoubleArray rest_copy;
    const double* rest = nullptr;
    if (is_double && (input.flags() & py::array::c_style) && input.dtype().attr("isnative").cast<bool>()) {
      rest = static_cast<const double*>(input.data());
    } else {
      rest_copy = DoubleArray::ensure(input);
      rest = rest_copy.data();
    }
    DoubleArray mask_values;
    if (mask) {
      mask_values = DoubleArray::ensure(*mask);
      if (!mask_values || mask_values.ndim() != 1 || std::size_t(mask_values.shape(0)) != n) {
        throw InputError("mask: expected shape (" + std::to_string(n) + ",), got " + shape_of(*mask));
      }
    }
    if (out) check_out(*out, is_double, rest, n);
    py::array_t<double> out_double;
    std::vector<double> scratch;
    double* deformed = nullptr;
    if (is_double) {
      out_double = out ? py::array_t<double>(py::reinterpret_borrow<py::array_t<double>>(*out))
                       : py::array_t<double>({py::ssize_t(n), py::ssize_t(3)});
      deformed = out_double.mutable_data();
    } else {
      scratch.resize(3 * n);
      deformed = scratch.data();
    }
    py::array_t<double> maps;
    if (jacobian) maps = py::array_t<double>({py::ssize_t(n), py::ssize_t(3), py::ssize_t(3)});
    double* maps_data = jacobian ? maps.mutable_data() : nullptr;

    const std::vector<ArrayAttribute> given =
        attributes ? array_attributes(*attributes, rig_, n, options_.splats) : std::vector<ArrayAttribute>{};
    std::vector<CarriedAttribute> carried = carried_of(given, n);

    const DeformFrame deform_frame = frame_of(rig_, frame);
    run(deform_frame, std::span(rest, 3 * n), std::span(deformed, 3 * n),
        mask ? std::span(mask_values.data(), n) : std::span<const double>(),
        jacobian ? std::span(maps_data, 9 * n) : std::span<double>(), carried);

    py::array result;
    if (is_double) {
      result = out_double;
    } else {
      py::array_t<float> out_float =
          out ? py::reinterpret_borrow<py::array_t<float>>(*out) : py::array_t<float>({py::ssize_t(n), py::ssize_t(3)});
      float* data = out_float.mutable_data();
      for (std::size_t i = 0; i < 3 * n; ++i) data[i] = static_cast<float>(scratch[i]);
      result = out_float;
    }
    py::dict moved;
    for (const CarriedAttribute& a : carried) moved[py::str(a.name)] = array_of_values(a.values, a.is_float);
    // Points, quaternions, matrices and splats as the file deformer moves them, with the J the
    // command line takes on this backend (simd's float kernel, else the reference); `none`
    // returned as given (a copy, in native byte order).
    if (std::any_of(given.begin(), given.end(), follows_in_file)) {
      const std::string file_backend = backend_->simd() ? "simd" : "cpu";
      const py::dict typed = deform_file_attributes(given, rig_, std::span(rest, 3 * n),
                                                    mask ? std::span(mask_values.data(), n) : std::span<const double>(),
                                                    frame, file_backend, notes_);
      for (const auto& [name, value] : typed) moved[name] = value;
    }
    for (const ArrayAttribute& a : given) {
      if (!moved.contains(py::str(a.name)))
        moved[py::str(a.name)] = a.array.attr("astype")(a.array.dtype().attr("newbyteorder")("="));
    }
    py::dict ordered;  // in the order given
    for (const ArrayAttribute& a : given) ordered[py::str(a.name)] = moved[py::str(a.name)];
    moved = ordered;
    if (jacobian && attributes) return py::make_tuple(result, maps, moved);
    if (jacobian) return py::make_tuple(result, maps);
    if (attributes) return py::make_tuple(result, moved);
    return result;
  }

  // A copy of `points` deformed with every attribute, as `probedeform deform` writes it.
  api::Points deform_points(const api::Points& points, double frame) {
    api::Points copy = clone_points(points);
    {
      py::gil_scoped_release released;
      if (!library_) library_.emplace(rig_, library_options());
      library_->deform(copy, frame);
    }
    for (const std::string& note : library_->notes()) {
      if (std::find(notes_.begin(), notes_.end(), note) == notes_.end()) notes_.push_back(note);
    }
    return copy;
  }

 private:
  api::DeformerOptions library_options() const {
    api::DeformerOptions o;
    o.backend = options_.backend;
    o.device = options_.device;
    o.vectors = options_.vectors;
    o.attributes = options_.attributes;
    o.splats = options_.splats;
    o.velocity_from_motion = options_.velocity_from_motion;
    o.write_jacobian = options_.write_jacobian;
    return o;
  }

  // The batches of the command line (Backend::batch_points), without the GIL; Ctrl-C is
  // looked for between them.
  void run(const DeformFrame& frame, std::span<const double> rest, std::span<double> deformed,
           std::span<const double> mask, std::span<double> maps, std::vector<CarriedAttribute>& carried) {
    Backend& backend = *backend_;
    const std::size_t n = rest.size() / 3;
    const std::size_t batch = backend.batch_points();
    // The Vulkan backend gives positions only: J from the double-precision reference.
    const bool maps_apart = !maps.empty() && backend.is_vulkan();
    std::vector<double> reference;
    const std::size_t normals =
        std::size_t(std::count_if(carried.begin(), carried.end(), [](const auto& a) { return a.normal; }));
    {
      py::gil_scoped_release released;
      backend.prepare(frame, !mask.empty(), carried.size() - normals, normals);
    }
    for (std::size_t begin = 0; begin < n; begin += batch) {
      const std::size_t count = std::min(batch, n - begin);
      PointBuffers buffers{rest.subspan(3 * begin, 3 * count),
                           deformed.subspan(3 * begin, 3 * count),
                           mask.empty() ? mask : mask.subspan(begin, count),
                           {},
                           {}};
      if (!maps.empty() && !maps_apart) buffers.linear_maps = maps.subspan(9 * begin, 9 * count);
      for (CarriedAttribute& a : carried) {
        (a.normal ? buffers.normals : buffers.vectors).push_back(std::span(a.values).subspan(3 * begin, 3 * count));
      }
      try {
        py::gil_scoped_release released;
        backend.deform_points(frame, buffers);
        if (maps_apart) {
          reference.resize(3 * count);
          PointBuffers j{buffers.rest, reference, buffers.mask, {}, {}, maps.subspan(9 * begin, 9 * count)};
          (void)deform_isolated(frame, j);
        }
      } catch (const NonFinitePointError& error) {
        take_log();
        throw InputError(std::string("points: ") + error.offset_by(begin).what());
      }
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    }
    take_log();
    const std::string warning = isolated_points_warning("points", backend.take_isolated_points());
    if (!warning.empty()) {
      if (PyErr_WarnEx(PyExc_RuntimeWarning, warning.c_str(), 1) != 0) throw py::error_already_set();
    }
  }

  // `out` must be a writeable C-contiguous (N, 3) native array of the input's type, apart from it.
  static void check_out(const py::array& out, bool is_double, const double* rest, std::size_t n) {
    const py::dtype type = is_double ? py::dtype::of<double>() : py::dtype::of<float>();
    const bool same_type = out.dtype().is(type);
    if (!same_type || out.ndim() != 2 || std::size_t(out.shape(0)) != n || out.shape(1) != 3 ||
        !(out.flags() & py::array::c_style) || !out.writeable()) {
      throw InputError("out: expected a writeable C-contiguous (" + std::to_string(n) + ", 3) " +
                       std::string(is_double ? "float64" : "float32") + " array, got " + shape_of(out) + " " +
                       std::string(py::str(out.dtype())));
    }
    const char* begin = static_cast<const char*>(out.data());
    const char* end = begin + out.nbytes();
    const char* rest_begin = reinterpret_cast<const char*>(rest);
    if (is_double && rest_begin < end && begin < rest_begin + 3 * n * sizeof(double)) {
      throw InputError("out: shares memory with points; the deformer reads every point while it writes");
    }
  }

  void take_log() {
    std::istringstream lines(log_->str());
    for (std::string line; std::getline(lines, line);) {
      if (!line.empty()) notes_.push_back(line);
    }
    log_->str("");
    if (!backend_->choice_note().empty() &&
        std::find(notes_.begin(), notes_.end(), backend_->choice_note()) == notes_.end()) {
      notes_.insert(notes_.begin(), backend_->choice_note());
    }
  }

  api::Rig rig_;
  DeformOptions options_;
  // The backends' notes; on the heap, as the simd backend keeps a pointer to it.
  std::unique_ptr<std::ostringstream> log_ = std::make_unique<std::ostringstream>();
  std::optional<Backend> backend_;
  std::optional<api::Deformer> library_;  // for loaded files, made on the first
  std::vector<std::string> notes_;
};

py::object deform_any(Deformer& deformer, const py::object& points, double frame, bool jacobian,
                      const std::optional<py::array>& mask, const std::optional<py::array>& out,
                      const std::optional<py::dict>& attributes) {
  if (py::isinstance<api::Points>(points)) {
    if (jacobian || mask || out || attributes) {
      throw InputError(
          "deform: jacobian, mask, out and an attributes dict are for arrays; a file's J is "
          "write_jacobian='NAME', its rules attributes=['NAME=TYPE']");
    }
    return py::cast(deformer.deform_points(points.cast<const api::Points&>(), frame));
  }
  return deformer.deform_array(py::array::ensure(points), frame, jacobian, mask, out, attributes);
}

DeformOptions options_of(std::string backend, std::optional<std::string> device, std::vector<std::string> vectors,
                         std::vector<std::string> attributes, bool splats, bool velocity_from_motion,
                         std::optional<std::string> write_jacobian) {
  return {std::move(backend),   std::move(device),        std::move(vectors), std::move(attributes), splats,
          velocity_from_motion, std::move(write_jacobian)};
}

constexpr const char* kDeformDoc =
    "Deforms `points` to the rig at `frame` (fractional allowed).\n\n"
    "points: an (N, 3) float32 or float64 array (any memory order; contiguous float64 is read\n"
    "  in place, not copied): returns a new (N, 3) array of the same type; with jacobian=True\n"
    "  the tuple (deformed, J), J (N, 3, 3) float64, the blended linear map at each point.\n"
    "  mask: (N,) weights in [0, 1] of each point's deformation. out: a writeable C-contiguous\n"
    "  (N, 3) array of the input's type, apart from it, written and returned (no allocation).\n"
    "  attributes={name: array or (array, 'TYPE')}: deformed beside the points as the command\n"
    "  line deforms a file's attributes, returned as a dict (in the order given, each in its own\n"
    "  shape and dtype) after the positions (and J). TYPE: point, vector, normal, quaternion\n"
    "  (x y z w), quaternion-wxyz, matrix ((N, 3, 3), (N, 4, 4) or flat) or none; a bare array\n"
    "  takes the rig's \"attributes\" type, else Houdini's by name (v up accel force: vector, N:\n"
    "  normal, orient: quaternion, transform: matrix, anything else none: returned unchanged).\n"
    "  scale (N, 3) and rot (N, 4), with f_rest (N, 3K), are a Gaussian splat's shape and colour\n"
    "  (3DGS), deformed as `probedeform deform` does splats.ply unless splats=False.\n"
    "points: a Points (probedeform.load): returns a deformed copy, every attribute following the\n"
    "  deformation as `probedeform deform` does (vectors, attributes, splats, velocity_from_motion,\n"
    "  write_jacobian as its --vector, --attribute, --splats, --velocity-from-motion, --write-jacobian).\n"
    "The GIL is released while the backend runs; Ctrl-C stops it between batches of a million\n"
    "points. Arrays in any byte order or memory order are converted (a native C-contiguous float64\n"
    "array is read in place). Raises InputError (a point deformed to a non-finite position, a bad\n"
    "array, an attribute whose shape does not fit its type), \n"
    "UnsupportedError (an explicit vulkan without a device, harmonic weights).";

}  // namespace

void bind_deform(py::module_& m) {
  py::class_<Deformer>(m, "Deformer",
                       "One rig on one backend, for any number of arrays, files and frames (the backend is chosen\n"
                       "once: cheaper than probedeform.deform per call on a GPU).")
      .def(py::init([](const api::Rig& rig, std::string backend, std::optional<std::string> device,
                       std::vector<std::string> vectors, std::vector<std::string> attributes, bool splats,
                       bool velocity_from_motion, std::optional<std::string> write_jacobian) {
             return std::make_unique<Deformer>(
                 rig, options_of(std::move(backend), std::move(device), std::move(vectors), std::move(attributes),
                                 splats, velocity_from_motion, std::move(write_jacobian)));
           }),
           py::arg("rig"), py::arg("backend") = "auto", py::arg("device") = py::none(),
           py::arg("vectors") = std::vector<std::string>{}, py::arg("attributes") = std::vector<std::string>{},
           py::arg("splats") = true, py::arg("velocity_from_motion") = false, py::arg("write_jacobian") = py::none(),
           "backend: 'auto' (a Vulkan GPU where there is one, else simd), 'vulkan', 'simd' or 'cpu' (the\n"
           "double-precision reference); device: a Vulkan device's index or part of its name.\n"
           "InputError for an unknown backend, UnsupportedError for vulkan without a device.")
      .def("deform", &deform_any, py::arg("points"), py::arg("frame") = 1.0, py::arg("jacobian") = false,
           py::arg("mask") = py::none(), py::arg("out") = py::none(), py::arg("attributes") = py::none(), kDeformDoc)
      .def_property_readonly("backend", &Deformer::backend,
                             "What runs: 'vulkan (NAME)', 'simd (avx2, 8 threads)' or 'cpu'.")
      .def_property_readonly("notes", &Deformer::notes,
                             "The lines the command line prints beside its result: which backend auto chose, ...");

  m.def(
      "deform",
      [](const api::Rig& rig, const py::object& points, double frame, std::string backend,
         std::optional<std::string> device, bool jacobian, std::optional<py::array> mask,
         std::vector<std::string> vectors, const py::object& attributes, bool splats, bool velocity_from_motion,
         std::optional<std::string> write_jacobian, std::optional<py::array> out) {
        // A dict: an array's vectors and normals; a list: a file's rules, as --attribute.
        std::optional<py::dict> arrays;
        std::vector<std::string> rules;
        if (py::isinstance<py::dict>(attributes)) {
          arrays = attributes.cast<py::dict>();
        } else if (!attributes.is_none()) {
          rules = attributes.cast<std::vector<std::string>>();
        }
        Deformer deformer(rig, options_of(std::move(backend), std::move(device), std::move(vectors), std::move(rules),
                                          splats, velocity_from_motion, std::move(write_jacobian)));
        return deform_any(deformer, points, frame, jacobian, mask, out, arrays);
      },
      py::arg("rig"), py::arg("points"), py::arg("frame") = 1.0, py::arg("backend") = "auto",
      py::arg("device") = py::none(), py::arg("jacobian") = false, py::arg("mask") = py::none(),
      py::arg("vectors") = std::vector<std::string>{}, py::arg("attributes") = py::none(), py::arg("splats") = true,
      py::arg("velocity_from_motion") = false, py::arg("write_jacobian") = py::none(), py::arg("out") = py::none(),
      kDeformDoc);

  m.def(
      "devices",
      [] {
        py::list out;
        for (const gpu::DeviceReport& d : gpu::list_devices().devices) {
          py::dict row;
          row["index"] = d.index;
          row["name"] = d.name;
          row["type"] = d.type;
          row["api_version"] = d.api_version;
          row["driver"] = d.driver;
          row["usable"] = d.usable;
          row["reason"] = d.reason;
          out.append(row);
        }
        return out;
      },
      "The Vulkan devices, in the order the deformer prefers them: a list of dicts (index, name, type,\n"
      "api_version, driver, usable, reason). Empty without a Vulkan loader or device; never raises.");
}

}  // namespace probedeform::python
