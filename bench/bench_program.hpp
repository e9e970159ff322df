#pragma once
// What the benchmark programs share (bench/arap_bench.cpp, bench/cgal_arap_bench.cpp,
// bench/make_vdb_cache.cpp): wall-clock timing and the median of repeated runs, CSV on
// stdout or into a file, and main()'s mapping of errors to exit codes (style.md, point 5).
// The Google Benchmark programs' main() is google_benchmark_main.hpp's.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "util/error.hpp"

namespace probedeform::bench {

using Clock = std::chrono::steady_clock;

// Wall-clock seconds since `start`.
inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The middle value of `values` (not empty); for an even count, the mean of the middle two.
inline double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// Calls write(std::FILE*) on stdout, after a blank line that sets the CSV apart from the
// table above it, when `path` is empty; else on the file `path`, replaced. Throws IoError
// "<path>: cannot write".
template <class Write>
void write_csv_output(const std::string& path, Write&& write) {
  if (path.empty()) {
    std::printf("\n");
    write(stdout);
    return;
  }
  std::FILE* out = std::fopen(path.c_str(), "w");
  if (out == nullptr) throw IoError(path + ": cannot write");
  write(out);
  if (std::fclose(out) != 0) throw IoError(path + ": cannot write");
}

// A benchmark's main(): run(argc, argv), and any exception as one line "<program>: error:
// <what>" on stderr with exit status 2 for a probedeform::Error (bad input, a file that
// cannot be read or written), 1 for any other.
inline int run_main(const char* program, int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const Error& error) {
    std::fprintf(stderr, "%s: error: %s\n", program, error.what());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: error: %s\n", program, error.what());
    return 1;
  }
}

}  // namespace probedeform::bench
