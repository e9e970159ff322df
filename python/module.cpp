// The Python module probedeform (docs/python.md): the exceptions, then each part's bindings.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "probedeform/error.hpp"
#include "probedeform/probedeform.hpp"

namespace py = pybind11;

PYBIND11_MODULE(probedeform, m) {
  m.doc() =
      "probedeform: deform point clouds, meshes and point caches with probes (Kaji & Liu 2014).\n\n"
      "load/save read and write every point format (.ply .xyz .obj .off .vdb); Rig.load reads a rig;\n"
      "deform moves an (N, 3) NumPy array or a loaded file's points to the rig at a frame.\n"
      "Errors raise probedeform.Error or one of its subclasses, with the command line's one-line message.";
  m.attr("__version__") = probedeform::api::version();

  // Registered base first: pybind11 tries the translators last-registered first, so each
  // subclass is raised as itself and anything else derived from Error as Error.
  auto& error = py::register_exception<probedeform::Error>(m, "Error");
  error.attr("__doc__") = "Every error probedeform raises; str() is one line naming its subject first.";
  auto& input_error = py::register_exception<probedeform::InputError>(m, "InputError", error.ptr());
  input_error.attr("__doc__") = "A file, rig, array or option given is malformed or inconsistent.";
  auto& io_error = py::register_exception<probedeform::IoError>(m, "IoError", error.ptr());
  io_error.attr("__doc__") = "The operating system refused a read or write (missing file, unwritable folder).";
  auto& unsupported_error = py::register_exception<probedeform::UnsupportedError>(m, "UnsupportedError", error.ptr());
  unsupported_error.attr("__doc__") =
      "A valid request this build or machine does not do (no Vulkan device, harmonic weights).";
  auto& environment_error = py::register_exception<probedeform::EnvironmentError>(m, "EnvironmentError", error.ptr());
  environment_error.attr("__doc__") =
      "The environment refused a valid request (full disk, quota); it may succeed later.";

  probedeform::python::bind_points(m);
  probedeform::python::bind_rig(m);
  probedeform::python::bind_deform(m);
  probedeform::python::bind_mesh(m);
  probedeform::python::bind_compare(m);
  probedeform::python::bind_bench(m);
}
