#include "cli/bench/machine.hpp"

#include <fstream>
#include <sstream>
#include <thread>

#include <tbb/info.h>

#ifndef PROBEDEFORM_BUILD_TYPE
#define PROBEDEFORM_BUILD_TYPE "unknown"
#endif

namespace probedeform {

namespace {

// The value of the first line of `path` that starts with `key`, after its colon, trimmed.
std::string proc_value(const char* path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::size_t begin = line.find_first_not_of(" \t", colon + 1);
    const std::size_t end = line.find_last_not_of(" \t");
    return begin == std::string::npos ? std::string() : line.substr(begin, end - begin + 1);
  }
  return {};
}

}  // namespace

MachineInfo describe_machine() {
  MachineInfo machine;
  machine.cpu = proc_value("/proc/cpuinfo", "model name");
  if (machine.cpu.empty()) machine.cpu = "unknown";
  machine.hardware_threads = std::thread::hardware_concurrency();
  machine.tbb_concurrency = tbb::info::default_concurrency();
  std::istringstream kib(proc_value("/proc/meminfo", "MemTotal"));  // "24683572 kB"
  std::size_t value = 0;
  if (kib >> value) machine.memory_bytes = value * 1024;
  machine.build_type = *PROBEDEFORM_BUILD_TYPE ? PROBEDEFORM_BUILD_TYPE : "unknown";
  return machine;
}

}  // namespace probedeform
