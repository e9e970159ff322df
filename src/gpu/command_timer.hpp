#pragma once
// Device time of recorded work, for the measurements (gpu/transform_floor.hpp,
// bench/gpu_device_report.cpp): a command buffer, two timestamps around what it records, and
// a fence. `time` submits it `repeats` times after one untimed run and returns the best
// seconds between the stamps (the host's wall time of submit and wait where the queue has no
// timestamps); `run_once` records something else and runs it once, untimed.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>

#include <vulkan/vulkan.h>

#include "gpu/compute_device.hpp"
#include "gpu/vulkan_error.hpp"

namespace probedeform::gpu {

class CommandTimer {
 public:
  explicit CommandTimer(const ComputeDevice& device) : device_(device) {
    const VkDevice handle = device.handle();
    VkCommandPoolCreateInfo pool{};
    pool.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pool.queueFamilyIndex = device.queue_family();
    check(vkCreateCommandPool(handle, &pool, nullptr, &pool_), "vkCreateCommandPool");
    try {
      VkCommandBufferAllocateInfo buffer{};
      buffer.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
      buffer.commandPool = pool_;
      buffer.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
      buffer.commandBufferCount = 1;
      check(vkAllocateCommandBuffers(handle, &buffer, &commands_), "vkAllocateCommandBuffers");
      if (device.timestamp_bits() > 0) {
        VkQueryPoolCreateInfo queries{};
        queries.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
        queries.queryType = VK_QUERY_TYPE_TIMESTAMP;
        queries.queryCount = 2;
        check(vkCreateQueryPool(handle, &queries, nullptr, &queries_), "vkCreateQueryPool");
      }
      VkFenceCreateInfo fence{};
      fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
      check(vkCreateFence(handle, &fence, nullptr, &fence_), "vkCreateFence");
    } catch (...) {
      release();
      throw;
    }
  }
  CommandTimer(const CommandTimer&) = delete;
  CommandTimer& operator=(const CommandTimer&) = delete;
  ~CommandTimer() { release(); }

  template <class Record>
  double time(int repeats, Record record) {
    begin(0);
    if (queries_ != VK_NULL_HANDLE) {
      vkCmdResetQueryPool(commands_, queries_, 0, 2);
      vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, 0);
    }
    record(commands_);
    if (queries_ != VK_NULL_HANDLE) {
      vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 1);
    }
    check(vkEndCommandBuffer(commands_), "vkEndCommandBuffer");
    const std::uint32_t bits = device_.timestamp_bits();
    const std::uint64_t mask = bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
    double best = 1e300;
    for (int r = 0; r <= std::max(1, repeats); ++r) {  // r = 0: the untimed first run
      double seconds = submit_and_wait();
      if (queries_ != VK_NULL_HANDLE) {
        std::array<std::uint64_t, 2> ticks{};
        check(vkGetQueryPoolResults(device_.handle(), queries_, 0, 2, sizeof(ticks), ticks.data(),
                                    sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
              "vkGetQueryPoolResults");
        seconds = static_cast<double>(((ticks[1] & mask) - (ticks[0] & mask)) & mask) *
                  device_.limits().timestampPeriod * 1e-9;
      }
      if (r > 0) best = std::min(best, seconds);
    }
    return best;
  }

  template <class Record>
  void run_once(Record record) {
    begin(VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT);
    record(commands_);
    check(vkEndCommandBuffer(commands_), "vkEndCommandBuffer");
    (void)submit_and_wait();
  }

 private:
  void begin(VkCommandBufferUsageFlags flags) {
    check(vkResetCommandBuffer(commands_, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo info{};
    info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    info.flags = flags;
    check(vkBeginCommandBuffer(commands_, &info), "vkBeginCommandBuffer");
  }

  double submit_and_wait() {
    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands_;
    const auto start = std::chrono::steady_clock::now();
    check(vkQueueSubmit(device_.queue(), 1, &submit, fence_), "vkQueueSubmit");
    check(vkWaitForFences(device_.handle(), 1, &fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    check(vkResetFences(device_.handle(), 1, &fence_), "vkResetFences");
    return seconds;
  }

  void release() {
    const VkDevice handle = device_.handle();
    vkDeviceWaitIdle(handle);
    if (fence_ != VK_NULL_HANDLE) vkDestroyFence(handle, fence_, nullptr);
    if (queries_ != VK_NULL_HANDLE) vkDestroyQueryPool(handle, queries_, nullptr);
    if (pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(handle, pool_, nullptr);  // and its command buffer
    fence_ = VK_NULL_HANDLE;
    queries_ = VK_NULL_HANDLE;
    pool_ = VK_NULL_HANDLE;
  }

  const ComputeDevice& device_;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer commands_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
};

}  // namespace probedeform::gpu
