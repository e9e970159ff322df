#pragma once
// What became of the pipeline cache's file in one run (gpu/pipeline_cache.hpp), in a header
// of its own so that GpuDeformer's users need no Vulkan headers for it.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>

namespace probedeform::gpu {

// What became of the file this run.
struct PipelineCacheStatus {
  std::optional<std::filesystem::path> file;  // none: no folder (no cache on disk)
  bool loaded = false;                        // its data was accepted and given to the driver
  std::size_t loaded_bytes = 0;
  std::string rejected;       // why an existing file was ignored; empty if it was not
  std::size_t saves = 0;      // times written this run
  std::string note;           // why it could not be written, if it could not (said once)
  double load_seconds = 0.0;  // reading, checking and vkCreatePipelineCache
};

}  // namespace probedeform::gpu
