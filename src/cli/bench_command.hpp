#pragma once
// `probedeform bench [--points N] [--probes M] [--blend MODE] [--backend B] [--json]`:
// the vertex deformer on a synthetic cloud (uniform in a unit box, seeded) with M random
// probes, timed best of several runs after a warm-up. On the Vulkan backend the best run's
// time is also split into upload, dispatch (device timestamps) and download.
#include <cstddef>
#include <optional>
#include <ostream>
#include <string>

namespace probedeform {

struct BenchOptions {
  std::size_t points = 1'000'000;
  std::size_t probes = 8;
  std::string blend = "lie";
  std::string weights = "inverse";
  std::optional<std::string> backend;  // as deform's: vulkan, else the CPU with a note
  std::optional<std::string> device;
  int repeats = 3;
  bool json = false;
};

int run_bench(const BenchOptions& options, std::ostream& out);

}  // namespace probedeform
