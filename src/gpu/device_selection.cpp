#include "gpu/device_selection.hpp"

#include <algorithm>
#include <cctype>
#include <string_view>

#include "gpu/queue_families.hpp"
#include "gpu/vulkan_instance.hpp"

namespace probedeform::gpu {

namespace {

int type_rank(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return 3;
    default:
      return 4;
  }
}

std::string type_name(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return "CPU";
    default:
      return "other";
  }
}

std::string version_text(std::uint32_t version) {
  return std::to_string(VK_API_VERSION_MAJOR(version)) + "." + std::to_string(VK_API_VERSION_MINOR(version)) + "." +
         std::to_string(VK_API_VERSION_PATCH(version));
}

// The queue family that runs the deformer's compute shaders (queue_families.hpp).
std::optional<std::uint32_t> compute_queue_family(VkPhysicalDevice device) {
  std::uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
  return choose_queue_families(families).compute;
}

std::string driver_text(VkPhysicalDevice device, std::uint32_t api_version) {
  if (api_version < VK_API_VERSION_1_2) return {};
  VkPhysicalDeviceDriverProperties driver{};
  driver.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
  VkPhysicalDeviceProperties2 properties{};
  properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  properties.pNext = &driver;
  vkGetPhysicalDeviceProperties2(device, &properties);
  std::string text = driver.driverName;
  if (driver.driverInfo[0] != '\0') text += std::string(" ") + driver.driverInfo;
  return text;
}

std::string lower(std::string_view text) {
  std::string result(text);
  for (char& c : result) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return result;
}

bool is_index(std::string_view text) {
  return !text.empty() && text.size() < 10 &&
         std::all_of(text.begin(), text.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
}

// "0 llvmpipe (LLVM 15.0.6, 256 bits), 1 ..." for messages.
std::string device_names(std::span<const DeviceCandidate> ranked) {
  if (ranked.empty()) return "none";
  std::string names;
  for (const DeviceCandidate& candidate : ranked) {
    if (!names.empty()) names += ", ";
    names += std::to_string(candidate.report.index) + " " + candidate.report.name;
  }
  return names;
}

}  // namespace

std::vector<DeviceCandidate> rank_devices(VkInstance instance) {
  std::uint32_t count = 0;
  vkEnumeratePhysicalDevices(instance, &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  vkEnumeratePhysicalDevices(instance, &count, devices.data());

  std::vector<DeviceCandidate> ranked;
  std::vector<int> ranks;
  for (std::uint32_t i = 0; i < count; ++i) {
    VkPhysicalDeviceProperties properties;
    vkGetPhysicalDeviceProperties(devices[i], &properties);
    DeviceCandidate candidate;
    candidate.device = devices[i];
    candidate.report.index = i;
    candidate.report.name = properties.deviceName;
    candidate.report.type = type_name(properties.deviceType);
    candidate.report.api_version = version_text(properties.apiVersion);
    candidate.report.driver = driver_text(devices[i], properties.apiVersion);
    const std::optional<std::uint32_t> family = compute_queue_family(devices[i]);
    if (properties.apiVersion < VK_API_VERSION_1_1) {
      candidate.report.reason = "Vulkan " + candidate.report.api_version + " only; 1.1 is needed";
    } else if (!family) {
      candidate.report.reason = "no queue family can run compute shaders";
    } else {
      candidate.queue_family = *family;
      candidate.report.usable = true;
    }
    ranked.push_back(candidate);
    ranks.push_back(type_rank(properties.deviceType));
  }
  std::vector<std::size_t> order(ranked.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (ranked[a].report.usable != ranked[b].report.usable) return ranked[a].report.usable;
    return ranks[a] < ranks[b];
  });
  std::vector<DeviceCandidate> sorted;
  for (std::size_t i : order) sorted.push_back(ranked[i]);
  return sorted;
}

Result<DeviceCandidate> choose_device(std::span<const DeviceCandidate> ranked,
                                      const std::optional<std::string>& wanted) {
  using R = Result<DeviceCandidate>;
  if (!wanted) {
    if (!ranked.empty() && ranked.front().report.usable) return R(ranked.front());
    if (ranked.empty()) return R::failure("no Vulkan device");
    return R::failure("no usable Vulkan device (" + ranked.front().report.name + ": " + ranked.front().report.reason +
                      ")");
  }
  const std::string subject = "--device " + *wanted;
  const auto usable_or_reason = [&](const DeviceCandidate& candidate) {
    if (candidate.report.usable) return R(candidate);
    return R::failure(subject + ": " + candidate.report.name + " cannot be used: " + candidate.report.reason);
  };
  if (is_index(*wanted)) {
    const auto index = static_cast<std::uint32_t>(std::stoul(*wanted));
    for (const DeviceCandidate& candidate : ranked) {
      if (candidate.report.index == index) return usable_or_reason(candidate);
    }
    return R::failure(subject + ": no device has that index (devices: " + device_names(ranked) + ")");
  }
  const std::string part = lower(*wanted);
  const DeviceCandidate* unusable = nullptr;
  for (const DeviceCandidate& candidate : ranked) {
    if (lower(candidate.report.name).find(part) == std::string::npos) continue;
    if (candidate.report.usable) return R(candidate);
    if (unusable == nullptr) unusable = &candidate;
  }
  if (unusable != nullptr) return usable_or_reason(*unusable);
  return R::failure(subject + ": no device name contains it (devices: " + device_names(ranked) + ")");
}

DeviceList list_devices() {
  Result<VulkanInstance> instance = VulkanInstance::create(false);
  if (!instance) return {{}, instance.reason()};
  DeviceList list;
  for (const DeviceCandidate& candidate : rank_devices(instance.value().handle())) {
    list.devices.push_back(candidate.report);
  }
  return list;
}

}  // namespace probedeform::gpu
