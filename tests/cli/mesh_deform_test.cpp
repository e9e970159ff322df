// `deform` on meshes with the mesh deformer (src/cli/mesh_deform.cpp): --arap, its
// iterations, stiffness and constraint options, harmonic weights, OBJ and OFF, broken
// meshes and every option error, run as a user would.
#include <cmath>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "cli/cli_support.hpp"
#include "deform/deform_frame.hpp"
#include "io/obj.hpp"
#include "io/off.hpp"
#include "io/ply.hpp"
#include "mesh/face_stiffness.hpp"
#include "mesh/mesh_deformer.hpp"
#include "rig/rig.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::expect_only;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

std::string deform(const std::string& rig, const std::string& input, const fs::path& output,
                   const std::string& options) {
  return "deform " + rig + " " + input + " -o " + output.string() + " " + options;
}

// The energies of a --stats line "frame F: solve S s, energy e1 e2 ... (k iterations)".
std::vector<std::vector<double>> energies_in(const std::string& err) {
  std::vector<std::vector<double>> frames;
  std::istringstream lines(err);
  for (std::string line; std::getline(lines, line);) {
    const auto at = line.find(" s, energy ");
    if (at == std::string::npos) continue;
    std::istringstream numbers(line.substr(at + 11));
    frames.emplace_back();
    for (double e; numbers >> e;) frames.back().push_back(e);
  }
  return frames;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++count;
  return count;
}

mesh::TriangleMesh triangles_of(const io::PlyFile& file) {
  mesh::TriangleMesh mesh;
  const auto x = file.read_scalar("x"), y = file.read_scalar("y"), z = file.read_scalar("z");
  for (std::size_t v = 0; v < x.size(); ++v) mesh.vertices.emplace_back(x[v], y[v], z[v]);
  const io::Polygons polygons = file.polygons();
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const auto* c = polygons.indices.data() + polygons.offsets[f];
    mesh.triangles.push_back({c[0], c[1], c[2]});
  }
  return mesh;
}

// The pillar of Figure 8 twisted with its painted stiffness: the faces come through byte
// for byte, every attribute is kept, and the positions are the library's solve (stored
// as float).
TEST(MeshDeform, ArapOnThePillarIsTheLibrarySolveWithTheFacesKept) {
  const fs::path dir = scratch("arap_pillar");
  const auto r = run(deform(asset("rigs/pillar_twist.json"), asset("pillar.ply"), dir / "out.ply",
                            "--arap --iterations 3 --stiffness stiffness"),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("986 points, 1 frame"), std::string::npos) << r.err;
  const auto input = io::PlyFile::load(asset("pillar.ply"));
  const auto output = io::PlyFile::load(dir / "out.ply");
  EXPECT_EQ(output.read_scalar("stiffness"), input.read_scalar("stiffness"));
  const auto* in_faces = input.find_element("face");
  const auto* out_faces = output.find_element("face");
  ASSERT_TRUE(in_faces && out_faces);
  EXPECT_EQ(in_faces->properties().front().values().bytes().size(),
            out_faces->properties().front().values().bytes().size());
  EXPECT_TRUE(std::equal(in_faces->properties().front().values().bytes().begin(),
                         in_faces->properties().front().values().bytes().end(),
                         out_faces->properties().front().values().bytes().begin()));

  const Rig rig = load_rig(asset("rigs/pillar_twist.json"));
  const mesh::TriangleMesh rest = triangles_of(input);
  mesh::MeshDeformSettings settings;
  settings.iterations = 3;
  settings.face_stiffness = mesh::stiffness_from_vertices(rest, input.read_scalar("stiffness"));
  mesh::MeshDeformer deformer(rest, rig, {}, settings);
  mesh::MeshFrame frame;
  deformer.deform(make_mesh_deform_frame(rig, 1.0), frame);
  const auto x = output.read_scalar("x"), y = output.read_scalar("y"), z = output.read_scalar("z");
  for (std::size_t v = 0; v < rest.vertices.size(); ++v) {
    EXPECT_EQ(x[v], static_cast<double>(static_cast<float>(frame.positions[v].x()))) << v;
    EXPECT_EQ(y[v], static_cast<double>(static_cast<float>(frame.positions[v].y()))) << v;
    EXPECT_EQ(z[v], static_cast<double>(static_cast<float>(frame.positions[v].z()))) << v;
  }
}

// The solve is not the vertex deformer, and the painted stiffness changes it.
TEST(MeshDeform, ArapDiffersFromVertexByVertexAndStiffnessMatters) {
  const fs::path dir = scratch("arap_differs");
  const std::string rig = asset("rigs/pillar_twist.json");
  ASSERT_EQ(run(deform(rig, asset("pillar.ply"), dir / "vertex.ply", "--backend cpu"), dir).status, 0);
  ASSERT_EQ(run(deform(rig, asset("pillar.ply"), dir / "arap.ply", "--arap"), dir).status, 0);
  ASSERT_EQ(run(deform(rig, asset("pillar.ply"), dir / "stiff.ply", "--arap --stiffness stiffness"), dir).status, 0);
  const auto vertex = io::PlyFile::load(dir / "vertex.ply").read_scalar("x");
  const auto arap = io::PlyFile::load(dir / "arap.ply").read_scalar("x");
  const auto stiff = io::PlyFile::load(dir / "stiff.ply").read_scalar("x");
  EXPECT_NE(vertex, arap);
  EXPECT_NE(arap, stiff);
}

// --stats: the energy after each iteration, never rising; a sequence of one rest mesh
// precomputes (factors) once and solves each frame.
TEST(MeshDeform, StatsShowTheEnergiesAndASequenceFactorsOnce) {
  const fs::path dir = scratch("arap_stats");
  const auto r = run(deform(asset("rigs/tentacle_swirl.json"), asset("tentacle.ply"), dir / "out.####.ply",
                            "--arap --iterations 4 --frames 10-12 --stats"),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count_of(r.err, "stats: mesh: 1938 vertices, 3872 triangles"), 1u) << r.err;
  const auto frames = energies_in(r.err);
  ASSERT_EQ(frames.size(), 3u) << r.err;
  for (const auto& energies : frames) {
    ASSERT_EQ(energies.size(), 4u);
    for (std::size_t k = 1; k < energies.size(); ++k) EXPECT_LE(energies[k], energies[k - 1] * (1 + 1e-9)) << r.err;
  }
  for (int f = 10; f <= 12; ++f) {
    EXPECT_TRUE(fs::exists(dir / ("out.00" + std::to_string(f) + ".ply")));
    EXPECT_EQ(count_of(r.err, "stats: frame " + std::to_string(f) + ": solve "), 1u) << r.err;
  }
  // Harmonic weights without ARAP: each frame's solve time, and no energies.
  const auto harmonic = run(deform(asset("rigs/tentacle_swirl.json"), asset("tentacle.ply"), dir / "h.####.ply",
                                   "--weights harmonic --frames 1-2 --stats"),
                            dir);
  ASSERT_EQ(harmonic.status, 0) << harmonic.err;
  EXPECT_EQ(count_of(harmonic.err, ": solve "), 2u) << harmonic.err;
  EXPECT_TRUE(energies_in(harmonic.err).empty()) << harmonic.err;
}

// An OBJ of quads with texture coordinates, groups and one shared normal: the solve moves
// the vertices, every other line is kept byte for byte, the normal turns and stays unit.
TEST(MeshDeform, ArapOnAnObjKeepsItsFacesTexturesAndGroups) {
  const fs::path dir = scratch("arap_obj");
  std::string obj = "# a 4x4 quad plate\nmtllib plate.mtl\no plate\n";
  for (int j = 0; j <= 4; ++j) {
    for (int i = 0; i <= 4; ++i) obj += "v " + std::to_string(i * 0.5) + " " + std::to_string(j * 0.5) + " 0\n";
  }
  for (int j = 0; j <= 4; ++j) {
    for (int i = 0; i <= 4; ++i) obj += "vt " + std::to_string(i * 0.25) + " " + std::to_string(j * 0.25) + "\n";
  }
  obj += "vn 0 0 1\ng left\nusemtl red\n";
  for (int j = 0; j < 4; ++j) {
    if (j == 2) obj += "g right\n";
    for (int i = 0; i < 4; ++i) {
      const int a = j * 5 + i + 1, b = a + 1, c = a + 6, d = a + 5;
      obj += "f " + std::to_string(a) + "/" + std::to_string(a) + "/1 " + std::to_string(b) + "/" + std::to_string(b) +
             "/1 " + std::to_string(c) + "/" + std::to_string(c) + "/1 " + std::to_string(d) + "/" + std::to_string(d) +
             "/1\n";
    }
  }
  write_text(dir / "plate.obj", obj);
  write_text(dir / "rig.json", R"({"version": 1, "probes": [
      {"name": "fixed", "radius": 1.5, "constraint_radius": 0.6, "rest": {"position": [0, 1, 0]}},
      {"name": "lift", "radius": 1.5, "constraint_radius": 0.6, "rest": {"position": [2, 1, 0]},
       "pose": {"rotate": {"axis": [0, 1, 0], "degrees": -60}, "translate": [0, 0, 0.5]}}]})");
  const auto r = run(
      deform((dir / "rig.json").string(), (dir / "plate.obj").string(), dir / "out.obj", "--arap --iterations 2"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string out = read_file(dir / "out.obj");
  std::istringstream in_lines(obj), out_lines(out);
  std::size_t moved = 0;
  for (std::string a, b; std::getline(in_lines, a) && std::getline(out_lines, b);) {
    if (a.rfind("v ", 0) == 0) {
      moved += a != b;
    } else if (a.rfind("vn ", 0) == 0) {
      EXPECT_NE(a, b) << "the shared normal follows the surface";
      double x, y, z;
      std::istringstream(b.substr(3)) >> x >> y >> z;
      EXPECT_NEAR(std::sqrt(x * x + y * y + z * z), 1.0, 1e-12) << b;
    } else {
      EXPECT_EQ(a, b);
    }
  }
  EXPECT_GT(moved, 10u);
  EXPECT_EQ(count_of(out, "\n"), count_of(obj, "\n"));
}

// OFF meshes take the solve too; harmonic weights need no --arap on a mesh, and are
// refused (with the file named) on a point cloud.
TEST(MeshDeform, OffMeshesAndHarmonicWeights) {
  const fs::path dir = scratch("arap_off");
  std::string off = "OFF\n9 8 0\n";
  for (int j = 0; j <= 2; ++j) {
    for (int i = 0; i <= 2; ++i) off += std::to_string(i) + " " + std::to_string(j) + " 0\n";
  }
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 2; ++i) {
      const int a = j * 3 + i;
      off += "3 " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + 4) + "\n";
      off += "3 " + std::to_string(a) + " " + std::to_string(a + 4) + " " + std::to_string(a + 3) + "\n";
    }
  }
  write_text(dir / "grid.off", off);
  write_text(dir / "rig.json", R"({"version": 1, "weights": {"mode": "harmonic"}, "probes": [
      {"name": "a", "rest": {"position": [0, 0, 0]}},
      {"name": "b", "rest": {"position": [2, 2, 0]}, "pose": {"translate": [0, 0, 1]}}]})");
  const std::string rig = (dir / "rig.json").string();
  auto r = run(deform(rig, (dir / "grid.off").string(), dir / "arap.off", "--arap"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run(deform(rig, (dir / "grid.off").string(), dir / "vertex.off", ""), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // Vertex by vertex with harmonic weights: the anchors take their probe's map exactly.
  const auto vertex = io::OffFile::load(dir / "vertex.off");
  EXPECT_EQ(vertex.read_scalar("z")[0], 0.0);
  EXPECT_EQ(vertex.read_scalar("z")[8], 1.0);
  const auto arap = io::OffFile::load(dir / "arap.off");
  EXPECT_NE(arap.read_scalar("z"), vertex.read_scalar("z"));
  write_text(dir / "cloud.xyz", "0 0 0\n1 0 0\n0 1 0\n");
  expect_one_error_line(run(deform(rig, (dir / "cloud.xyz").string(), dir / "out.xyz", ""), dir),
                        "cloud.xyz: no faces");
  EXPECT_FALSE(fs::exists(dir / "out.xyz"));
}

// Planted trouble: a repeated index, a collinear triangle, a duplicated vertex, a vertex
// in no face and a far component. One warning with the counts; no NaN in the output.
TEST(MeshDeform, BrokenMeshesWarnOnceAndStayFinite) {
  const fs::path dir = scratch("arap_broken");
  write_text(dir / "broken.obj",
             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 1 1 0\nv 2 0 0\nv 7 7 7\nv 9 0 0\nv 10 0 0\nv 9 1 0\n"
             "f 1 2 3\nf 1 5 4\nf 1 1 2\nf 1 2 6\nf 8 9 10\n");
  write_text(dir / "rig.json", R"({"version": 1, "probes": [
      {"name": "a", "constraint_radius": 0.5, "rest": {"position": [0, 0, 0]},
       "pose": {"rotate": {"axis": [1, 0, 0], "degrees": 40}}}]})");
  const auto r =
      run(deform((dir / "rig.json").string(), (dir / "broken.obj").string(), dir / "out.obj", "--arap"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count_of(r.err, "warning"), 1u) << r.err;
  for (const char* what : {"2 degenerate faces left out", "1 duplicate vertex welded", "2 vertices in no face",
                           "2 components", "1 component out of every constraint radius"}) {
    EXPECT_NE(r.err.find(what), std::string::npos) << what << " in " << r.err;
  }
  const auto out = io::ObjFile::load(dir / "out.obj");
  for (const char* axis : {"x", "y", "z"}) {
    for (double value : out.read_scalar(axis)) EXPECT_TRUE(std::isfinite(value));
  }
  EXPECT_EQ(read_file(dir / "out.obj").find("nan"), std::string::npos);
}

// Faces that stretch in an example pose become soft: learnt from the vertex deformer's
// own output, the solve comes out different from the uniform one.
TEST(MeshDeform, StiffnessLearntFromExamples) {
  const fs::path dir = scratch("arap_learnt");
  const std::string rig = asset("rigs/pillar_twist.json");
  ASSERT_EQ(run(deform(rig, asset("pillar.ply"), dir / "example.ply", "--backend cpu"), dir).status, 0);
  auto r = run(
      deform(rig, asset("pillar.ply"), dir / "learnt.ply", "--arap --stiffness-from " + (dir / "example.ply").string()),
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_EQ(run(deform(rig, asset("pillar.ply"), dir / "uniform.ply", "--arap"), dir).status, 0);
  EXPECT_NE(io::PlyFile::load(dir / "learnt.ply").read_scalar("x"),
            io::PlyFile::load(dir / "uniform.ply").read_scalar("x"));
}

TEST(MeshDeform, OptionErrorsAreOneLineAndLeaveNoOutput) {
  const fs::path dir = scratch("arap_errors");
  const std::string rig = asset("rigs/pillar_twist.json"), pillar = asset("pillar.ply");
  write_text(dir / "few.xyz", "0 0 0\n1 0 0\n0 1 0\n");
  const std::pair<std::string, std::string> cases[] = {
      {"--iterations 2", "--iterations: only means something with --arap"},
      {"--stiffness stiffness", "--stiffness: only means something with --arap"},
      {"--constraint-weight 2", "--constraint-weight: only means something with --arap"},
      {"--arap --iterations 0", "--iterations: expected a whole number >= 1"},
      {"--arap --constraint-weight -1", "--constraint-weight: expected a finite number > 0"},
      {"--arap --stiffness softness", "--stiffness: " + pillar + " has no face or vertex attribute 'softness'"},
      {"--arap --stiffness-from " + (dir / "few.xyz").string(),
       "--stiffness-from: " + (dir / "few.xyz").string() + ": 3 vertices"},
      {"--arap --stiffness stiffness --stiffness-from " + pillar,
       "--stiffness-from: cannot be combined with --stiffness"},
      {"--arap --check", "--check: compares the Vulkan and CPU vertex deformers"},
  };
  for (const auto& [options, message] : cases) {
    SCOPED_TRACE(options);
    expect_one_error_line(run(deform(rig, pillar, dir / "out.ply", options), dir), message);
  }
  expect_one_error_line(run(deform(rig, (dir / "few.xyz").string(), dir / "out.xyz", "--arap"), dir),
                        "few.xyz: no faces");
  expect_only(dir, 1);  // few.xyz
}

}  // namespace
}  // namespace probedeform
