// bench_cgal_arap: CGAL's as-rigid-as-possible deformation (CGAL::Surface_mesh_deformation
// on a CGAL::Surface_mesh, Eigen's SparseLU, its default solver) on the meshes bench_arap
// times (bench/mesh_subdivision.hpp), for bench/arap_bench.sh to set beside ours.
//
//   build/bench/bench_cgal_arap [--mesh assets/tentacle.ply] [--rig assets/rigs/tentacle_swirl.json]
//                               [--vertices 10000,25000,...] [--algorithm original|sre]
//                               [--frame 12] [--repeats 5] [--csv FILE]
//
// Comparable regions: the region of interest is the whole mesh; the control vertices are
// those within the constraint radius of the fixed probe ("base") and of the moved probe
// ("tip"), and each set's target is its probe's transform A at --frame applied to its
// rest positions (the base probe of tentacle_swirl.json has no pose: its vertices stay).
// These are the vertices our constraint term d_i(v) reaches; CGAL holds them exactly.
//
//   cgal_setup_s       constructor (cotangent weights of every halfedge) and inserting the
//                      region and the control vertices
//   cgal_preprocess_s  preprocess(): the Laplacian with the control rows, SparseLU factor
//   cgal_iteration_s   deform(1, 0): one solve, the per-vertex rotations and writing the
//                      points back; the median of --repeats calls (each goes on from the
//                      last one's result; the cost does not depend on it)
// ORIGINAL_ARAP (Sorkine & Alexa 2007, spokes) by default, SRE_ARAP (with the smoothed
// rotations of Levi & Gotsman 2014) with --algorithm sre. Prints a table, then CSV
// (mesh,vertices,faces,cgal_preprocess_s,cgal_iteration_s,cgal_setup_s) on stdout or into
// --csv.
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_deformation.h>
#include <CLI/CLI.hpp>

#include "bench_program.hpp"
#include "math/probe.hpp"
#include "mesh_subdivision.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"

namespace probedeform::bench {
namespace {

constexpr int kDefaultRepeats = 5;
constexpr double kDefaultFrame = 12.0;  // tentacle_swirl: the tip turned 168° of its 720°

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using VertexIndex = SurfaceMesh::Vertex_index;

// Control vertices and their targets: every vertex within a control probe's constraint
// radius, taken to A v (the moved probe wins where both reach).
struct Controls {
  std::vector<std::uint32_t> vertices;
  std::vector<Vec3> targets;
  std::size_t fixed = 0, moved = 0;
};

const ProbeAtFrame& find_probe(std::span<const ProbeAtFrame> probes, const std::string& name) {
  for (const ProbeAtFrame& probe : probes) {
    if (probe.name == name) return probe;
  }
  throw InputError("rig: no probe named '" + name + "'");
}

Controls control_vertices(const mesh::TriangleMesh& mesh, const ProbeAtFrame& fixed, const ProbeAtFrame& moved) {
  Controls controls;
  const Mat4 fixed_map = compose(fixed.parameters), moved_map = compose(moved.parameters);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3& x = mesh.vertices[v];
    const bool in_moved = (x - moved.parameters.centre).norm() < moved.constraint_radius;
    const bool in_fixed = !in_moved && (x - fixed.parameters.centre).norm() < fixed.constraint_radius;
    if (!in_moved && !in_fixed) continue;
    const Mat4& map = in_moved ? moved_map : fixed_map;
    controls.vertices.push_back(static_cast<std::uint32_t>(v));
    controls.targets.push_back(linear_part(map) * x + translation_part(map));
    ++(in_moved ? controls.moved : controls.fixed);
  }
  return controls;
}

SurfaceMesh surface_mesh(const mesh::TriangleMesh& mesh) {
  SurfaceMesh out;
  out.reserve(static_cast<SurfaceMesh::size_type>(mesh.vertices.size()),
              static_cast<SurfaceMesh::size_type>(3 * mesh.triangles.size() / 2),
              static_cast<SurfaceMesh::size_type>(mesh.triangles.size()));
  for (const Vec3& v : mesh.vertices) out.add_vertex(Point(v.x(), v.y(), v.z()));
  for (const mesh::Triangle& t : mesh.triangles) {
    if (out.add_face(VertexIndex(t[0]), VertexIndex(t[1]), VertexIndex(t[2])) == SurfaceMesh::null_face()) {
      throw InputError("CGAL::Surface_mesh refused a face (mesh not an oriented 2-manifold)");
    }
  }
  return out;
}

struct Row {
  std::string mesh;
  std::size_t vertices = 0, faces = 0, fixed = 0, moved = 0;
  double setup_s = 0, preprocess_s = 0, iteration_s = 0;
};

template <CGAL::Deformation_algorithm_tag kTag>
void time_cgal(const mesh::TriangleMesh& mesh, const Controls& controls, int repeats, Row& row) {
  using Deformation = CGAL::Surface_mesh_deformation<SurfaceMesh, CGAL::Default, CGAL::Default, kTag>;
  SurfaceMesh surface = surface_mesh(mesh);

  const auto setup_start = Clock::now();
  Deformation deformation(surface);
  deformation.insert_roi_vertices(surface.vertices().begin(), surface.vertices().end());
  for (const std::uint32_t v : controls.vertices) deformation.insert_control_vertex(VertexIndex(v));
  row.setup_s = seconds_since(setup_start);

  const auto preprocess_start = Clock::now();
  if (!deformation.preprocess()) throw Error(row.mesh + ": CGAL preprocess() failed (rank deficient)");
  row.preprocess_s = seconds_since(preprocess_start);

  for (std::size_t k = 0; k < controls.vertices.size(); ++k) {
    const Vec3& p = controls.targets[k];
    deformation.set_target_position(VertexIndex(controls.vertices[k]), Point(p.x(), p.y(), p.z()));
  }
  std::vector<double> iteration_s;
  for (int r = 0; r < repeats; ++r) {
    const auto start = Clock::now();
    deformation.deform(1, 0.0);
    iteration_s.push_back(seconds_since(start));
  }
  row.iteration_s = median(iteration_s);
}

void write_csv(std::FILE* out, std::span<const Row> rows) {
  std::fprintf(out, "mesh,vertices,faces,cgal_preprocess_s,cgal_iteration_s,cgal_setup_s\n");
  for (const Row& r : rows) {
    std::fprintf(out, "%s,%zu,%zu,%.6f,%.6f,%.6f\n", r.mesh.c_str(), r.vertices, r.faces, r.preprocess_s, r.iteration_s,
                 r.setup_s);
  }
}

int run(int argc, char** argv) {
  BenchMeshOptions inputs;
  std::string algorithm = "original", fixed_name = "base", moved_name = "tip", csv_path;
  double frame = kDefaultFrame;
  int repeats = kDefaultRepeats;

  CLI::App app("Times CGAL::Surface_mesh_deformation (preprocess, one ARAP iteration) against mesh size");
  inputs.add_to(app);
  app.add_option("--algorithm", algorithm, "CGAL's ARAP variant")->check(CLI::IsMember({"original", "sre"}));
  app.add_option("--fixed-probe", fixed_name, "probe whose constraint radius picks the fixed vertices");
  app.add_option("--moved-probe", moved_name, "probe whose constraint radius picks the moved vertices");
  app.add_option("--frame", frame, "rig frame the control vertices are moved to");
  app.add_option("--repeats", repeats, "deform(1, 0) calls per mesh (the median is reported)")
      ->check(CLI::PositiveNumber);
  app.add_option("--csv", csv_path, "write the CSV here instead of stdout");
  CLI11_PARSE(app, argc, argv);

  const Rig rig = inputs.load();
  const std::vector<ProbeAtFrame> probes = evaluate_rig(rig, frame);
  const ProbeAtFrame& fixed = find_probe(probes, fixed_name);
  const ProbeAtFrame& moved = find_probe(probes, moved_name);
  const std::vector<BenchMesh> meshes = inputs.meshes();
  const char* tag = algorithm == "sre" ? "SRE_ARAP" : "ORIGINAL_ARAP";
  std::printf(
      "bench_cgal_arap: %s, rig %s frame %g, CGAL %s, %s, Eigen SparseLU (COLAMD), 1 thread, "
      "median of %d iterations\n",
      inputs.mesh.filename().c_str(), inputs.rig_name().c_str(), frame, CGAL_VERSION_STR, tag, repeats);
  std::printf("\n%-22s %8s %8s %7s %7s %9s %12s %11s\n", "mesh", "vertices", "faces", "fixed", "moved", "setup s",
              "preprocess s", "iteration s");
  std::fflush(stdout);
  // One untimed run first, as in bench_arap: the first calls and pages of the process
  // would otherwise land on the first mesh alone.
  {
    const Controls controls = control_vertices(meshes.front().mesh, fixed, moved);
    Row warm_up;
    time_cgal<CGAL::ORIGINAL_ARAP>(meshes.front().mesh, controls, 1, warm_up);
  }
  std::vector<Row> rows;
  for (const BenchMesh& bench : meshes) {
    const Controls controls = control_vertices(bench.mesh, fixed, moved);
    Row& r = rows.emplace_back(
        Row{bench.name, bench.mesh.vertices.size(), bench.mesh.triangles.size(), controls.fixed, controls.moved});
    if (algorithm == "sre") {
      time_cgal<CGAL::SRE_ARAP>(bench.mesh, controls, repeats, r);
    } else {
      time_cgal<CGAL::ORIGINAL_ARAP>(bench.mesh, controls, repeats, r);
    }
    std::printf("%-22s %8zu %8zu %7zu %7zu %9.4f %12.4f %11.4f\n", r.mesh.c_str(), r.vertices, r.faces, r.fixed,
                r.moved, r.setup_s, r.preprocess_s, r.iteration_s);
    std::fflush(stdout);
  }
  write_csv_output(csv_path, [&](std::FILE* out) { write_csv(out, rows); });
  return 0;
}

}  // namespace
}  // namespace probedeform::bench

int main(int argc, char** argv) {
  return probedeform::bench::run_main("bench_cgal_arap", probedeform::bench::run, argc, argv);
}
