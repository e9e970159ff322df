#include "cli/mesh_deform.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "cli/file_mesh.hpp"
#include "cli/run_summary.hpp"
#include "deform/vertex_deformer.hpp"
#include "math/polar.hpp"
#include "mesh/face_stiffness.hpp"
#include "mesh/mesh_deformer.hpp"
#include "mesh/sparse_cholesky.hpp"
#include "pipeline/converted_file.hpp"
#include "pipeline/point_attributes.hpp"
#include "pipeline/point_files.hpp"
#include "pipeline/typed_attributes.hpp"
#include "util/error.hpp"

namespace probedeform {

namespace {

using Clock = std::chrono::steady_clock;

// The mesh of a file that must be one.
FileMesh mesh_of(const io::PointFile& file, const std::string& path) {
  if (file.polygons().size() == 0) {
    throw InputError(path + ": no faces: the mesh deformer needs a mesh (.ply with faces, .obj, .off)");
  }
  return file_mesh(file, file.read_vec3(kPositionNames));
}

std::vector<Vec3> positions_of(const std::string& path) {
  const std::vector<double> xyz = open_point_file(path)->read_vec3(kPositionNames);
  std::vector<Vec3> positions(xyz.size() / 3);
  for (std::size_t v = 0; v < positions.size(); ++v) positions[v] = Vec3(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
  return positions;
}

// α per triangle from --stiffness (a face attribute, else a vertex attribute averaged) or
// --stiffness-from (learnt from example poses); empty for neither.
std::vector<double> face_stiffness(const DeformOptions& options, const io::PointFile& file, const FileMesh& mesh,
                                   const std::string& path) {
  if (options.stiffness) {
    const std::string& name = *options.stiffness;
    const auto faces = file.face_attributes();
    if (std::find(faces.begin(), faces.end(), name) != faces.end()) {
      const std::vector<double> per_polygon = file.read_face_scalar(name);
      std::vector<double> per_triangle(mesh.polygon_of.size());
      for (std::size_t t = 0; t < per_triangle.size(); ++t) per_triangle[t] = per_polygon[mesh.polygon_of[t]];
      return per_triangle;
    }
    if (!file.has_attribute(name)) {
      throw InputError("--stiffness: " + path + " has no face or vertex attribute '" + name + "'");
    }
    return mesh::stiffness_from_vertices(mesh.mesh, file.read_scalar(name));
  }
  if (options.stiffness_from.empty()) return {};
  std::vector<std::vector<Vec3>> examples;
  for (const std::string& example : options.stiffness_from) {
    examples.push_back(positions_of(example));
    if (examples.back().size() != mesh.mesh.vertices.size()) {
      throw InputError("--stiffness-from: " + example + ": " + std::to_string(examples.back().size()) +
                       " vertices, the input has " + std::to_string(mesh.mesh.vertices.size()));
    }
  }
  return mesh::learn_stiffness(mesh.mesh, examples);
}

bool same_mesh(const mesh::TriangleMesh& a, const mesh::TriangleMesh& b) {
  return a.vertices == b.vertices && a.triangles == b.triangles;
}

// One warning line for everything the solve had to work around in a mesh.
void warn_about(const mesh::MeshDeformer& deformer, const std::string& path, std::ostream& log) {
  std::string text = deformer.repair().summary();
  if (const mesh::ArapSolver* solver = deformer.solver()) {
    auto add = [&](const std::string& what) { text += (text.empty() ? "" : ", ") + what; };
    if (solver->nearest_vertex_anchors()) {
      add("no vertex within any probe's constraint_radius: each probe holds its nearest vertex");
    }
    if (const std::size_t count = solver->anchored_components()) {
      add(count == 1 ? "1 component out of every constraint radius held at its vertex nearest a probe"
                     : std::to_string(count) +
                           " components out of every constraint radius held at their vertices nearest a probe");
    }
  }
  const auto& field = deformer.weights().harmonic_field;
  if (const std::size_t count = field.shared_anchor_vertices) {
    text += (text.empty() ? "" : ", ") + std::to_string(count) +
            (count == 1 ? " vertex nearest several probes" : " vertices nearest several probes") +
            " (their harmonic weights shared)";
  }
  if (!text.empty()) log << "probedeform: warning: " << path << ": " << text << '\n';
}

// One frame's --stats line: its solve time (the velocity's two extra solves included), and
// with ARAP the energy after each iteration.
std::string frame_solve_line(double frame, double seconds, const std::vector<double>& energies) {
  char text[96];
  std::snprintf(text, sizeof text, "probedeform: stats: frame %g: solve %.4f s", frame, seconds);
  std::string line = text;
  if (energies.empty()) return line;
  line += ", energy";
  for (double e : energies) {
    std::snprintf(text, sizeof text, " %.6g", e);
    line += text;
  }
  return line + (energies.size() == 1 ? " (1 iteration)" : " (" + std::to_string(energies.size()) + " iterations)");
}

// Positions, vectors (J v), normals (J^-T n) and index-shared normals of one frame.
void write_frame(io::PointFile& file, const mesh::MeshFrame& frame, const FilePlan& plan,
                 const std::optional<std::vector<Vec3>>& motion) {
  const std::size_t n = frame.positions.size();
  std::vector<double> xyz(3 * n);
  for (std::size_t v = 0; v < n; ++v) {
    for (int c = 0; c < 3; ++c) xyz[3 * v + c] = frame.positions[v][c];
  }
  if (!plan.typed.empty()) {
    // The typed attributes follow each vertex's linear map (its faces' mean B̂) and its
    // rotation (the polar factor), as the vertex deformer's follow its J and R_J.
    std::vector<double> linear_maps(9 * n), rotations(9 * n);
    for (std::size_t v = 0; v < n; ++v) {
      const Mat3 rotation = polar_decompose(frame.vertex_linear[v]).rotation;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          linear_maps[9 * v + static_cast<std::size_t>(3 * r + c)] = frame.vertex_linear[v](r, c);
          rotations[9 * v + static_cast<std::size_t>(3 * r + c)] = rotation(r, c);
        }
      }
    }
    TypedBatch typed;
    typed.read(file, plan.typed, 0, n);
    typed.deform(plan.typed, file.read_vec3(kPositionNames), xyz, linear_maps, rotations);
    typed.write(file, plan.typed);
  }
  file.write_vec3(kPositionNames, xyz);
  for (std::size_t k = 0; k < plan.vectors.size(); ++k) {
    std::vector<double> values = file.read_vec3(plan.vectors[k]);
    const bool velocity = motion && plan.velocity == k;
    for (std::size_t v = 0; v < n; ++v) {
      Eigen::Map<Vec3> value(&values[3 * v]);
      value = frame.vertex_linear[v] * value;
      if (velocity) value += (*motion)[v];
    }
    file.write_vec3(plan.vectors[k], values);
  }
  if (const auto& normals = plan.normals) {
    std::vector<double> values = file.read_vec3(*normals);
    for (std::size_t v = 0; v < n; ++v) {
      Eigen::Map<Vec3> value(&values[3 * v]);
      value = transform_normal(frame.vertex_linear[v], value);
    }
    file.write_vec3(*normals, values);
  }
  io::PointFile::IndexedNormals shared = file.indexed_normals();
  if (!shared.xyz.empty()) {
    for (std::size_t k = 0; k < shared.host.size(); ++k) {
      if (shared.host[k] == io::PointFile::kNoHost) continue;
      Eigen::Map<Vec3> value(&shared.xyz[3 * k]);
      value = transform_normal(frame.vertex_linear[shared.host[k]], value);
    }
    file.write_indexed_normals(shared.xyz);
  }
}

}  // namespace

bool needs_mesh_deformer(const DeformOptions& options, const Rig& rig) {
  if (options.arap) return true;
  for (const WeightSettings* settings : {&rig.weights.rotation, &rig.weights.stretch, &rig.weights.translation}) {
    if (settings->falloff == Falloff::Harmonic) return true;
  }
  return false;
}

int run_mesh_deform(const DeformOptions& options, const Rig& rig, const std::vector<FrameJob>& jobs, std::ostream& log,
                    RunSummary& summary, RunReport& report) {
  if (options.check) {
    throw InputError("--check: compares the Vulkan and CPU vertex deformers; the mesh deformer runs on the CPU only");
  }
  if (options.stiffness && !options.stiffness_from.empty()) {
    throw InputError("--stiffness-from: cannot be combined with --stiffness");
  }
  mesh::MeshDeformSettings settings;
  settings.arap = options.arap;
  settings.report_energies = options.stats;
  settings.iterations = options.iterations.value_or(1);
  settings.constraint_weight = options.constraint_weight.value_or(1.0);
  if (settings.iterations < 1) throw InputError("--iterations: expected a whole number >= 1");
  if (!(settings.constraint_weight > 0.0) || !std::isfinite(settings.constraint_weight)) {
    throw InputError("--constraint-weight: expected a finite number > 0");
  }
  // After the checks, so that a refused option prints its one error line and nothing else.
  if (options.backend == "vulkan" || options.backend == "simd") {
    log << "probedeform: note: the mesh deformer runs on the CPU\n";
  }
  report.deformer = "mesh";
  report.backend = report.backend_description = "cpu";
  Progress progress(log, options.progress, jobs.size());
  std::optional<mesh::MeshDeformer> deformer;
  mesh::MeshFrame frame, before, after;
  for (const FrameJob& job : jobs) {
    std::unique_ptr<io::PointFile> file = open_point_file(job.input);
    check_output_holds(*file, job);
    progress.start_frame(job.frame, file->point_count());
    FileMesh file_mesh = mesh_of(*file, job.input);
    add_written_attributes(*file, options, job.input);
    const FilePlan plan = plan_file(*file, rig, options, job.input);
    // A new rest mesh (the first, or a frame of a sequence whose input moved) precomputes
    // again; otherwise the weights and the factor carry over.
    if (!deformer || !same_mesh(deformer->rest(), file_mesh.mesh)) {
      const std::vector<double> mask = plan.mask ? file->read_scalar(*plan.mask) : std::vector<double>{};
      settings.face_stiffness =
          options.arap ? face_stiffness(options, *file, file_mesh, job.input) : std::vector<double>{};
      const auto start = Clock::now();
      deformer.emplace(std::move(file_mesh.mesh), rig, mask, settings);
      const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
      warn_about(*deformer, job.input, log);
      if (options.stats) {
        char line[256];
        const mesh::ArapSolver* solver = deformer->solver();
        std::snprintf(
            line, sizeof line, "probedeform: stats: mesh: %zu vertices, %zu triangles; precompute %.3f s%s%s",
            deformer->rest().vertices.size(), deformer->rest().triangles.size(), seconds, solver ? ", factor of " : "",
            solver
                ? std::string(mesh::SparseCholesky::backend_name(static_cast<Eigen::Index>(solver->unknowns()))).c_str()
                : "");
        log << line;
        if (solver) log << " (" << solver->unknowns() << " unknowns, " << solver->nonzeros() << " nonzeros)";
        log << '\n';
      }
    }
    const auto solve_start = Clock::now();
    deformer->deform(make_mesh_deform_frame(rig, job.frame), frame);
    std::optional<std::vector<Vec3>> motion;
    if (options.velocity_from_motion) {
      deformer->deform(make_mesh_deform_frame(rig, job.frame - 0.5), before);
      deformer->deform(make_mesh_deform_frame(rig, job.frame + 0.5), after);
      motion.emplace(frame.positions.size());
      for (std::size_t v = 0; v < motion->size(); ++v)
        (*motion)[v] = (after.positions[v] - before.positions[v]) * rig.fps;
    }
    if (options.stats) {
      const double solve_seconds = std::chrono::duration<double>(Clock::now() - solve_start).count();
      log << frame_solve_line(job.frame, solve_seconds, options.arap ? frame.energies : std::vector<double>{}) << '\n';
    }
    write_frame(*file, frame, plan, motion);
    save_in_format_of(
        *file, job.output,
        ConversionOptions{std::nullopt, position_codec_option(options.position_codec, job.output), job.input});
    report.outputs.push_back(job.output);
    progress.advance(file->point_count());
    summary.add_frame(file->point_count());
  }
  progress.finish();
  return 0;
}

}  // namespace probedeform
