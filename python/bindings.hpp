#pragma once
// The parts of the Python module probedeform (module.cpp), one concept a file: point files
// (points_binding.cpp), rigs and their probes (rig_binding.cpp), the deformer (deform_binding.cpp), the benchmark's
// reference (bench_binding.cpp), the mesh deformer (mesh_binding.cpp), compare (compare_binding.cpp).
#include <pybind11/pybind11.h>

namespace probedeform::python {

void bind_points(pybind11::module_& m);
void bind_rig(pybind11::module_& m);
void bind_deform(pybind11::module_& m);
void bind_bench(pybind11::module_& m);
void bind_mesh(pybind11::module_& m);
void bind_compare(pybind11::module_& m);

}  // namespace probedeform::python
