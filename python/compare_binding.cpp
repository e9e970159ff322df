// probedeform.compare: `probedeform compare A B --json`, its summary as a dict.
#include <pybind11/pybind11.h>

#include <sstream>
#include <string>

#include "bindings.hpp"
#include "cli/compare_command.hpp"

namespace py = pybind11;

namespace probedeform::python {

void bind_compare(py::module_& m) {
  m.def(
      "compare",
      [](const std::string& a, const std::string& b, double tolerance) {
        std::ostringstream out;
        int status = 0;
        {
          py::gil_scoped_release released;
          status = run_compare(a, b, tolerance, true, out);
        }
        py::dict summary = py::module_::import("json").attr("loads")(out.str());
        summary["match"] = status == 0;
        return summary;
      },
      py::arg("a"), py::arg("b"), py::arg("tolerance") = kDefaultTolerance,
      "Compares two point files as `probedeform compare A B --json` does (points matched by id where\n"
      "both have one, else by order): its JSON summary as a dict, with 'match' True where they agree\n"
      "within tolerance (relative to A's bounding-box diagonal). Raises as load does.");
}

}  // namespace probedeform::python
