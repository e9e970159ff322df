// The deform pipelines' choices that need no device (src/gpu/deform_pipeline.hpp,
// src/gpu/frame_read.hpp): each binding's descriptor type, where the records are read on
// which kind of device, and the uniform block's size from the device's limits.
#include "gpu/deform_pipeline.hpp"

#include <cstdint>
#include <limits>
#include <optional>

#include <gtest/gtest.h>

#include "gpu/frame_read.hpp"

namespace probedeform {
namespace {

using gpu::FrameRead;

// The bindings as shaders/deform_layout.h numbers them (that header is the gpu library's
// private one): 0-5 storage buffers (5 the frame), 6-7 the frame's texel views, 8 the frame
// as a uniform block. A wrong type is a pipeline the driver rejects or a descriptor write
// that validation flags; on lavapipe it can pass unseen, hence this list.
TEST(DeformPipeline, EachBindingHasItsDescriptorType) {
  for (std::uint32_t binding = 0; binding < 6; ++binding) {
    EXPECT_EQ(gpu::descriptor_type(binding), VK_DESCRIPTOR_TYPE_STORAGE_BUFFER) << "binding " << binding;
  }
  EXPECT_EQ(gpu::descriptor_type(6), VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER);
  EXPECT_EQ(gpu::descriptor_type(7), VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER);
  EXPECT_EQ(gpu::descriptor_type(8), VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER);
}

// PROBEDEFORM_GPU_PROBE_RECORDS's values, spelt exactly: anything else is refused (the
// deformer then says so, naming the variable), not taken for the default.
TEST(DeformPipeline, FrameReadParsesItsThreeWords) {
  EXPECT_EQ(gpu::parse_frame_read("uniform"), FrameRead::Uniform);
  EXPECT_EQ(gpu::parse_frame_read("storage"), FrameRead::Storage);
  EXPECT_EQ(gpu::parse_frame_read("auto"), FrameRead::Auto);
  for (const char* text : {"", "Uniform", "1", "uniform ", "texel"}) {
    EXPECT_EQ(gpu::parse_frame_read(text), std::nullopt) << "'" << text << "'";
  }
}

// Auto: the uniform block on a GPU of any kind (its constant cache) for every pass; on a
// CPU device (lavapipe) for the loop only, whose storage-buffer reads go lane by lane there,
// while its straight-line passes read the storage buffer a little faster. A forced choice
// holds on every kind, for both.
TEST(DeformPipeline, AutoReadsTheUniformBlockOnGpusAndInTheLoopOnCpus) {
  for (const bool straight_line : {true, false}) {
    for (const VkPhysicalDeviceType gpu_type :
         {VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU,
          VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU, VK_PHYSICAL_DEVICE_TYPE_OTHER}) {
      EXPECT_TRUE(gpu::reads_uniform_frame(FrameRead::Auto, gpu_type, straight_line)) << gpu_type;
      EXPECT_FALSE(gpu::reads_uniform_frame(FrameRead::Storage, gpu_type, straight_line)) << gpu_type;
    }
    EXPECT_TRUE(gpu::reads_uniform_frame(FrameRead::Uniform, VK_PHYSICAL_DEVICE_TYPE_CPU, straight_line));
    EXPECT_FALSE(gpu::reads_uniform_frame(FrameRead::Storage, VK_PHYSICAL_DEVICE_TYPE_CPU, straight_line));
  }
  EXPECT_FALSE(gpu::reads_uniform_frame(FrameRead::Auto, VK_PHYSICAL_DEVICE_TYPE_CPU, true));
  EXPECT_TRUE(gpu::reads_uniform_frame(FrameRead::Auto, VK_PHYSICAL_DEVICE_TYPE_CPU, false));
}

// The block is the device's maxUniformBufferRange in whole vec4s, at most 64 KiB (NVIDIA's
// constant cache; AMD reports 4 GiB, which no array in a shader should declare).
TEST(DeformPipeline, UniformBlockIsTheDevicesRangeInVec4sAtMost64KiB) {
  VkPhysicalDeviceLimits limits{};
  const auto bytes_for = [&](std::uint32_t range) {
    limits.maxUniformBufferRange = range;
    return gpu::uniform_frame_bytes(limits);
  };
  EXPECT_EQ(bytes_for(16384), 16384u);  // Vulkan's least
  EXPECT_EQ(bytes_for(65536), 65536u);  // NVIDIA, lavapipe
  EXPECT_EQ(bytes_for(20002), 20000u);  // whole vec4s
  EXPECT_EQ(bytes_for(std::numeric_limits<std::uint32_t>::max()), 65536u);
}

}  // namespace
}  // namespace probedeform
