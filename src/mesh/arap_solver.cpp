#include "mesh/arap_solver.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <Eigen/Dense>

#include "math/polar.hpp"
#include "mesh/sparse_cholesky.hpp"
#include "util/error.hpp"
#include "util/huge_page_allocator.hpp"

namespace probedeform::mesh {

// The paper's symbols (section 3.5, eq. 2-5) and ours:
//   Â_τ   face_targets[τ]            the blended probes at face τ
//   B̂_τ   face_maps()[τ]             E'_τ E_τ^-1, from the solution
//   α_τ   setup.face_stiffness[τ]    (5)
//   d_i   constraint_falloff          (3), with C_i = ConstraintProbe::radius
//   H, G  State::h, State::rhs        (4); unknowns: the welded vertices (ghosts eliminated)

namespace {

// Faces per TBB task in the per-frame loops (a polar decomposition or a 3 x 3 product
// each): enough to make scheduling negligible.
constexpr std::size_t kGrainFaces = 2048;

template <class Body>
void for_each_face(std::size_t count, Body body) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, kGrainFaces),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t f = range.begin(); f != range.end(); ++f) body(f);
                    });
}

// The sparsity of a #V by #V matrix with an entry for every pair of vertices sharing a
// triangle (the diagonal included), zero-filled and compressed: built from the triangles
// directly, which costs a fraction of setFromTriplets on 9 entries per face.
SparseMatrix mesh_pattern(const TriangleMesh& mesh) {
  const auto n = static_cast<Eigen::Index>(mesh.vertices.size());
  std::vector<std::int64_t> start(mesh.vertices.size() + 1, 0);
  for (const Triangle& t : mesh.triangles) {
    for (std::uint32_t v : t) start[v + 1] += 3;
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) start[v + 1] += start[v];
  HugePageVector<int> rows(static_cast<std::size_t>(start.back()));
  std::vector<std::int64_t> next(start.begin(), start.end() - 1);
  for (const Triangle& t : mesh.triangles) {
    for (std::uint32_t column : t) {
      for (std::uint32_t row : t) rows[static_cast<std::size_t>(next[column]++)] = static_cast<int>(row);
    }
  }
  // Each column sorted and without repeats, packed to the front of its run.
  SparseMatrix pattern(n, n);
  std::vector<int> outer(mesh.vertices.size() + 1, 0);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const auto first = rows.begin() + start[v], last = rows.begin() + start[v + 1];
    std::sort(first, last);
    outer[v + 1] = outer[v] + static_cast<int>(std::unique(first, last) - first);
  }
  pattern.resizeNonZeros(outer.back());
  std::copy(outer.begin(), outer.end(), pattern.outerIndexPtr());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    std::copy_n(rows.begin() + start[v], outer[v + 1] - outer[v], pattern.innerIndexPtr() + outer[v]);
  }
  std::fill_n(pattern.valuePtr(), outer.back(), 0.0);
  return pattern;
}

// A stored entry of `matrix` (compressed, column-major): found by binary search in its column.
double& coefficient(SparseMatrix& matrix, std::uint32_t row, std::uint32_t column) {
  const int* first = matrix.innerIndexPtr() + matrix.outerIndexPtr()[column];
  const int* last = matrix.innerIndexPtr() + matrix.outerIndexPtr()[column + 1];
  const int* at = std::lower_bound(first, last, static_cast<int>(row));
  return matrix.valuePtr()[at - matrix.innerIndexPtr()];
}

// A stiffness of 0 would leave a face's ghost vertex undetermined (and a component of
// soft faces free).
constexpr double kSmallestStiffness = 1e-6;

// One usable face's part of the energy, with its ghost vertex eliminated. With
// M = E^-T D = [M_v | m] (3 x 4: the three vertices, then the ghost), row c of B̂ is
// (M_v p_c + m g_c)^T for the unknowns' c coordinates. The ghost appears in no other
// face, so it is solved for in closed form: g_c = m·(â_c - M_v p_c) / |m|² (â_c row c
// of Â), which leaves
//   w |P p_c - Π â_c|²,  Π = I - μ μ^T, μ = m / |m|, P = Π M_v,
// and B̂_c = P p_c + μ μ^T â_c. The minimiser over the vertices is the same as with the
// ghosts as unknowns (an exact Schur complement), with a third of the unknowns.
struct FaceTerm {
  Triangle vertices;
  Mat3 p;
  Vec3 mu;
  double weight;  // w = α a
};

// One constraint: welded vertex, probe (or none: hold the rest position), κ' d_i(v).
struct ConstraintTerm {
  std::uint32_t vertex;
  std::uint32_t probe;
  double weight;
};
constexpr std::uint32_t kRestPosition = UINT32_MAX;

}  // namespace

double constraint_falloff(const ConstraintProbe& probe, const Vec3& v) {
  const double distance = (v - probe.centre).norm();
  if (!(probe.radius > 0.0) || distance >= probe.radius) return 0.0;
  const double u = (distance - probe.radius) / probe.radius;
  return u * u;
}

struct ArapSolver::State {
  TriangleMesh rest;
  ArapSetup setup;
  MeshRepair repair;
  HugePageVector<FaceTerm> faces;  // per welded triangle
  std::vector<ConstraintTerm> constraints;
  std::vector<bool> constrained_vertex;  // per welded vertex
  std::vector<bool> constrained_face;    // per input triangle
  std::vector<std::uint32_t> unsolved;
  std::size_t anchored_components = 0;
  std::size_t nearest_vertex_anchors = 0;
  SparseMatrix face_part;  // Σ_τ w M^T M, constant
  SparseMatrix h;
  std::optional<SparseCholesky> factor;
  std::size_t factor_count = 0;
  // Per frame, sized once.
  Eigen::MatrixXd rhs;             // unknowns x 3: G, then the solution
  HugePageVector<Mat3> targets;    // per welded face, this iteration's Â
  HugePageVector<Mat3> stretches;  // per welded face, S(Â) of the blend (refinement)
  std::vector<Mat3> maps;          // per input triangle, B̂ of the last solve

  std::size_t unknowns() const { return repair.welded.vertices.size(); }
  void build_faces();
  void build_constraints();
  void factor_h();
  void assemble(std::span<const Affine> probe_maps);
  Mat3 face_map(std::size_t f) const;
  double energy(std::span<const Affine> probe_maps) const;
};

void ArapSolver::State::build_faces() {
  const TriangleMesh& mesh = repair.welded;
  double total_area = 0.0;
  for (const Triangle& t : mesh.triangles) total_area += 0.5 * area_vector(mesh, t).norm();
  const double mean_area = total_area / static_cast<double>(std::max<std::size_t>(1, mesh.triangles.size()));
  Eigen::Matrix<double, 3, 4> d;  // rows: v2 - v1, v3 - v1, g - v1
  d << -1, 1, 0, 0, -1, 0, 1, 0, -1, 0, 0, 1;
  faces.resize(mesh.triangles.size());
  for_each_face(faces.size(), [&](std::size_t f) {
    const Triangle& t = mesh.triangles[f];
    const double twice_area = area_vector(mesh, t).norm();
    const Mat3 e = tetrahedron_edges(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
    const Eigen::Matrix<double, 3, 4> m = e.inverse().transpose() * d;
    const Vec3 mu = m.col(3).normalized();
    const double stiffness = setup.face_stiffness.empty() ? 1.0 : setup.face_stiffness[repair.source_triangle[f]];
    FaceTerm& face = faces[f];
    face.vertices = t;
    face.mu = mu;
    face.p = (Mat3::Identity() - mu * mu.transpose()) * m.leftCols<3>();
    face.weight = std::max(stiffness, kSmallestStiffness) * 0.5 * twice_area / mean_area;
  });
  face_part = mesh_pattern(mesh);
  for (const FaceTerm& face : faces) {
    const Mat3 block = face.weight * face.p.transpose() * face.p;
    for (int b = 0; b < 3; ++b) {
      for (int a = 0; a < 3; ++a) coefficient(face_part, face.vertices[a], face.vertices[b]) += block(a, b);
    }
  }
}

void ArapSolver::State::build_constraints() {
  const TriangleMesh& mesh = repair.welded;
  const auto& probes = setup.probes;
  constraints.clear();
  anchored_components = 0;
  std::vector<double> component_weight(repair.components, 0.0);
  for (std::uint32_t v = 0; v < mesh.vertices.size(); ++v) {
    for (std::uint32_t i = 0; i < probes.size(); ++i) {
      const double d = constraint_falloff(probes[i], mesh.vertices[v]);
      if (d > 0.0) {
        constraints.push_back({v, i, d});
        component_weight[repair.component[v]] += d;
      }
    }
  }
  // No vertex within any C_i: each probe anchors its nearest vertex (math.md).
  nearest_vertex_anchors = 0;
  if (constraints.empty() && !mesh.vertices.empty()) {
    for (std::uint32_t i = 0; i < probes.size(); ++i) {
      std::uint32_t nearest = 0;
      for (std::uint32_t v = 1; v < mesh.vertices.size(); ++v) {
        if ((mesh.vertices[v] - probes[i].centre).squaredNorm() <
            (mesh.vertices[nearest] - probes[i].centre).squaredNorm()) {
          nearest = v;
        }
      }
      constraints.push_back({nearest, i, 1.0});
      component_weight[repair.component[nearest]] += 1.0;
      ++nearest_vertex_anchors;
    }
  }
  // A component no constraint reaches would be free to drift: its vertex nearest a probe
  // (relative to that probe's radius) follows that probe. With no probes, it holds still.
  for (std::uint32_t c = 0; c < repair.components; ++c) {
    if (component_weight[c] > 0.0) continue;
    double best = std::numeric_limits<double>::infinity();
    ConstraintTerm anchor{kNotSolved, kRestPosition, 1.0};
    for (std::uint32_t v = 0; v < mesh.vertices.size(); ++v) {
      if (repair.component[v] != c) continue;
      if (anchor.vertex == kNotSolved) anchor.vertex = v;
      for (std::uint32_t i = 0; i < probes.size(); ++i) {
        const double scale = probes[i].radius > 0.0 ? probes[i].radius : 1.0;
        const double distance = (mesh.vertices[v] - probes[i].centre).norm() / scale;
        if (distance < best) {
          best = distance;
          anchor = {v, i, 1.0};
        }
      }
    }
    constraints.push_back(anchor);
    ++anchored_components;
  }
  // κ' = κ F / (D L²): see the header.
  double total = 0.0;
  for (const ConstraintTerm& term : constraints) total += term.weight;
  Vec3 low = Vec3::Constant(std::numeric_limits<double>::infinity()), high = -low;
  for (const Vec3& v : mesh.vertices) {
    low = low.cwiseMin(v);
    high = high.cwiseMax(v);
  }
  const double diagonal = mesh.vertices.empty() ? 1.0 : (high - low).norm();
  const double length2 = diagonal > 0.0 ? diagonal * diagonal : 1.0;
  const double kappa = setup.constraint_weight * static_cast<double>(faces.size()) / (total * length2);
  constrained_vertex.assign(mesh.vertices.size(), false);
  for (ConstraintTerm& term : constraints) {
    term.weight *= kappa;
    constrained_vertex[term.vertex] = true;
  }
  constrained_face.assign(rest.triangles.size(), false);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    constrained_face[repair.source_triangle[f]] =
        constrained_vertex[t[0]] || constrained_vertex[t[1]] || constrained_vertex[t[2]];
  }
}

void ArapSolver::State::factor_h() {
  if (unknowns() == 0) return;  // no usable face: nothing to solve
  h = face_part;                // every unknown is in a face, so the diagonal is stored already
  for (const ConstraintTerm& term : constraints) coefficient(h, term.vertex, term.vertex) += term.weight;
  // The constraints only add to the diagonal, which is stored: a refactor keeps the
  // pattern, so the ordering and symbolic analysis of the first factor are reused.
  try {
    if (factor) {
      factor->refactor(h);
    } else {
      factor.emplace(h);
    }
  } catch (const std::runtime_error&) {
    factor.reset();
    throw InputError("the mesh deformer's system could not be factored (not positive definite)");
  }
  ++factor_count;
}

ArapSolver::ArapSolver(TriangleMesh rest, ArapSetup setup) : state_(std::make_unique<State>()) {
  State& s = *state_;
  if (!setup.face_stiffness.empty() && setup.face_stiffness.size() != rest.triangles.size()) {
    throw InputError("face stiffness: " + std::to_string(setup.face_stiffness.size()) + " values for " +
                     std::to_string(rest.triangles.size()) + " triangles");
  }
  for (double stiffness : setup.face_stiffness) {
    if (!(stiffness >= 0.0) || !std::isfinite(stiffness)) {
      throw InputError("face stiffness: expected finite values >= 0, found " + std::to_string(stiffness));
    }
  }
  if (!(setup.constraint_weight > 0.0) || !std::isfinite(setup.constraint_weight)) {
    throw InputError("constraint weight: expected a finite number > 0");
  }
  s.repair = repair_mesh(rest);
  s.rest = std::move(rest);
  s.setup = std::move(setup);
  for (std::uint32_t v = 0; v < s.rest.vertices.size(); ++v) {
    if (s.repair.welded_index[v] == kNotSolved) s.unsolved.push_back(v);
  }
  s.build_faces();
  s.build_constraints();
  s.factor_h();
  s.rhs.resize(static_cast<Eigen::Index>(s.unknowns()), 3);
  s.targets.resize(s.faces.size());
  s.stretches.resize(s.faces.size());
  s.maps.assign(s.rest.triangles.size(), Mat3::Identity());
}

ArapSolver::~ArapSolver() = default;
ArapSolver::ArapSolver(ArapSolver&&) noexcept = default;
ArapSolver& ArapSolver::operator=(ArapSolver&&) noexcept = default;

bool ArapSolver::update_probes(std::span<const ConstraintProbe> probes) {
  State& s = *state_;
  if (std::equal(probes.begin(), probes.end(), s.setup.probes.begin(), s.setup.probes.end())) return false;
  s.setup.probes.assign(probes.begin(), probes.end());
  s.build_constraints();
  s.factor_h();
  return true;
}

// G = Σ_τ w P^T Â_τ^T + Σ κ' d (A_i v): unknowns x 3.
void ArapSolver::State::assemble(std::span<const Affine> probe_maps) {
  rhs.setZero();
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const FaceTerm& face = faces[f];
    const Mat3 part = face.weight * face.p.transpose() * targets[f].transpose();
    for (int a = 0; a < 3; ++a) rhs.row(face.vertices[a]) += part.row(a);
  }
  for (const ConstraintTerm& term : constraints) {
    const Vec3& v = repair.welded.vertices[term.vertex];
    const Vec3 goal = term.probe == kRestPosition ? v : probe_maps[term.probe].apply(v);
    rhs.row(term.vertex) += term.weight * goal.transpose();
  }
}

// B̂ of welded face f from the solution in rhs and this iteration's target:
// B̂ = (P p + μ μ^T Â^T)^T with p the 3 x 3 of the face's vertices' positions (rows).
Mat3 ArapSolver::State::face_map(std::size_t f) const {
  const FaceTerm& face = faces[f];
  Mat3 p;
  for (int a = 0; a < 3; ++a) p.row(a) = rhs.row(face.vertices[a]);
  return (face.p * p + face.mu * (face.mu.transpose() * targets[f].transpose())).transpose();
}

double ArapSolver::State::energy(std::span<const Affine> probe_maps) const {
  double total = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, faces.size(), kGrainFaces), 0.0,
      [&](const tbb::blocked_range<std::size_t>& range, double sum) {
        for (std::size_t f = range.begin(); f != range.end(); ++f) {
          sum += faces[f].weight * (targets[f] - face_map(f)).squaredNorm();
        }
        return sum;
      },
      std::plus<>());
  for (const ConstraintTerm& term : constraints) {
    const Vec3& v = repair.welded.vertices[term.vertex];
    const Vec3 goal = term.probe == kRestPosition ? v : probe_maps[term.probe].apply(v);
    total += term.weight * (rhs.row(term.vertex).transpose() - goal).squaredNorm();
  }
  return total;
}

void ArapSolver::solve(std::span<const Mat3> face_targets, std::span<const Affine> probe_maps, int iterations,
                       std::span<Vec3> deformed, std::vector<double>* energies) {
  State& s = *state_;
  if (face_targets.size() != s.rest.triangles.size() || probe_maps.size() != s.setup.probes.size() ||
      deformed.size() != s.rest.vertices.size() || iterations < 1) {
    throw std::invalid_argument("ArapSolver::solve: sizes do not match the rest mesh and probes");
  }
  if (!s.factor) return;  // no usable face: every vertex is the caller's
  const std::size_t face_count = s.faces.size();
  for_each_face(face_count, [&](std::size_t f) {
    const std::uint32_t source = s.repair.source_triangle[f];
    s.targets[f] = face_targets[source];
    // The refinement keeps each free face's target stretch S(Â): decomposed once per frame.
    if (iterations > 1 && !s.constrained_face[source]) s.stretches[f] = polar_decompose(face_targets[source]).stretch;
  });
  for (int iteration = 0; iteration < iterations; ++iteration) {
    if (iteration > 0) {
      // Refinement (section 5.2): away from the probes, the rotation of the last solution
      // times the target's stretch.
      for_each_face(face_count, [&](std::size_t f) {
        if (s.constrained_face[s.repair.source_triangle[f]]) return;
        s.targets[f] = polar_decompose(s.face_map(f)).rotation * s.stretches[f];
      });
    }
    s.assemble(probe_maps);
    s.factor->solve_in_place(s.rhs);
    if (energies) energies->push_back(s.energy(probe_maps));
  }
  for (std::size_t v = 0; v < s.rest.vertices.size(); ++v) {
    const std::uint32_t w = s.repair.welded_index[v];
    if (w != kNotSolved) deformed[v] = s.rhs.row(w).transpose();
  }
  for_each_face(face_count, [&](std::size_t f) { s.maps[s.repair.source_triangle[f]] = s.face_map(f); });
}

std::span<const Mat3> ArapSolver::face_maps() const { return state_->maps; }
std::span<const std::uint32_t> ArapSolver::unsolved_vertices() const { return state_->unsolved; }
const std::vector<bool>& ArapSolver::constrained_faces() const { return state_->constrained_face; }
const MeshRepair& ArapSolver::repair() const { return state_->repair; }
std::size_t ArapSolver::anchored_components() const { return state_->anchored_components; }
std::size_t ArapSolver::nearest_vertex_anchors() const { return state_->nearest_vertex_anchors; }
std::size_t ArapSolver::unknowns() const { return state_->unknowns(); }
std::size_t ArapSolver::nonzeros() const { return static_cast<std::size_t>(state_->h.nonZeros()); }
std::size_t ArapSolver::constraint_count() const { return state_->constraints.size(); }
std::size_t ArapSolver::factor_count() const { return state_->factor_count; }

}  // namespace probedeform::mesh
