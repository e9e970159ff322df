#pragma once
// What `deform --stats` reports: per frame, the seconds spent reading, deforming, moving
// the points (re-bucketing a VDB; writing positions back for other formats) and writing;
// at the end, the process's peak memory beside the decoded size of the points' attributes,
// and on the Vulkan backend what went to and from the device.
#include <cstdint>
#include <string>

#include "gpu/gpu_deformer.hpp"
#include "io/point_file.hpp"

namespace probedeform {

struct FrameTimes {
  double read = 0.0, deform = 0.0, move = 0.0, write = 0.0;  // seconds
};

// "probedeform: stats: frame 3: read 1.30 s, deform 0.21 s, move 1.40 s, write 0.25 s"
std::string frame_stats_line(double frame, const FrameTimes& times);

// The attributes' size once decoded into their value types: points times the bytes of
// every scalar attribute (P as 3 floats whatever its codec; a group as one byte).
std::uint64_t decoded_attribute_bytes(const io::PointFile& file);

// The largest resident set this process has had, in bytes (getrusage).
std::uint64_t peak_resident_bytes();

// "probedeform: stats: peak memory 1.52 GiB, 1.90x the decoded attributes (820.3 MiB)"
std::string memory_stats_line(std::uint64_t peak, std::uint64_t decoded);

// "probedeform: stats: vulkan: rest positions sent with 1 of 48 chunks (47 found on the
// device), probe records read from the uniform block by 48, the storage buffer by 0, texel
// views by 0, upload 0.012 s, dispatch 0.250 s, download 0.160 s": the run's GpuTimings
// (where each chunk's shader read the probe records: gpu/frame_read.hpp).
std::string gpu_stats_line(const gpu::GpuTimings& timings);

}  // namespace probedeform
