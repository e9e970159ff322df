// probedeform._deform_seconds: the reference of bench/python_deform.py. The C++ deformation
// of an array, timed in C++: the rig at the frame, then the backend's deform_points batch by
// batch into a buffer of its own (allocated before the clock starts), as the command line
// runs it, with no Python in between.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <chrono>
#include <sstream>
#include <vector>

#include "api/handles.hpp"
#include "bindings.hpp"
#include "pipeline/backend.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace probedeform::python {

void bind_bench(py::module_& m) {
  m.def(
      "_deform_seconds",
      [](const api::Rig& rig, const py::array_t<double, py::array::c_style>& points, double frame,
         const std::string& backend_name) {
        if (points.ndim() != 2 || points.shape(1) != 3) throw InputError("points: expected shape (N, 3)");
        const std::size_t n = std::size_t(points.shape(0));
        const std::span<const double> rest(points.data(), 3 * n);
        py::gil_scoped_release released;
        std::ostringstream log;
        Backend backend = Backend::choose({backend_name, std::nullopt}, log);
        // Allocated and touched before the clock, as Python's out= is.
        std::vector<double> deformed(3 * n);
        const auto start = std::chrono::steady_clock::now();
        const DeformFrame deform_frame = make_deform_frame(rig.impl().rig, frame);
        for (std::size_t begin = 0; begin < n; begin += backend.batch_points()) {
          const std::size_t count = std::min(backend.batch_points(), n - begin);
          backend.deform_points(
              deform_frame,
              {rest.subspan(3 * begin, 3 * count), std::span(deformed).subspan(3 * begin, 3 * count), {}, {}, {}});
        }
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      },
      py::arg("rig"), py::arg("points"), py::arg("frame"), py::arg("backend"),
      "Seconds the C++ deformation of points takes on backend (into a buffer allocated before): the\n"
      "reference bench/python_deform.py compares deform with.");
}

}  // namespace probedeform::python
