#pragma once
// The machine a benchmark ran on, for `probedeform bench`'s header and JSON: the CPU model
// (/proc/cpuinfo's "model name"), its hardware threads and TBB's default concurrency (what
// our CPU backends use), the memory (/proc/meminfo's MemTotal), and the build type.
#include <cstddef>
#include <string>

namespace probedeform {

struct MachineInfo {
  std::string cpu;                // "AMD EPYC", or "unknown" where /proc says nothing
  unsigned hardware_threads = 0;  // std::thread::hardware_concurrency()
  int tbb_concurrency = 0;        // tbb::info::default_concurrency()
  std::size_t memory_bytes = 0;   // 0 where /proc/meminfo cannot be read
  std::string build_type;         // CMake's build type, e.g. "Release"
};

MachineInfo describe_machine();

}  // namespace probedeform
