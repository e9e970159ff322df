// The queue families the deformer takes (src/gpu/queue_families.hpp), over lists of family
// properties as drivers report them: no device needed, and none here has a transfer family
// (lavapipe has one universal family).
#include "gpu/queue_families.hpp"

#include <cstdint>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

namespace probedeform {
namespace {

constexpr VkQueueFlags kUniversal = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT | VK_QUEUE_TRANSFER_BIT;
constexpr VkQueueFlags kComputeOnly = VK_QUEUE_COMPUTE_BIT | VK_QUEUE_TRANSFER_BIT;
constexpr VkQueueFlags kTransferOnly = VK_QUEUE_TRANSFER_BIT;
constexpr VkQueueFlags kVideoDecode = 0x20;  // VK_QUEUE_VIDEO_DECODE_BIT_KHR, in newer headers only

VkQueueFamilyProperties family(VkQueueFlags flags, std::uint32_t queues = 1) {
  VkQueueFamilyProperties properties{};
  properties.queueFlags = flags;
  properties.queueCount = queues;
  return properties;
}

gpu::QueueFamilies choose(const std::vector<VkQueueFamilyProperties>& families) {
  return gpu::choose_queue_families(families);
}

// One universal family (lavapipe, many integrated GPUs): compute there, no transfer family,
// so the copies stay in the compute queue's command buffers.
TEST(QueueFamilies, OneUniversalFamilyHasNoTransferFamily) {
  const gpu::QueueFamilies chosen = choose({family(kUniversal)});
  EXPECT_EQ(chosen.compute, 0u);
  EXPECT_EQ(chosen.transfer, std::nullopt);
}

// A discrete GPU's list (NVIDIA: universal, transfer-only, compute-only, then video): the
// first compute family, and the transfer-only one, whatever the order.
TEST(QueueFamilies, TransferOnlyFamilyIsTakenBesideTheComputeFamily) {
  const gpu::QueueFamilies nvidia = choose({family(kUniversal, 16), family(kTransferOnly, 2), family(kComputeOnly, 8),
                                            family(kVideoDecode | VK_QUEUE_TRANSFER_BIT)});
  EXPECT_EQ(nvidia.compute, 0u);
  EXPECT_EQ(nvidia.transfer, 1u);
  const gpu::QueueFamilies reversed = choose({family(kTransferOnly), family(kComputeOnly)});
  EXPECT_EQ(reversed.compute, 1u);
  EXPECT_EQ(reversed.transfer, 0u);
}

// A compute-only family copies too, but on the compute engine: not a transfer family; nor
// is a family that states TRANSFER beside GRAPHICS. A family of no queues is none at all.
TEST(QueueFamilies, OnlyAFamilyThatDoesNothingButCopyIsATransferFamily) {
  const gpu::QueueFamilies compute_only = choose({family(kComputeOnly), family(kComputeOnly)});
  EXPECT_EQ(compute_only.compute, 0u);
  EXPECT_EQ(compute_only.transfer, std::nullopt);
  const gpu::QueueFamilies graphics =
      choose({family(VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_TRANSFER_BIT), family(kUniversal)});
  EXPECT_EQ(graphics.compute, 1u);
  EXPECT_EQ(graphics.transfer, std::nullopt);
  const gpu::QueueFamilies empty = choose({family(kTransferOnly, 0), family(kComputeOnly, 0), family(kUniversal)});
  EXPECT_EQ(empty.compute, 2u);
  EXPECT_EQ(empty.transfer, std::nullopt);
  EXPECT_EQ(choose({}).compute, std::nullopt);
  EXPECT_EQ(choose({family(kTransferOnly)}).compute, std::nullopt);
}

}  // namespace
}  // namespace probedeform
