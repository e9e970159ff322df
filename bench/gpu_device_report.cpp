// What a Vulkan device offers the deformer, and the rates its memory moves at, measured in
// one run: for each device its heaps and memory types, whether the host sees all of its
// memory (resizable BAR), the limits that size a compute dispatch; then the one-matrix
// floor (gpu::time_transform_floor, shaders/transform_points.comp) with both buffers in
// device-local memory, then with both in host memory across the bus (PCIe), and
// vkCmdCopyBuffer host -> device, device -> host and device -> device, all timed by the
// queue's timestamps. The GPU bundle's run.sh (scripts/gpu_bundle.sh) prints it first and
// reads --summary back.
//
//   build/bench/gpu_device_report                       (32M points, 256 MiB copies)
//   build/bench/gpu_device_report --points 1000000 --copy-mib 16 --summary report.txt
//
// Bytes per second count what is read plus what is written: a floor moves 24 bytes a
// point (a float3 in, a float3 out), a device -> device copy twice its size, a copy across
// the bus its size once.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <vulkan/vulkan.h>
#include <CLI/CLI.hpp>

#include "gpu/command_timer.hpp"
#include "gpu/compute_device.hpp"
#include "gpu/copy_buffer.hpp"
#include "gpu/device_selection.hpp"
#include "gpu/transform_floor.hpp"
#include "gpu/vulkan_error.hpp"
#include "gpu/vulkan_instance.hpp"

namespace probedeform {
namespace {

using gpu::check;

constexpr VkDeviceSize kMiB = 1024 * 1024;
// Without resizable BAR the host sees a window of this much device-local memory.
constexpr VkDeviceSize kBarWindow = 256 * kMiB;

std::string gib(VkDeviceSize bytes) {
  char text[32];
  if (bytes >= 1024 * kMiB) {
    std::snprintf(text, sizeof(text), "%.1f GiB", static_cast<double>(bytes) / (1024.0 * kMiB));
  } else {
    std::snprintf(text, sizeof(text), "%.1f MiB", static_cast<double>(bytes) / kMiB);
  }
  return text;
}

std::string memory_flags(VkMemoryPropertyFlags flags) {
  static constexpr std::array<std::pair<VkMemoryPropertyFlags, const char*>, 6> names = {{
      {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, "DEVICE_LOCAL"},
      {VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT, "HOST_VISIBLE"},
      {VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, "HOST_COHERENT"},
      {VK_MEMORY_PROPERTY_HOST_CACHED_BIT, "HOST_CACHED"},
      {VK_MEMORY_PROPERTY_LAZILY_ALLOCATED_BIT, "LAZILY_ALLOCATED"},
      {VK_MEMORY_PROPERTY_PROTECTED_BIT, "PROTECTED"},
  }};
  std::string text;
  for (const auto& [bit, name] : names) {
    if ((flags & bit) == 0) continue;
    if (!text.empty()) text += '|';
    text += name;
  }
  return text.empty() ? "-" : text;
}

// The largest heap with a memory type both device-local and host-visible (0: none).
VkDeviceSize host_visible_device_heap(const VkPhysicalDeviceMemoryProperties& memory) {
  constexpr VkMemoryPropertyFlags both = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
  VkDeviceSize largest = 0;
  for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    if ((memory.memoryTypes[i].propertyFlags & both) != both) continue;
    largest = std::max(largest, memory.memoryHeaps[memory.memoryTypes[i].heapIndex].size);
  }
  return largest;
}

// Where a buffer lives: the flags it must have, those it should have and those it should
// not (device-local buffers avoid HOST_VISIBLE so that a ReBAR device gives plain VRAM;
// host buffers avoid DEVICE_LOCAL so that they are system memory across the bus).
struct Placement {
  VkMemoryPropertyFlags required = 0;
  VkMemoryPropertyFlags preferred = 0;
  VkMemoryPropertyFlags avoided = 0;
};

constexpr Placement kDeviceLocal{VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT};
constexpr Placement kHostUpload{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 0,
                                VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT};
constexpr Placement kHostDownload{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT,
                                  VK_MEMORY_PROPERTY_HOST_CACHED_BIT, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT};

std::optional<std::uint32_t> memory_type(const VkPhysicalDeviceMemoryProperties& memory, std::uint32_t type_bits,
                                         const Placement& placement) {
  std::optional<std::uint32_t> best;
  int best_score = -1;
  for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    const VkMemoryPropertyFlags flags = memory.memoryTypes[i].propertyFlags;
    if ((type_bits & (1u << i)) == 0 || (flags & placement.required) != placement.required) continue;
    const int score = 2 * ((flags & placement.preferred) == placement.preferred) + ((flags & placement.avoided) == 0);
    if (score > best_score) {
      best = i;
      best_score = score;
    }
  }
  return best;
}

// The devices of one instance, with what the measurements need of each.
struct Device {
  gpu::DeviceCandidate candidate;
  VkPhysicalDeviceProperties properties{};
  VkPhysicalDeviceMaintenance3Properties maintenance3{};
  VkPhysicalDeviceMemoryProperties memory{};
};

Device describe(const gpu::DeviceCandidate& candidate) {
  Device d{candidate, {}, {}, {}};
  d.maintenance3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  VkPhysicalDeviceProperties2 properties{};
  properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  properties.pNext = &d.maintenance3;
  vkGetPhysicalDeviceProperties2(candidate.device, &properties);
  d.properties = properties.properties;
  vkGetPhysicalDeviceMemoryProperties(candidate.device, &d.memory);
  return d;
}

void print_heaps_and_limits(const Device& d) {
  const gpu::DeviceReport& r = d.candidate.report;
  std::printf("device %u: %s (%s), Vulkan %s%s%s%s\n", r.index, r.name.c_str(), r.type.c_str(), r.api_version.c_str(),
              r.driver.empty() ? "" : ", ", r.driver.c_str(), r.usable ? "" : (", passed over: " + r.reason).c_str());
  for (std::uint32_t h = 0; h < d.memory.memoryHeapCount; ++h) {
    const VkMemoryHeap& heap = d.memory.memoryHeaps[h];
    std::printf("  heap %u: %s%s\n", h, gib(heap.size).c_str(),
                (heap.flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) ? " DEVICE_LOCAL" : "");
  }
  for (std::uint32_t t = 0; t < d.memory.memoryTypeCount; ++t) {
    const VkMemoryType& type = d.memory.memoryTypes[t];
    std::printf("  memory type %u: heap %u, %s\n", t, type.heapIndex, memory_flags(type.propertyFlags).c_str());
  }
  const VkDeviceSize window = host_visible_device_heap(d.memory);
  if (d.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU) {
    std::printf("  resizable BAR: not applicable (a CPU device: its memory is the host's)\n");
  } else if (window > kBarWindow) {
    std::printf("  resizable BAR: yes (a DEVICE_LOCAL|HOST_VISIBLE heap of %s)\n", gib(window).c_str());
  } else if (window > 0) {
    std::printf("  resizable BAR: no (the host sees %s of device-local memory)\n", gib(window).c_str());
  } else {
    std::printf("  resizable BAR: no (no device-local memory the host can map)\n");
  }
  const VkPhysicalDeviceLimits& l = d.properties.limits;
  std::printf("  maxComputeWorkGroupCount: %u x %u x %u\n", l.maxComputeWorkGroupCount[0],
              l.maxComputeWorkGroupCount[1], l.maxComputeWorkGroupCount[2]);
  std::printf("  maxComputeWorkGroupSize: %u x %u x %u, maxComputeWorkGroupInvocations: %u\n",
              l.maxComputeWorkGroupSize[0], l.maxComputeWorkGroupSize[1], l.maxComputeWorkGroupSize[2],
              l.maxComputeWorkGroupInvocations);
  std::printf("  maxStorageBufferRange: %u (%s)\n", l.maxStorageBufferRange, gib(l.maxStorageBufferRange).c_str());
  std::printf("  maxMemoryAllocationSize: %llu (%s)\n",
              static_cast<unsigned long long>(d.maintenance3.maxMemoryAllocationSize),
              gib(d.maintenance3.maxMemoryAllocationSize).c_str());
  std::printf("  maxUniformBufferRange: %u, maxPushConstantsSize: %u, maxTexelBufferElements: %u\n",
              l.maxUniformBufferRange, l.maxPushConstantsSize, l.maxTexelBufferElements);
  std::printf("  timestampPeriod: %g ns, timestampComputeAndGraphics: %s\n", static_cast<double>(l.timestampPeriod),
              l.timestampComputeAndGraphics ? "yes" : "no");
}

// A buffer bound to memory of one placement, mapped where the memory is host-visible.
class Buffer {
 public:
  Buffer(const gpu::ComputeDevice& device, const Device& d, VkDeviceSize bytes, const Placement& placement)
      : device_(device.handle()) {
    VkBufferCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
    info.size = bytes;
    info.usage =
        VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(vkCreateBuffer(device_, &info, nullptr, &buffer_), "vkCreateBuffer");
    VkMemoryRequirements requirements;
    vkGetBufferMemoryRequirements(device_, buffer_, &requirements);
    const std::optional<std::uint32_t> type = memory_type(d.memory, requirements.memoryTypeBits, placement);
    if (!type) {
      release();
      throw gpu::VulkanError("Vulkan: no memory type with " + memory_flags(placement.required));
    }
    type_ = *type;
    VkMemoryAllocateInfo allocate{};
    allocate.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    allocate.allocationSize = requirements.size;
    allocate.memoryTypeIndex = type_;
    try {
      check(vkAllocateMemory(device_, &allocate, nullptr, &memory_), "vkAllocateMemory " + gib(bytes));
      check(vkBindBufferMemory(device_, buffer_, memory_, 0), "vkBindBufferMemory");
      if (d.memory.memoryTypes[type_].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
        check(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &data_), "vkMapMemory");
      }
    } catch (...) {
      release();
      throw;
    }
  }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() { release(); }

  VkBuffer handle() const { return buffer_; }
  std::uint32_t type() const { return type_; }
  void* data() const { return data_; }

 private:
  void release() {
    if (buffer_ != VK_NULL_HANDLE) vkDestroyBuffer(device_, buffer_, nullptr);
    if (memory_ != VK_NULL_HANDLE) vkFreeMemory(device_, memory_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    memory_ = VK_NULL_HANDLE;
  }
  VkDevice device_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  std::uint32_t type_ = 0;
  void* data_ = nullptr;
};

struct Options {
  std::optional<std::string> device;
  std::size_t points = 32'000'000;
  std::size_t copy_mib = 256;
  int repeats = 5;
  std::string summary;
};

// What --summary writes: key=value lines, of the first device measured.
struct Summary {
  std::vector<std::pair<std::string, std::string>> entries;
  void add(const std::string& key, double value) {
    char text[64];
    std::snprintf(text, sizeof(text), "%.6g", value);
    entries.emplace_back(key, text);
  }
  void add(const std::string& key, const std::string& value) { entries.emplace_back(key, value); }
};

// One measurement's line; `memory`: the memory types, from -> to.
void print_rate(const char* what, double seconds, double bytes, double points, const std::string& memory) {
  std::printf("  %-36s %10.3f ms %8.2f GB/s", what, seconds * 1e3, bytes / seconds / 1e9);
  if (points > 0) std::printf(" %9.1fM points/s", points / seconds / 1e6);
  std::printf("  (memory types %s)\n", memory.c_str());
}

// The one-matrix floor of gpu/transform_floor.hpp on `d` in `placement`: its line, and the
// summary's `key`_points_per_second and `key`_bytes_per_second for the first device.
void measure_floor(const Device& d, const Options& options, gpu::FloorPlacement placement, const char* key,
                   Summary& summary, bool first) {
  const std::string what = std::string("floor, ") + gpu::floor_placement_name(placement);
  gpu::Result<gpu::FloorTiming> timed =
      gpu::time_transform_floor(std::to_string(d.candidate.report.index), options.points, options.repeats, placement);
  if (!timed) {
    std::printf("device %u: %s:\n  %-36s failed: %s\n", d.candidate.report.index, d.candidate.report.name.c_str(),
                what.c_str(), timed.reason().c_str());
    return;
  }
  const gpu::FloorTiming& t = timed.value();
  std::printf("device %u: %s: %zu points (%s a buffer), best of %d\n", d.candidate.report.index,
              d.candidate.report.name.c_str(), t.points, gib(3 * sizeof(float) * t.points).c_str(), options.repeats);
  const auto local = [](bool device_local) { return device_local ? "device-local" : "host"; };
  print_rate(what.c_str(), t.seconds, t.bytes_per_second * t.seconds, static_cast<double>(t.points),
             std::to_string(t.rest_type) + " -> " + std::to_string(t.result_type) + ", " + local(t.rest_device_local) +
                 " -> " + local(t.result_device_local));
  if (first) {
    summary.add(std::string(key) + "_points_per_second", t.points_per_second);
    summary.add(std::string(key) + "_bytes_per_second", t.bytes_per_second);
    if (placement == gpu::FloorPlacement::DeviceLocal) summary.add("floor_points", static_cast<double>(t.points));
  }
}

void measure_copies(const Device& d, const Options& options, Summary& summary, bool first) {
  const VkDeviceSize bytes = std::min<VkDeviceSize>(options.copy_mib * kMiB, d.maintenance3.maxMemoryAllocationSize);
  std::printf("device %u: %s: vkCmdCopyBuffer of %s, best of %d\n", d.candidate.report.index,
              d.candidate.report.name.c_str(), gib(bytes).c_str(), options.repeats);
  const gpu::ComputeDevice device(d.candidate);
  const auto one = [&](const char* what, const char* key, const Placement& from, const Placement& to, double counted) {
    try {
      Buffer source(device, d, bytes, from), target(device, d, bytes, to);
      if (source.data() != nullptr) std::memset(source.data(), 0x5a, bytes);
      gpu::CommandTimer timer(device);
      const double seconds = timer.time(options.repeats, [&](VkCommandBuffer commands) {
        gpu::copy_buffer(commands, source.handle(), target.handle(), bytes);
      });
      print_rate(what, seconds, counted * static_cast<double>(bytes), 0,
                 std::to_string(source.type()) + " -> " + std::to_string(target.type()));
      if (first) summary.add(std::string(key) + "_bytes_per_second", counted * static_cast<double>(bytes) / seconds);
    } catch (const gpu::VulkanError& error) {
      std::printf("  %-36s failed: %s\n", what, error.what());
    }
  };
  one("host -> device", "copy_host_to_device", kHostUpload, kDeviceLocal, 1.0);
  one("device -> host", "copy_device_to_host", kDeviceLocal, kHostDownload, 1.0);
  one("device -> device (read + write)", "copy_device_to_device", kDeviceLocal, kDeviceLocal, 2.0);
}

int run(const Options& options) {
  gpu::Result<gpu::VulkanInstance> instance = gpu::VulkanInstance::create(false);
  if (!instance) {
    std::fprintf(stderr, "gpu_device_report: no Vulkan instance: %s\n", instance.reason().c_str());
    return 1;
  }
  std::vector<Device> devices;
  for (const gpu::DeviceCandidate& candidate : gpu::rank_devices(instance.value().handle())) {
    devices.push_back(describe(candidate));
  }
  std::vector<const Device*> measured;
  if (options.device) {
    std::vector<gpu::DeviceCandidate> ranked;
    for (const Device& d : devices) ranked.push_back(d.candidate);
    gpu::Result<gpu::DeviceCandidate> chosen = gpu::choose_device(ranked, options.device);
    if (!chosen) {
      std::fprintf(stderr, "gpu_device_report: %s\n", chosen.reason().c_str());
      return 1;
    }
    for (const Device& d : devices) {
      if (d.candidate.report.index == chosen.value().report.index) measured.push_back(&d);
    }
  } else {
    for (const Device& d : devices) {
      if (d.candidate.report.usable) measured.push_back(&d);
    }
  }

  Summary summary;
  std::printf("== Vulkan devices: heaps, memory types and limits\n");
  if (devices.empty()) std::printf("no Vulkan device\n");
  for (const Device& d : devices) print_heaps_and_limits(d);
  if (!measured.empty()) {
    const Device& d = *measured.front();
    summary.add("device", d.candidate.report.name);
    const VkDeviceSize window = host_visible_device_heap(d.memory);
    const bool cpu = d.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
    summary.add("resizable_bar", cpu ? "not applicable" : window > kBarWindow ? "yes" : "no");
  }
  // The floor of gpu/transform_floor.hpp (transform_points.comp, timestamps around the
  // dispatch alone): first with both buffers in device-local memory, then in host memory.
  std::printf("\n== The one-matrix floor on device-local memory\n");
  for (const Device* d : measured) {
    measure_floor(*d, options, gpu::FloorPlacement::DeviceLocal, "floor_device", summary, d == measured.front());
  }
  std::printf("\n== The one-matrix floor across PCIe (host memory)\n");
  for (const Device* d : measured) {
    measure_floor(*d, options, gpu::FloorPlacement::Host, "floor_host", summary, d == measured.front());
  }
  std::printf("\n== Copies host <-> device\n");
  for (const Device* d : measured) measure_copies(*d, options, summary, d == measured.front());
  std::fflush(stdout);

  if (!options.summary.empty()) {
    std::ofstream file(options.summary);
    for (const auto& [key, value] : summary.entries) file << key << '=' << value << '\n';
    if (!file) {
      std::fprintf(stderr, "gpu_device_report: %s: cannot write\n", options.summary.c_str());
      return 1;
    }
  }
  return measured.empty() ? 1 : 0;
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  probedeform::Options options;
  CLI::App app{"Heaps, limits, the one-matrix floor and copy rates of each Vulkan device"};
  app.add_option("--device", options.device, "Measure only this device: index or part of the name");
  app.add_option("--points", options.points, "Points of the floor's dispatch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--copy-mib", options.copy_mib, "MiB per copy")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--repeats", options.repeats, "Timed runs (the best is reported)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--summary", options.summary, "Write key=value lines of the first device measured here");
  CLI11_PARSE(app, argc, argv);
  try {
    return probedeform::run(options);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "gpu_device_report: %s\n", error.what());
    return 1;
  }
}
