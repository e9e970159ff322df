// Parse time of the text parsers against input size: each row at N and 2N, so that a
// linear parser shows the time doubling and a quadratic one quadrupling.
//
//   cmake --build build --target bench_parse
//   build/bench/bench_parse
//   build/bench/bench_parse --benchmark_filter='rig/'
//
// Each input is generated once, before its row is timed; a row times the parse of the
// whole text held in memory (no file system), one parse per iteration, wall clock.
// Rows:
//   rig/probes:N: parse_rig on N probes, each with a name, a rest position and a pose
//     (translate, rotate, scale): every key path the parser checks for each probe;
//   ply/header_properties:N: a binary PLY whose vertex element has x y z and N more float
//     properties, one row;
//   ply/header_elements:N: a binary PLY with a vertex element and N empty elements;
//   obj/groups:N: an OBJ of N distinct g lines, each followed by a triangle's usemtl;
//   obj/vertices:N, off/vertices:N, xyz/points:N: N vertex (point) lines.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <utility>

#include <benchmark/benchmark.h>

#include "google_benchmark_main.hpp"
#include "io/obj.hpp"
#include "io/off.hpp"
#include "io/ply.hpp"
#include "io/xyz.hpp"
#include "rig/rig.hpp"

namespace probedeform {
namespace {

std::string rig_text(std::size_t probes) {
  std::string text = R"({"version": 1, "probes": [)";
  for (std::size_t i = 0; i < probes; ++i) {
    const std::string x = std::to_string(i % 1000), y = std::to_string(i / 1000);
    if (i > 0) text += ",\n";
    text +=
        R"({"name": "p)" + std::to_string(i) + R"(", "radius": 1.5, "rest": {"position": [)" + x + ", " + y +
        R"(, 0]}, "pose": {"translate": [0.5, 0, 0], "rotate": {"axis": [0, 0, 1], "degrees": 30}, "scale": [1, 1.5, 1]}})";
  }
  text += "]}\n";
  return text;
}

std::string ply_many_properties(std::size_t properties) {
  std::string text =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
      "property float x\nproperty float y\nproperty float z\n";
  for (std::size_t i = 0; i < properties; ++i) text += "property float a" + std::to_string(i) + "\n";
  text += "end_header\n";
  text.append(4 * (properties + 3), '\0');
  return text;
}

std::string ply_many_elements(std::size_t elements) {
  std::string text =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
      "property float x\nproperty float y\nproperty float z\n";
  for (std::size_t i = 0; i < elements; ++i) text += "element e" + std::to_string(i) + " 0\n";
  text += "end_header\n";
  text.append(12, '\0');
  return text;
}

std::string obj_many_groups(std::size_t groups) {
  std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  for (std::size_t i = 0; i < groups; ++i) {
    const std::string n = std::to_string(i);
    text += "g group" + n + "\nusemtl material" + n + "\nf 1 2 3\n";
  }
  return text;
}

std::string vertex_lines(std::string_view prefix, std::size_t count) {
  std::string text;
  for (std::size_t i = 0; i < count; ++i) {
    text += prefix;
    text += std::to_string(i % 977) + ".25 " + std::to_string(i % 131) + ".5 -" + std::to_string(i % 17) + "\n";
  }
  return text;
}

std::string obj_vertices(std::size_t count) { return vertex_lines("v ", count) + "f 1 2 3\n"; }

std::string off_vertices(std::size_t count) {
  return "OFF\n" + std::to_string(count) + " 1 0\n" + vertex_lines("", count) + "3 0 1 2\n";
}

std::string xyz_points(std::size_t count) { return vertex_lines("", count); }

std::span<const std::byte> bytes_of(const std::string& text) {
  return {reinterpret_cast<const std::byte*>(text.data()), text.size()};
}

// One input per (kind, size), made on first use.
const std::string& input(const std::string& kind, std::size_t size,
                         const std::function<std::string(std::size_t)>& make) {
  static std::map<std::pair<std::string, std::size_t>, std::string> inputs;
  auto [it, inserted] = inputs.try_emplace({kind, size});
  if (inserted) it->second = make(size);
  return it->second;
}

void register_rows(const std::string& kind, std::size_t size, std::function<std::string(std::size_t)> make,
                   std::function<void(const std::string&)> parse) {
  const std::string name = kind + ":" + std::to_string(size);
  benchmark::RegisterBenchmark(
      name.c_str(),
      [=](benchmark::State& state) {
        const std::string& text = input(kind, size, make);
        for (auto _ : state) parse(text);
        state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
        state.counters["items"] = static_cast<double>(size);
      })
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
}

void register_parse_rows() {
  for (const std::size_t n : {500'000u, 1'000'000u}) {
    register_rows("rig/probes", n, rig_text, [](const std::string& text) {
      const Rig rig = parse_rig(text, "bench.json");
      benchmark::DoNotOptimize(rig.probes.data());
    });
  }
  const auto parse_ply = [](const std::string& text) {
    const io::PlyFile file = io::PlyFile::parse(bytes_of(text), "bench.ply");
    benchmark::DoNotOptimize(file.elements().size());
  };
  for (const std::size_t n : {200'000u, 400'000u}) {
    register_rows("ply/header_properties", n, ply_many_properties, parse_ply);
  }
  for (const std::size_t n : {200'000u, 400'000u}) {
    register_rows("ply/header_elements", n, ply_many_elements, parse_ply);
  }
  for (const std::size_t n : {200'000u, 400'000u}) {
    register_rows("obj/groups", n, obj_many_groups, [](const std::string& text) {
      const io::ObjFile file = io::ObjFile::parse(text, "bench.obj");
      benchmark::DoNotOptimize(file.polygons().size());
    });
  }
  for (const std::size_t n : {1'000'000u, 2'000'000u}) {
    register_rows("obj/vertices", n, obj_vertices, [](const std::string& text) {
      const io::ObjFile file = io::ObjFile::parse(text, "bench.obj");
      benchmark::DoNotOptimize(file.point_count());
    });
    register_rows("off/vertices", n, off_vertices, [](const std::string& text) {
      const io::OffFile file = io::OffFile::parse(text, "bench.off");
      benchmark::DoNotOptimize(file.point_count());
    });
    register_rows("xyz/points", n, xyz_points, [](const std::string& text) {
      const io::XyzFile file = io::XyzFile::parse(bytes_of(text), "bench.xyz");
      benchmark::DoNotOptimize(file.point_count());
    });
  }
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  return probedeform::bench::run_google_benchmarks(argc, argv, probedeform::register_parse_rows);
}
