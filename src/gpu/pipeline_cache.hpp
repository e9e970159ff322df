#pragma once
// The compiled pipelines of one device and shader, kept on disk between runs, so that a run
// which takes the pipeline of an earlier run's rig shape does not compile it again (on a
// GPU driver with a real pipeline cache; Mesa 22.3's lavapipe keeps nothing in one, its
// data is the 32-byte header alone).
//
// The folder: PROBEDEFORM_CACHE_DIR, else $XDG_CACHE_HOME/probedeform, else
// $HOME/.cache/probedeform; none (no cache) where none of them is set. One file per device,
// driver version and shader, named after all of them, so that two GPUs or two builds keep
// their own. The file is our header (the same identity, the payload's size and checksum),
// then the driver's data, whose VkPipelineCacheHeaderVersionOne must name this device: a
// file that fails any check (foreign, corrupt, truncated) is ignored, never given to the
// driver, and written again once a pipeline is compiled. Writes are atomic
// (util/atomic_file.hpp); a folder that cannot be made or written is no error: the cache
// says why in its status, once, and the run compiles as it would without one.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "gpu/pipeline_cache_status.hpp"

namespace probedeform::gpu {

// What a cache file must match: the device, its driver, and the shader's SPIR-V.
struct PipelineCacheIdentity {
  std::uint32_t vendor_id = 0;
  std::uint32_t device_id = 0;
  std::uint32_t driver_version = 0;
  std::array<std::uint8_t, VK_UUID_SIZE> cache_uuid{};
  std::uint64_t shader_hash = 0;
};

// The identity of `properties`' device running the SPIR-V `shader`.
PipelineCacheIdentity pipeline_cache_identity(const VkPhysicalDeviceProperties& properties,
                                              std::span<const std::uint32_t> shader);

// The folder the environment names (see above), or none.
std::optional<std::filesystem::path> pipeline_cache_folder();

// The file of `identity` in `folder`.
std::filesystem::path pipeline_cache_file(const std::filesystem::path& folder, const PipelineCacheIdentity& identity);

// The driver's data in `file_bytes` (a whole cache file), or the reason it cannot be
// trusted for `identity`.
struct CachePayload {
  std::span<const std::byte> data;  // into file_bytes; empty where rejected
  std::string rejected;             // empty where accepted
};
CachePayload check_pipeline_cache_file(std::span<const std::byte> file_bytes, const PipelineCacheIdentity& identity);

// A whole cache file holding `driver_data` for `identity`.
std::vector<std::byte> pipeline_cache_file_bytes(std::span<const std::byte> driver_data,
                                                 const PipelineCacheIdentity& identity);

class PipelineCache {
 public:
  // Reads the file of `identity` in `folder` (none: an in-memory cache only). Throws
  // VulkanError only where vkCreatePipelineCache fails without initial data.
  PipelineCache(VkDevice device, const PipelineCacheIdentity& identity,
                const std::optional<std::filesystem::path>& folder);
  PipelineCache(const PipelineCache&) = delete;
  PipelineCache& operator=(const PipelineCache&) = delete;
  ~PipelineCache();

  VkPipelineCache handle() const { return cache_; }
  const PipelineCacheStatus& status() const { return status_; }

  // Writes the driver's data to the file, after a pipeline was compiled into the cache. A
  // failure is kept in status().note, and later saves are not tried.
  void save();

 private:
  VkDevice device_;
  VkPipelineCache cache_ = VK_NULL_HANDLE;
  PipelineCacheIdentity identity_;
  PipelineCacheStatus status_;
};

}  // namespace probedeform::gpu
