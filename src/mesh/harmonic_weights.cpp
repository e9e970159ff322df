#include "mesh/harmonic_weights.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <string>

#include "mesh/cotangent_laplacian.hpp"
#include "mesh/sparse_cholesky.hpp"
#include "util/error.hpp"

namespace probedeform::mesh {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// The probe nearest `x` (the first of equals; probe 0 if no distance compares, which only
// a non-finite x can cause).
std::size_t nearest_probe(const Vec3& x, std::span<const Vec3> centres) {
  std::size_t best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const double d = (centres[i] - x).squaredNorm();
    if (d < best_distance) {
      best_distance = d;
      best = i;
    }
  }
  return best;
}

// Per probe, the vertex of `candidates` (a non-empty range of vertex indices) nearest its
// centre: the first of equals, the first candidate if no distance compares (overflow).
template <typename Candidates>
std::vector<std::uint32_t> nearest_vertices(const TriangleMesh& mesh, std::span<const Vec3> centres,
                                            const Candidates& candidates) {
  std::vector<std::uint32_t> nearest(centres.size(), *std::begin(candidates));
  std::vector<double> best(centres.size(), std::numeric_limits<double>::infinity());
  for (const std::uint32_t v : candidates) {
    const Vec3& x = mesh.vertices[v];
    for (std::size_t i = 0; i < centres.size(); ++i) {
      const double d = (centres[i] - x).squaredNorm();
      if (d < best[i]) {
        best[i] = d;
        nearest[i] = v;
      }
    }
  }
  return nearest;
}

// Connected components of the graph whose edges are L's strictly negative off-diagonal
// entries (the positive clamped weights: a zero weight couples nothing, so it cannot keep
// the free block non-singular). `held[v]` false: no component (kNone).
std::vector<std::uint32_t> weighted_components(const SparseMatrix& laplacian, const std::vector<bool>& held,
                                               std::uint32_t& count) {
  const std::size_t n = held.size();
  std::vector<std::uint32_t> component(n, kNone);
  std::vector<std::uint32_t> stack;
  count = 0;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (!held[seed] || component[seed] != kNone) continue;
    component[seed] = count;
    stack.push_back(static_cast<std::uint32_t>(seed));
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      for (SparseMatrix::InnerIterator it(laplacian, v); it; ++it) {
        const auto u = static_cast<std::uint32_t>(it.row());
        if (it.value() < 0.0 && component[u] == kNone) {
          component[u] = count;
          stack.push_back(u);
        }
      }
    }
    ++count;
  }
  return component;
}

}  // namespace

HarmonicWeights harmonic_weights(const TriangleMesh& mesh, std::span<const Vec3> centres) {
  const std::size_t probe_count = centres.size();
  const std::size_t n = mesh.vertices.size();
  for (std::size_t i = 0; i < probe_count; ++i) {
    if (!centres[i].allFinite()) {
      throw InputError("harmonic weights: probe " + std::to_string(i) + "'s centre is not finite");
    }
  }
  HarmonicWeights result;
  result.probe_count = probe_count;
  if (probe_count == 0) return result;
  result.weights.assign(n * probe_count, 0.0);
  auto row = [&](std::size_t v) { return result.weights.data() + v * probe_count; };

  // Clamped, so the free block is an M-matrix: non-negative weights (maximum principle).
  const SparseMatrix laplacian = cotangent_laplacian(mesh, {.clamp_negative_weights = true});

  // Held: in a face of non-zero area. L_vv = Σ_j w_vj > 0 exactly then (each such face
  // adds sin(angle at v) / (2 sin β sin γ) > 0 before clamping, and clamping only adds).
  std::vector<bool> held(n, false);
  std::vector<std::uint32_t> held_vertices;
  for (std::size_t v = 0; v < n; ++v) {
    const auto index = static_cast<Eigen::Index>(v);
    if (laplacian.col(index).nonZeros() > 0 && laplacian.coeff(index, index) > 0.0) {
      held[v] = true;
      held_vertices.push_back(static_cast<std::uint32_t>(v));
    }
  }

  // Isolated vertices: no field reaches them, the nearest probe takes them whole.
  for (std::size_t v = 0; v < n; ++v) {
    if (held[v]) continue;
    ++result.isolated_vertices;
    row(v)[nearest_probe(mesh.vertices[v], centres)] = 1.0;
  }
  if (held_vertices.empty()) return result;

  // Dirichlet values. anchor_share[v]: how many probes anchor at v; each gets 1/k there
  // (their weights then sum to 1 at v, and no probe is favoured).
  std::vector<std::uint32_t> anchor_share(n, 0);
  auto anchor = [&](std::span<const std::uint32_t> nearest) {
    for (const std::uint32_t v : nearest) ++anchor_share[v];
    for (std::size_t i = 0; i < probe_count; ++i) {
      const std::uint32_t v = nearest[i];
      row(v)[i] = 1.0 / static_cast<double>(anchor_share[v]);
    }
  };
  const std::vector<std::uint32_t> nearest = nearest_vertices(mesh, centres, held_vertices);
  anchor(nearest);
  for (const std::uint32_t v : held_vertices) {
    if (anchor_share[v] > 1) ++result.shared_anchor_vertices;
  }

  // A component with no anchor has no boundary values: L_ff would be singular there.
  // Each probe anchors at its nearest vertex of that component as well.
  std::uint32_t component_count = 0;
  const std::vector<std::uint32_t> component = weighted_components(laplacian, held, component_count);
  std::vector<bool> anchored(component_count, false);
  for (const std::uint32_t v : nearest) anchored[component[v]] = true;
  // Vertices by component (counting sort), to search each unanchored one alone.
  std::vector<std::uint32_t> component_start(component_count + 1, 0);
  for (const std::uint32_t v : held_vertices) ++component_start[component[v] + 1];
  for (std::uint32_t c = 0; c < component_count; ++c) component_start[c + 1] += component_start[c];
  std::vector<std::uint32_t> by_component(held_vertices.size());
  {
    std::vector<std::uint32_t> next(component_start.begin(), component_start.end() - 1);
    for (const std::uint32_t v : held_vertices) by_component[next[component[v]]++] = v;
  }
  for (std::uint32_t c = 0; c < component_count; ++c) {
    if (anchored[c]) continue;
    ++result.unanchored_components;
    const std::span<const std::uint32_t> members(by_component.data() + component_start[c],
                                                 component_start[c + 1] - component_start[c]);
    anchor(nearest_vertices(mesh, centres, members));
  }

  if (probe_count == 1) {
    // The harmonic field of constant boundary values is that constant.
    std::fill(result.weights.begin(), result.weights.end(), 1.0);
    return result;
  }

  // Split the vertices (a permutation into free and constrained): free_index[v] is v's
  // row in L_ff, kNone for anchors and isolated vertices.
  std::vector<std::uint32_t> free_index(n, kNone);
  std::uint32_t free_count = 0;
  for (const std::uint32_t v : held_vertices) {
    if (anchor_share[v] == 0) free_index[v] = free_count++;
  }
  if (free_count == 0) return result;

  // L_ff, and B = -L_fc W_c (W_c: the anchors' rows of weights; isolated vertices have
  // no entries in L).
  using Index = SparseMatrix::StorageIndex;
  using Triplet = Eigen::Triplet<double, Index>;
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<std::size_t>(laplacian.nonZeros()));
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(free_count, static_cast<Eigen::Index>(probe_count));
  for (Eigen::Index j = 0; j < laplacian.outerSize(); ++j) {
    const auto vj = static_cast<std::size_t>(j);
    if (!held[vj]) continue;
    const bool j_free = free_index[vj] != kNone;
    for (SparseMatrix::InnerIterator it(laplacian, j); it; ++it) {
      const std::uint32_t fi = free_index[static_cast<std::size_t>(it.row())];
      if (fi == kNone || it.value() == 0.0) continue;
      if (j_free) {
        triplets.emplace_back(static_cast<Index>(fi), static_cast<Index>(free_index[vj]), it.value());
      } else {
        const double* w = row(vj);
        for (std::size_t i = 0; i < probe_count; ++i) {
          if (w[i] != 0.0) rhs(fi, static_cast<Eigen::Index>(i)) -= it.value() * w[i];
        }
      }
    }
  }
  SparseMatrix free_block(free_count, free_count);
  free_block.setFromTriplets(triplets.begin(), triplets.end());
  triplets = {};

  // One factor, every probe a right-hand side.
  const SparseCholesky factor(free_block);
  factor.solve_in_place(rhs);

  // The exact field is in [0, 1] and sums to 1 (the constant 1 is harmonic with the summed
  // boundary values); rounding leaves tiny negatives and sums off by ~1e-15. Negatives
  // become 0 and each vertex is divided by its sum. A vertex whose sum is not positive
  // (only a numerical failure could cause it) falls back to its nearest probe.
  for (const std::uint32_t v : held_vertices) {
    const std::uint32_t f = free_index[v];
    if (f == kNone) continue;
    double* w = row(v);
    double sum = 0.0;
    for (std::size_t i = 0; i < probe_count; ++i) {
      const double value = rhs(f, static_cast<Eigen::Index>(i));
      w[i] = value > 0.0 ? value : 0.0;  // NaN too
      sum += w[i];
    }
    if (sum > 0.0 && std::isfinite(sum)) {
      for (std::size_t i = 0; i < probe_count; ++i) w[i] /= sum;
    } else {
      std::fill(w, w + probe_count, 0.0);
      w[nearest_probe(mesh.vertices[v], centres)] = 1.0;
    }
  }
  return result;
}

}  // namespace probedeform::mesh
