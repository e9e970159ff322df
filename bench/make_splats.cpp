// make_splats: the input of the Gaussian-splat benchmark (bench/splat_bench.sh), seeded,
// the same on every run.
//
//   build/bench/make_splats [--splats N] [--out DIR]
//
// Writes into DIR:
//   splats.ply  N splats (default 3M) in the 3D Gaussian splatting layout, binary float,
//               62 properties a splat: x y z nx ny nz f_dc_0..2 f_rest_0..44 (SH degree 3)
//               opacity scale_0..2 rot_0..3; positions in a few blobs inside [-3, 3]³,
//               anisotropic scales, random unnormalised rotations.
//   rig.json    3 probes over the cloud that turn and stretch it (inverse weights, lie).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_program.hpp"
#include "bench_scene.hpp"

namespace probedeform::bench {

namespace {

constexpr int kRest = 45;  // 15 coefficients a channel: degree 3

void write_splats(const std::filesystem::path& path, std::size_t n) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << n << "\n";
  std::vector<std::string> names = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int k = 0; k < kRest; ++k) names.push_back("f_rest_" + std::to_string(k));
  for (const char* name : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    names.push_back(name);
  }
  for (const std::string& name : names) out << "property float " << name << "\n";
  out << "end_header\n";
  RandomGeometry random(kSceneSeed);
  const Vec3 blobs[4] = {{-1.5, 0.0, 0.0}, {1.5, 0.5, 0.0}, {0.0, -1.5, 1.0}, {0.0, 1.5, -1.0}};
  std::vector<float> row(names.size());
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 centre = blobs[i % 4] + random.vector(1.2);
    std::size_t k = 0;
    for (int c = 0; c < 3; ++c) row[k++] = static_cast<float>(centre[c]);
    for (int c = 0; c < 3; ++c) row[k++] = 0.0f;
    for (int c = 0; c < 3; ++c) row[k++] = static_cast<float>(random.uniform(-1.0, 1.0));
    for (int c = 0; c < kRest; ++c) row[k++] = static_cast<float>(random.uniform(-0.2, 0.2));
    row[k++] = static_cast<float>(random.uniform(-2.0, 4.0));
    for (int c = 0; c < 3; ++c) row[k++] = static_cast<float>(random.uniform(-6.0, -3.0));
    for (int c = 0; c < 4; ++c) row[k++] = static_cast<float>(random.uniform(-1.0, 1.0));
    out.write(reinterpret_cast<const char*>(row.data()), static_cast<std::streamsize>(row.size() * sizeof(float)));
  }
  if (!out) throw IoError(path.string() + ": cannot write");
}

void write_rig(const std::filesystem::path& path) {
  std::ofstream out(path);
  out << R"({"version": 1, "blend": "lie", "weights": {"mode": "inverse", "power": 2},
  "probes": [
    {"name": "left", "radius": 2, "rest": {"position": [-1.5, 0, 0]},
     "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 90}, "scale": [2, 1, 1]}},
    {"name": "right", "radius": 2, "rest": {"position": [1.5, 0.5, 0]},
     "pose": {"rotate": {"axis": [1, 0, 0], "degrees": -60}, "translate": [0, 0.5, 0]}},
    {"name": "top", "radius": 2, "rest": {"position": [0, 1.5, -1]},
     "pose": {"scale": [1, 0.5, 1.5]}}
  ]})"
      << "\n";
  if (!out) throw IoError(path.string() + ": cannot write");
}

int run(int argc, char** argv) {
  CLI::App app{"make_splats: the Gaussian-splat benchmark's input"};
  std::size_t splats = 3'000'000;
  std::string folder = "build/bench/splats";
  app.add_option("--splats", splats, "Splats")->capture_default_str();
  app.add_option("--out", folder, "Output folder")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  std::filesystem::create_directories(folder);
  write_splats(std::filesystem::path(folder) / "splats.ply", splats);
  write_rig(std::filesystem::path(folder) / "rig.json");
  std::printf("wrote %zu splats to %s\n", splats, folder.c_str());
  return 0;
}

}  // namespace

}  // namespace probedeform::bench

int main(int argc, char** argv) {
  return probedeform::bench::run_main("make_splats", probedeform::bench::run, argc, argv);
}
