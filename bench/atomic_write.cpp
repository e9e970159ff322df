// What a checked, durable write costs against a plain one: write_file_atomically (an
// exclusive temporary beside the destination, every write checked, fsync of the file and
// its folder, rename) against std::ofstream onto the destination, for a file of N MiB held
// in memory.
//
//   cmake --build build --target bench_atomic_write
//   build/bench/bench_atomic_write --benchmark_repetitions=3
//
// Rows write/atomic/mib:N and write/ofstream/mib:N, wall clock, in the build folder's
// bench/ (the disk the caches go to, not a tmpfs); bytes per second is the rate.
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>

#include <benchmark/benchmark.h>

#include "google_benchmark_main.hpp"
#include "util/atomic_file.hpp"

namespace probedeform::bench {

namespace {

const std::filesystem::path kFolder = std::filesystem::path(PROBEDEFORM_BENCH_DIR) / "atomic_write";

std::string payload(std::size_t mib) { return std::string(mib << 20, 'p'); }

void atomic(benchmark::State& state) {
  const std::string bytes = payload(static_cast<std::size_t>(state.range(0)));
  std::filesystem::create_directories(kFolder);
  for (auto _ : state) {
    write_file_atomically(kFolder / "atomic.bin", [&](std::ostream& out) {
      out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    });
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}

void plain(benchmark::State& state) {
  const std::string bytes = payload(static_cast<std::size_t>(state.range(0)));
  std::filesystem::create_directories(kFolder);
  for (auto _ : state) {
    std::ofstream out(kFolder / "plain.bin", std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}

void register_benchmarks() {
  for (const int mib : {1, 64, 256}) {
    benchmark::RegisterBenchmark(("write/atomic/mib:" + std::to_string(mib)).c_str(), atomic)
        ->Arg(mib)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("write/ofstream/mib:" + std::to_string(mib)).c_str(), plain)
        ->Arg(mib)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace

}  // namespace probedeform::bench

int main(int argc, char** argv) {
  return probedeform::bench::run_google_benchmarks(argc, argv, probedeform::bench::register_benchmarks);
}
