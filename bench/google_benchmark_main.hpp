#pragma once
// The main() that the Google Benchmark programs share (bench/cpu_deform.cpp,
// bench/gpu_deform.cpp, bench/math_functions.cpp, bench/simd_deform.cpp); what they do
// after the run, such as a summary, stays in their own main().
#include <benchmark/benchmark.h>

namespace probedeform::bench {

// Parses Google Benchmark's flags out of argv, then calls register_benchmarks(), runs the
// benchmarks the flags select and shuts the library down: 0. A flag the library does not
// know is reported on stderr and returns 1 before anything is registered or run.
inline int run_google_benchmarks(int argc, char** argv, void (*register_benchmarks)()) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  register_benchmarks();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace probedeform::bench
