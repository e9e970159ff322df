// bench_arap: the mesh deformer's cost against mesh size (mesh::ArapSolver, math.md
// "Mesh-based deformer"), on a bundled mesh refined to 10k .. 200k vertices
// (bench/mesh_subdivision.hpp) and deformed by a bundled rig.
//
//   build/bench/bench_arap [--mesh assets/tentacle.ply] [--rig assets/rigs/tentacle_swirl.json]
//                          [--vertices 10000,25000,...] [--frames 5] [--threads N] [--csv FILE]
//   build/bench/bench_arap --print-backend
//
// Per mesh, what a deform job pays once and per frame:
//   factor_s   the ArapSolver constructor: repair, build H, factor (once per rest mesh)
//   weights_s  each face's probe weights at its centroid (once per rest mesh: static data)
//   targets_s  one frame's face targets Â_τ: make_deform_frame and the blend per face
//   frame1_s   one frame's solve(), 1 iteration (assemble G, 3 back-substitutions)
//   frame5_s   the same with 5 iterations (refinement: a polar decomposition per face)
// Per-frame numbers are the median over --frames frames spread over the rig's keys. The
// probe maps A_i are the frame's T(A) and Â (BlendProbe.offset, .linear); the constraint
// probes are the rig's rest centres and constraint radii. Prints a table, then CSV
// (mesh,vertices,faces,factor_s,targets_s,frame1_s,frame5_s,weights_s) on stdout or into
// --csv.
#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <CLI/CLI.hpp>

#include "bench_program.hpp"
#include "deform/deform_frame.hpp"
#include "math/blend.hpp"
#include "mesh/arap_solver.hpp"
#include "mesh/sparse_cholesky.hpp"
#include "mesh_subdivision.hpp"
#include "rig/rig.hpp"
#include "weights/point_weights.hpp"

namespace probedeform::bench {
namespace {

constexpr int kDefaultFrames = 5;      // odd, so that the median is one frame's time
constexpr int kRefinedIterations = 5;  // the frame5_s column
// Faces per TBB task for the targets: a blend costs ~0.1-1 µs, so this is well above the
// scheduling cost and still splits 200k+ faces over dozens of cores.
constexpr std::size_t kGrainFaces = 4096;

// Each face's probe weights at its centroid (math.md "Mesh-based deformer": distance
// weights at the face), per component, face-major: F x probes. Static data, computed once
// per rest mesh as the mesh deformer does; one vector when the rig's three ramps agree.
struct FaceWeights {
  std::size_t probes = 0;
  bool shared = true;
  std::vector<double> rotation, stretch, translation;

  BlendWeights at(std::size_t face) const {
    const std::span<const double> r = std::span(rotation).subspan(face * probes, probes);
    if (shared) return {r, r, r};
    return {r, std::span(stretch).subspan(face * probes, probes),
            std::span(translation).subspan(face * probes, probes)};
  }
};

FaceWeights face_weights(const DeformFrame& frame, const mesh::TriangleMesh& mesh) {
  const WeightConfig& config = frame.weights;
  FaceWeights w;
  w.probes = frame.probes.size();
  w.shared = config.components_equal();
  const std::size_t size = mesh.triangles.size() * w.probes;
  w.rotation.resize(size);
  if (!w.shared) {
    w.stretch.resize(size);
    w.translation.resize(size);
  }
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), kGrainFaces),
      [&](const tbb::blocked_range<std::size_t>& range) {
        std::vector<double> distances(w.probes);
        auto row = [&](std::vector<double>& values, std::size_t f) {
          return std::span(values).subspan(f * w.probes, w.probes);
        };
        for (std::size_t f = range.begin(); f < range.end(); ++f) {
          const Vec3 x = mesh::centroid(mesh, mesh.triangles[f]);
          point_weights(config.rotation, frame.weight_probes, x, config.envelope, distances, row(w.rotation, f));
          if (w.shared) continue;
          point_weights(config.stretch, frame.weight_probes, x, config.envelope, distances, row(w.stretch, f));
          point_weights(config.translation, frame.weight_probes, x, config.envelope, distances, row(w.translation, f));
        }
      });
  return w;
}

// Â_τ per triangle: the frame's blend with the face's weights; one frame's per-face work.
void face_targets(const DeformFrame& frame, const FaceWeights& weights, std::span<Mat3> out) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, out.size(), kGrainFaces),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t f = range.begin(); f < range.end(); ++f) {
                        out[f] = blend(frame.blend, frame.probes, weights.at(f)).linear;
                      }
                    });
}

// A_i per probe, in rig order: x -> Â x + T(A).
std::vector<Affine> probe_maps(const DeformFrame& frame) {
  std::vector<Affine> maps;
  for (const BlendProbe& probe : frame.probes) maps.push_back({probe.linear, probe.offset});
  return maps;
}

// What H needs of the rig: each probe's rest centre and constraint radius (frame 1; they
// do not change with the frame).
mesh::ArapSetup arap_setup(const Rig& rig) {
  mesh::ArapSetup setup;
  for (const ProbeAtFrame& probe : evaluate_rig(rig, 1.0)) {
    setup.probes.push_back({probe.parameters.centre, probe.constraint_radius});
  }
  return setup;
}

// `count` frames spread evenly strictly inside the rig's keyed range (1 .. last key).
std::vector<double> bench_frames(const Rig& rig, int count) {
  double last = 1.0;
  for (const ProbeSpec& probe : rig.probes) {
    if (!probe.keys.empty()) last = std::max(last, probe.keys.back().frame);
  }
  std::vector<double> frames;
  for (int k = 1; k <= count; ++k) frames.push_back(1.0 + (last - 1.0) * k / (count + 1));
  return frames;
}

struct Row {
  std::string mesh;
  std::size_t vertices = 0, faces = 0, unknowns = 0, nonzeros = 0;
  double factor_s = 0, weights_s = 0, targets_s = 0, frame1_s = 0, frame5_s = 0;
  double energy_drop = 0;  // energy after the last refinement iteration over the first's
};

Row bench_mesh(const BenchMesh& bench, const Rig& rig, std::span<const double> frames) {
  const mesh::TriangleMesh& mesh = bench.mesh;
  Row row{bench.name, mesh.vertices.size(), mesh.triangles.size()};

  mesh::TriangleMesh rest = mesh;  // the copy the constructor takes, made off the clock
  const auto factor_start = Clock::now();
  mesh::ArapSolver solver(std::move(rest), arap_setup(rig));
  row.factor_s = seconds_since(factor_start);
  row.unknowns = solver.unknowns();
  row.nonzeros = solver.nonzeros();

  const auto weights_start = Clock::now();
  const FaceWeights weights = face_weights(make_deform_frame(rig, 1.0), mesh);
  row.weights_s = seconds_since(weights_start);

  std::vector<Mat3> targets(mesh.triangles.size());
  std::vector<Vec3> deformed = mesh.vertices;  // unsolved vertices keep their rest position
  std::vector<double> energies;
  energies.reserve(kRefinedIterations);
  std::vector<double> targets_s, frame1_s, frame5_s;
  bool finite = true;
  for (const double f : frames) {
    const auto targets_start = Clock::now();
    const DeformFrame frame = make_deform_frame(rig, f);
    face_targets(frame, weights, targets);
    targets_s.push_back(seconds_since(targets_start));
    const std::vector<Affine> maps = probe_maps(frame);

    const auto frame1_start = Clock::now();
    solver.solve(targets, maps, 1, deformed);
    frame1_s.push_back(seconds_since(frame1_start));

    energies.clear();
    const auto frame5_start = Clock::now();
    solver.solve(targets, maps, kRefinedIterations, deformed, &energies);
    frame5_s.push_back(seconds_since(frame5_start));
    if (energies.size() >= 2 && energies.front() > 0) row.energy_drop = energies.back() / energies.front();
    for (const Vec3& v : deformed) finite = finite && v.allFinite();
  }
  if (!finite) std::fprintf(stderr, "bench_arap: warning: %s: a deformed vertex is not finite\n", row.mesh.c_str());
  row.targets_s = median(targets_s);
  row.frame1_s = median(frame1_s);
  row.frame5_s = median(frame5_s);
  return row;
}

void write_csv(std::FILE* out, std::span<const Row> rows) {
  std::fprintf(out, "mesh,vertices,faces,factor_s,targets_s,frame1_s,frame5_s,weights_s\n");
  for (const Row& r : rows) {
    std::fprintf(out, "%s,%zu,%zu,%.6f,%.6f,%.6f,%.6f,%.6f\n", r.mesh.c_str(), r.vertices, r.faces, r.factor_s,
                 r.targets_s, r.frame1_s, r.frame5_s, r.weights_s);
  }
}

int run(int argc, char** argv) {
  BenchMeshOptions inputs;
  int frame_count = kDefaultFrames;
  int threads = 0;
  std::string csv_path;
  bool print_backend = false;

  CLI::App app("Times mesh::ArapSolver (factor, face targets, solve) against mesh size");
  inputs.add_to(app);
  app.add_option("--frames", frame_count, "frames per mesh (the median is reported)")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "TBB threads (0: all cores)")->check(CLI::NonNegativeNumber);
  app.add_option("--csv", csv_path, "write the CSV here instead of stdout");
  app.add_flag("--print-backend", print_backend, "print the sparse Cholesky backend and exit");
  CLI11_PARSE(app, argc, argv);

  if (print_backend) {
    std::printf("%s\n", mesh::SparseCholesky::backends().c_str());
    return 0;
  }
  const std::size_t parallelism =
      threads > 0 ? static_cast<std::size_t>(threads) : static_cast<std::size_t>(tbb::info::default_concurrency());
  const tbb::global_control control(tbb::global_control::max_allowed_parallelism, parallelism);

  const Rig rig = inputs.load();
  const std::vector<double> frames = bench_frames(rig, frame_count);
  const std::vector<BenchMesh> meshes = inputs.meshes();
  std::printf("bench_arap: %s, rig %s, factor: %s, %zu threads, %d frames per mesh (median)\n",
              inputs.mesh.filename().c_str(), inputs.rig_name().c_str(), mesh::SparseCholesky::backends().c_str(),
              parallelism, frame_count);
  std::printf("\n%-22s %8s %8s %9s %10s %9s %9s %9s %9s %9s %8s\n", "mesh", "vertices", "faces", "unknowns", "nnz(H)",
              "factor s", "weights s", "targets s", "frame1 s", "frame5 s", "E5/E1");
  std::fflush(stdout);
  // One untimed run first, as in bench_cgal_arap: the thread pool, the libraries' first
  // calls and the allocator's first pages would otherwise land on the first mesh alone.
  (void)bench_mesh(meshes.front(), rig, frames);
  std::vector<Row> rows;
  for (const BenchMesh& bench : meshes) {
    const Row& r = rows.emplace_back(bench_mesh(bench, rig, frames));
    std::printf("%-22s %8zu %8zu %9zu %10zu %9.4f %9.4f %9.4f %9.4f %9.4f %8.3f\n", r.mesh.c_str(), r.vertices, r.faces,
                r.unknowns, r.nonzeros, r.factor_s, r.weights_s, r.targets_s, r.frame1_s, r.frame5_s, r.energy_drop);
    std::fflush(stdout);
  }
  write_csv_output(csv_path, [&](std::FILE* out) { write_csv(out, rows); });
  return 0;
}

}  // namespace
}  // namespace probedeform::bench

int main(int argc, char** argv) {
  return probedeform::bench::run_main("bench_arap", probedeform::bench::run, argc, argv);
}
