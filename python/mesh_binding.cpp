// probedeform.MeshDeformer: the mesh deformer (as-rigid-as-possible, or vertex by vertex with
// the mesh's own weights, harmonic included) on NumPy arrays: the precompute (repair,
// weights, the factor) once in the constructor, each frame a solve, as libigl's
// arap_precomputation / arap_solve. What `probedeform deform --arap` runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "api/handles.hpp"
#include "bindings.hpp"
#include "mesh/mesh_deformer.hpp"
#include "points_binding.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace probedeform::python {

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::vector<double> per_item(const std::optional<py::array>& values, std::size_t count, const std::string& what) {
  if (!values) return {};
  const DoubleArray in = DoubleArray::ensure(*values);
  if (!in || in.ndim() != 1 || std::size_t(in.shape(0)) != count) {
    throw InputError(what + ": expected " + std::to_string(count) + " values, one a " +
                     (what == "mask" ? "vertex" : "triangle"));
  }
  return std::vector<double>(in.data(), in.data() + count);
}

// The rig with every weight component harmonic (weights="harmonic").
api::Rig harmonic_rig(const api::Rig& rig) {
  Rig changed = rig.impl().rig;
  for (WeightSettings* w : {&changed.weights.rotation, &changed.weights.stretch, &changed.weights.translation}) {
    w->falloff = Falloff::Harmonic;
  }
  return api::Rig(std::make_shared<const api::Rig::Impl>(api::Rig::Impl{std::move(changed), rig.path()}));
}

bool has_harmonic(const Rig& rig) {
  const WeightConfig& w = rig.weights;
  return w.rotation.falloff == Falloff::Harmonic || w.stretch.falloff == Falloff::Harmonic ||
         w.translation.falloff == Falloff::Harmonic;
}

// weights=: None (the rig's own, as the command line), "harmonic", "distance" (the rig's
// falloff by distance, which must not be harmonic) or (N, P) per vertex and probe.
api::Rig weighted_rig(const api::Rig& rig, const py::object& weights, std::size_t n,
                      mesh::MeshDeformSettings& settings) {
  if (weights.is_none()) return rig;
  if (py::isinstance<py::str>(weights)) {
    const std::string name = py::str(weights);
    if (name == "harmonic") return harmonic_rig(rig);
    if (name == "distance") {
      if (has_harmonic(rig.impl().rig)) {
        throw InputError("weights: 'distance', but " + rig.path() +
                         " has harmonic weights (give weights='harmonic' or a mode by distance in the rig)");
      }
      return rig;
    }
    throw InputError("weights: expected 'harmonic', 'distance' or an (N, P) array, got '" + name + "'");
  }
  const std::size_t p = rig.probe_count();
  const DoubleArray given = DoubleArray::ensure(weights);
  if (!given || given.ndim() != 2 || std::size_t(given.shape(0)) != n || std::size_t(given.shape(1)) != p) {
    throw InputError("weights: expected 'harmonic', 'distance' or an array of shape (" + std::to_string(n) + ", " +
                     std::to_string(p) + ") (a weight per vertex and probe)" +
                     (given ? ", got " + shape_of(given) : std::string()));
  }
  settings.vertex_weights.assign(given.data(), given.data() + n * p);
  for (std::size_t i = 0; i < n * p; ++i) {
    if (!std::isfinite(settings.vertex_weights[i])) {
      throw InputError("weights: vertex " + std::to_string(i / p) + ", probe " + std::to_string(i % p) +
                       ": expected a finite number");
    }
  }
  // The rig's own weights are not used, harmonic or not.
  Rig changed = rig.impl().rig;
  for (WeightSettings* w : {&changed.weights.rotation, &changed.weights.stretch, &changed.weights.translation}) {
    w->falloff = Falloff::Inverse;
  }
  return api::Rig(std::make_shared<const api::Rig::Impl>(api::Rig::Impl{std::move(changed), rig.path()}));
}

class MeshDeformer {
 public:
  MeshDeformer(const py::array& vertices, const py::array& faces, const api::Rig& rig,
               const std::optional<py::array>& stiffness, bool arap, int iterations, double constraint_weight,
               const std::optional<py::array>& mask, const py::object& weights)
      : rig_(rig), iterations_(iterations) {
    // Any byte order or memory order (converted once); the result in the native type.
    is_double_ = vertices.dtype().kind() == 'f' && vertices.itemsize() == 8;
    if (!is_double_ && !(vertices.dtype().kind() == 'f' && vertices.itemsize() == 4)) {
      throw InputError("vertices: expected a float32 or float64 array, got " + std::string(py::str(vertices.dtype())));
    }
    if (vertices.ndim() != 2 || vertices.shape(1) != 3) throw InputError("vertices: expected shape (N, 3)");
    const auto triangles = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(faces);
    if (!triangles || triangles.ndim() != 2 || triangles.shape(1) != 3) {
      throw InputError("faces: expected an integer array of shape (F, 3)");
    }
    if (iterations < 1) throw InputError("iterations: expected a whole number >= 1");
    if (!(constraint_weight > 0.0) || !std::isfinite(constraint_weight)) {
      throw InputError("constraint_weight: expected a finite number > 0");
    }
    const DoubleArray xyz = DoubleArray::ensure(vertices);
    mesh::TriangleMesh rest;
    const std::size_t n = std::size_t(xyz.shape(0));
    rest.vertices.resize(n);
    for (std::size_t v = 0; v < n; ++v) rest.vertices[v] = Vec3(xyz.at(v, 0), xyz.at(v, 1), xyz.at(v, 2));
    const std::size_t f = std::size_t(triangles.shape(0));
    rest.triangles.resize(f);
    for (std::size_t t = 0; t < f; ++t) {
      for (int c = 0; c < 3; ++c) {
        const std::int64_t index = triangles.at(t, c);
        if (index < 0 || std::size_t(index) >= n) {
          throw InputError("faces: triangle " + std::to_string(t) + " names vertex " + std::to_string(index) + " of " +
                           std::to_string(n));
        }
        rest.triangles[t][std::size_t(c)] = std::uint32_t(index);
      }
    }
    mesh::MeshDeformSettings settings;
    rig_ = weighted_rig(rig, weights, n, settings);
    settings.arap = arap;
    settings.iterations = iterations;
    settings.constraint_weight = constraint_weight;
    settings.face_stiffness = per_item(stiffness, f, "stiffness");
    const std::vector<double> vertex_mask = per_item(mask, n, "mask");
    py::gil_scoped_release released;
    deformer_.emplace(std::move(rest), rig_.impl().rig, vertex_mask, settings);
  }

  py::array deform(double frame, const std::optional<int>& iterations) {
    const int solves = iterations.value_or(iterations_);
    if (solves < 1) throw InputError("iterations: expected a whole number >= 1, got " + std::to_string(solves));
    {
      py::gil_scoped_release released;
      DeformFrame deform_frame = [&] {
        try {
          return make_mesh_deform_frame(rig_.impl().rig, frame);
        } catch (const InputError& error) {
          throw InputError(rig_.path() + ": " + error.what());
        }
      }();
      deformer_->deform(deform_frame, frame_, solves);
    }
    const std::size_t n = frame_.positions.size();
    if (is_double_) return copy_out<double>(n);
    return copy_out<float>(n);
  }

  std::size_t vertex_count() const { return deformer_->rest().vertices.size(); }
  std::size_t triangle_count() const { return deformer_->rest().triangles.size(); }
  std::string repairs() const { return deformer_->repair().summary(); }

 private:
  template <typename T>
  py::array copy_out(std::size_t n) const {
    py::array_t<T> out({py::ssize_t(n), py::ssize_t(3)});
    T* data = out.mutable_data();
    for (std::size_t v = 0; v < n; ++v) {
      for (int c = 0; c < 3; ++c) data[3 * v + std::size_t(c)] = static_cast<T>(frame_.positions[v][c]);
    }
    return std::move(out);
  }

  api::Rig rig_;
  int iterations_ = 1;
  bool is_double_ = true;
  std::optional<mesh::MeshDeformer> deformer_;
  mesh::MeshFrame frame_;
};

}  // namespace

void bind_mesh(py::module_& m) {
  py::class_<MeshDeformer>(m, "MeshDeformer",
                           "The mesh deformer on a triangle mesh, as `probedeform deform --arap`: the precompute\n"
                           "(repair, the rig's weights, harmonic included, the factor) once here, each frame a solve.")
      .def(py::init<const py::array&, const py::array&, const api::Rig&, const std::optional<py::array>&, bool, int,
                    double, const std::optional<py::array>&, const py::object&>(),
           py::arg("vertices"), py::arg("faces"), py::arg("rig"), py::arg("stiffness") = py::none(),
           py::arg("arap") = true, py::arg("iterations") = 1, py::arg("constraint_weight") = 1.0,
           py::arg("mask") = py::none(), py::arg("weights") = py::none(),
           "vertices: (N, 3) float32 or float64 (deform returns this type); faces: (F, 3) vertex indices\n"
           "(Points.faces); stiffness: (F,) per triangle (--stiffness); arap=False: vertex by vertex\n"
           "with the mesh's weights; iterations, constraint_weight: --iterations, --constraint-weight;\n"
           "mask: (N,) the rig's mask per vertex. weights: None, the rig's own (what the command line\n"
           "uses); 'harmonic', harmonic weights on the mesh whatever the rig's mode; 'distance', the\n"
           "rig's falloff by distance (InputError where the rig's is harmonic); or an (N, P) array,\n"
           "a weight per vertex and probe (rig order), used as given for every blend component, a\n"
           "triangle taking the mean of its vertices'. Vertices and weights in any byte or memory\n"
           "order. Raises InputError with one line for a malformed array or option.")
      .def("deform", &MeshDeformer::deform, py::arg("frame") = 1.0, py::arg("iterations") = py::none(),
           "The vertices deformed to the rig at frame, (N, 3), without the GIL. iterations: of the\n"
           "solve for this call (None: the constructor's); the factor is not recomputed.")
      .def_property_readonly("vertex_count", &MeshDeformer::vertex_count, "Vertices of the rest mesh.")
      .def_property_readonly("triangle_count", &MeshDeformer::triangle_count, "Triangles of the rest mesh.")
      .def_property_readonly("repairs", &MeshDeformer::repairs,
                             "What the precompute repaired (degenerate triangles, ...), as the command line warns; "
                             "empty for none.");
}

}  // namespace probedeform::python
