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

// attributes={name: (array, "vector" | "normal")}: each (N, 3).
std::vector<CarriedAttribute> carried_of(const py::dict& attributes, std::size_t n) {
  std::vector<CarriedAttribute> carried;
  for (const auto& [key, value] : attributes) {
    CarriedAttribute a;
    a.name = py::str(key);
    const std::string what = "attributes: " + a.name;
    if (!py::isinstance<py::tuple>(value) || py::len(value) != 2) {
      throw InputError(what + ": expected (array, 'vector' or 'normal')");
    }
    const py::tuple pair = value.cast<py::tuple>();
    const std::string type = py::str(pair[1]);
    if (type != "vector" && type != "normal") {
      throw InputError(what + ": expected type vector or normal, got '" + type +
                       "' (quaternions, matrices and splats follow on a loaded file)");
    }
    a.normal = type == "normal";
    const py::array array = py::array::ensure(pair[0]);
    if (!array || array.ndim() != 2 || std::size_t(array.shape(0)) != n || array.shape(1) != 3) {
      throw InputError(what + ": expected shape (" + std::to_string(n) + ", 3)" +
                       (array ? ", got " + shape_of(array) : std::string()));
    }
    a.is_float = array.dtype().is(py::dtype::of<float>());
    const DoubleArray values = DoubleArray::ensure(array);
    if (!values) throw InputError(what + ": expected a numeric array");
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
    const bool is_double = input.dtype().is(py::dtype::of<double>());
    if (!is_double && !input.dtype().is(py::dtype::of<float>())) {
      throw InputError("points: expected a float32 or float64 array, got " + std::string(py::str(input.dtype())));
    }
    if (input.ndim() != 2 || input.shape(1) != 3) {
      throw InputError("points: expected shape (N, 3), got " + shape_of(input));
    }
    const std::size_t n = std::size_t(input.shape(0));
    // Contiguous float64 is read where it lies; anything else once into doubles.
    DoubleArray rest_copy;
    const double* rest = nullptr;
    if (is_double && (input.flags() & py::array::c_style)) {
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
    if (out) check_out(*out, input, is_double, rest, n);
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

    std::vector<CarriedAttribute> carried = attributes ? carried_of(*attributes, n) : std::vector<CarriedAttribute>{};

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

  // `out` must be a writeable C-contiguous (N, 3) array of the input's type, apart from it.
  static void check_out(const py::array& out, const py::array& input, bool is_double, const double* rest,
                        std::size_t n) {
    const bool same_type = out.dtype().is(input.dtype());
    if (!same_type || out.ndim() != 2 || std::size_t(out.shape(0)) != n || out.shape(1) != 3 ||
        !(out.flags() & py::array::c_style) || !out.writeable()) {
      throw InputError("out: expected a writeable C-contiguous (" + std::to_string(n) + ", 3) " +
                       std::string(py::str(input.dtype())) + " array, got " + shape_of(out) + " " +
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
    "  attributes={name: (array, 'vector' | 'normal')}, each (N, 3): deformed beside the points\n"
    "  (J v, and J^-T n scaled to |n|), returned as a dict after the positions (and J).\n"
    "points: a Points (probedeform.load): returns a deformed copy, every attribute following the\n"
    "  deformation as `probedeform deform` does (vectors, attributes, splats, velocity_from_motion,\n"
    "  write_jacobian as its --vector, --attribute, --splats, --velocity-from-motion, --write-jacobian).\n"
    "The GIL is released while the backend runs; Ctrl-C stops it between batches of a million\n"
    "points. Raises InputError (a point deformed to a non-finite position, a bad array), \n"
    "UnsupportedError (an explicit vulkan without a device, harmonic weights).";

}  // namespace

void bind_deform(py::module_& m) {
  py::class_<api::Rig>(m, "Rig", py::dynamic_attr(),
                       "A rig file (docs/rig.md), read and checked: probes, their poses or keys, weights.")
      .def_static(
          "load",
          [](const std::string& path) {
            py::object rig = py::cast(api::load_rig(path));
            rig.attr("_text") = py::none();  // to_dict reads the file
            return rig;
          },
          py::arg("path"),
          "Reads and checks a rig file. Raises InputError naming the file and key for a malformed rig,\n"
          "IoError for a missing one.")
      .def_static(
          "from_dict",
          [](const py::dict& rig, const std::string& name) {
            const std::string text = py::str(py::module_::import("json").attr("dumps")(rig));
            py::object made =
                py::cast(api::Rig(std::make_shared<const api::Rig::Impl>(api::Rig::Impl{parse_rig(text, name), name})));
            made.attr("_text") = text;
            return made;
          },
          py::arg("rig"), py::arg("name") = "rig",
          "A rig from the dict its JSON file would hold (docs/rig.md), checked as a file is; messages\n"
          "name it `name` (\"rig: probes[0].radius: ...\").")
      .def(
          "to_dict",
          [](const py::object& self) {
            py::object text = py::none();
            if (py::hasattr(self, "_text")) text = self.attr("_text");
            if (text.is_none()) {
              const std::string& path = self.cast<const api::Rig&>().path();
              text = py::module_::import("pathlib").attr("Path")(path).attr("read_text")();
            }
            return py::module_::import("json").attr("loads")(text);
          },
          "The rig as written: the file's JSON (or the dict it was made from) as a dict, for a script to\n"
          "change and pass to Rig.from_dict.")
      .def("__len__", &api::Rig::probe_count, "The number of probes.")
      .def_property_readonly("probe_count", &api::Rig::probe_count, "The number of probes.")
      .def_property_readonly("fps", &api::Rig::fps, "Frames per second (velocities).")
      .def_property_readonly("path", &api::Rig::path, "The file it was read from.")
      .def_property_readonly(
          "probes",
          [](const api::Rig& rig) {
            std::vector<std::string> names;
            for (const ProbeSpec& probe : rig.impl().rig.probes) names.push_back(probe.name);
            return names;
          },
          "The probes' names, in file order.")
      .def_property_readonly(
          "frames",
          [](const api::Rig& rig) -> std::optional<std::pair<double, double>> {
            std::optional<std::pair<double, double>> range;
            for (const ProbeSpec& probe : rig.impl().rig.probes) {
              for (const Key& key : probe.keys) {
                if (!range) range.emplace(key.frame, key.frame);
                range->first = std::min(range->first, key.frame);
                range->second = std::max(range->second, key.frame);
              }
            }
            return range;
          },
          "(first, last) key frame of the rig, or None where no probe has keys (a still pose).")
      .def("__repr__", [](const api::Rig& rig) {
        return "<probedeform.Rig " + rig.path() + ": " + std::to_string(rig.probe_count()) + " probes>";
      });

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
