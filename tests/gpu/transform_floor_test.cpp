// The one-matrix floor (src/gpu/transform_floor.hpp) in both placements: the chunk is
// transformed (the call checks the device's results itself), timed, and its buffers are in
// the memory each placement names, as the deformer's memory roles choose it.
#include "gpu/transform_floor.hpp"

#include <cstdint>
#include <optional>
#include <string>

#include <gtest/gtest.h>
#include <vulkan/vulkan.h>

#include "gpu/device_list.hpp"
#include "gpu/device_selection.hpp"
#include "gpu/vulkan_instance.hpp"

namespace probedeform {
namespace {

bool have_device() {
  for (const gpu::DeviceReport& device : gpu::list_devices().devices) {
    if (device.usable) return true;
  }
  return false;
}

// Whether the preferred device has host-visible memory outside its own heaps (a discrete
// GPU's system memory; none where the device's memory is the host's).
bool has_host_memory_of_its_own() {
  gpu::Result<gpu::VulkanInstance> instance = gpu::VulkanInstance::create(false);
  if (!instance) return false;
  gpu::Result<gpu::DeviceCandidate> chosen =
      gpu::choose_device(gpu::rank_devices(instance.value().handle()), std::nullopt);
  if (!chosen) return false;
  VkPhysicalDeviceMemoryProperties memory{};
  vkGetPhysicalDeviceMemoryProperties(chosen.value().device, &memory);
  for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    const VkMemoryPropertyFlags flags = memory.memoryTypes[i].propertyFlags;
    if ((flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) != 0 && (flags & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT) == 0) {
      return true;
    }
  }
  return false;
}

TEST(TransformFloor, BothPlacementsTransformTheChunkAndSayWhereItLay) {
  if (!have_device()) GTEST_SKIP() << "no Vulkan device on this machine";
  // An odd count: the last workgroup is partly empty, and the check samples its end too.
  constexpr std::size_t kPoints = 20'011;
  for (const gpu::FloorPlacement placement : {gpu::FloorPlacement::DeviceLocal, gpu::FloorPlacement::Host}) {
    SCOPED_TRACE(gpu::floor_placement_name(placement));
    gpu::Result<gpu::FloorTiming> timed = gpu::time_transform_floor(std::nullopt, kPoints, 2, placement);
    ASSERT_TRUE(timed) << timed.reason();
    const gpu::FloorTiming& t = timed.value();
    EXPECT_EQ(t.points, kPoints);
    EXPECT_GT(t.seconds, 0.0);
    EXPECT_DOUBLE_EQ(t.points_per_second, static_cast<double>(kPoints) / t.seconds);
    EXPECT_DOUBLE_EQ(t.bytes_per_second, 24.0 * t.points_per_second);  // a float3 read, a float3 written
    if (placement == gpu::FloorPlacement::DeviceLocal) {
      EXPECT_TRUE(t.rest_device_local && t.result_device_local);
    } else {
      // Across the bus wherever the device has memory of its own beside the host's.
      const bool host = has_host_memory_of_its_own();
      EXPECT_EQ(t.rest_device_local, !host);
      EXPECT_EQ(t.result_device_local, !host);
    }
  }
}

TEST(TransformFloor, NamesTheDeviceItCannotFind) {
  if (!have_device()) GTEST_SKIP() << "no Vulkan device on this machine";
  gpu::Result<gpu::FloorTiming> timed =
      gpu::time_transform_floor(std::string("no such device"), 1000, 1, gpu::FloorPlacement::Host);
  ASSERT_FALSE(timed);
  EXPECT_NE(timed.reason().find("no such device"), std::string::npos) << timed.reason();
}

}  // namespace
}  // namespace probedeform
