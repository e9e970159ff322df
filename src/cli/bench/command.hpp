#pragma once
// `probedeform bench [--points N] [--probes M] [--cloud SHAPE] [--blend MODE] [--weights W]
//                    [--backend B] [--io none|ply|vdb] [--repeats K] [--json]`:
// the vertex deformer end to end on a seeded synthetic cloud (cli/synthetic_cloud.hpp:
// uniform box, sphere shell or Gaussian blobs) with M probes placed over the cloud (their
// centres drawn from the cloud's own distribution), timed best of K runs after a warm-up,
// and split into phases, each with its seconds and points per second:
//
//   weights    the host's per-frame preparation: each probe's blend data and weight data
//              from its rest and posed frames (what make_deform_frame does for a rig); on
//              the Vulkan backend also the probe records and the probe grid it writes per
//              call (gpu::GpuTimings::weights)
//   copy-in    host -> device memory (Vulkan: the upload's conversion into mapped memory);
//              none on the CPU backends, which read the caller's doubles in place
//   dispatch   the compute: the device's timestamps on Vulkan, the deform_points call on the
//              CPU backends (where a probe grid is built inside it)
//   copy-out   device -> host memory (Vulkan); none on the CPU
//   deform     the deform_points call end to end (on Vulkan the chunks overlap, so less than
//              copy-in + dispatch + copy-out); `seconds` and `points_per_second` are its
//   I/O        --io ply (default) or vdb: the deformed cloud written to a file in a temporary
//              folder and read back through our io layer (once, not repeated)
//   total      weights + deform + I/O
//
// Probe radii: for every falloff, r = (3 V k / (4 π M))^{1/3} with V the cloud's volume and
// k = kProbesInReach, so that about k probes reach a point whatever M
// (synthetic_cloud.hpp's reach_radius): a many-probe run with cutoff or curve weights then
// costs what a rig with that many probes in reach costs.
//
// Beside it, in the same run, the limits (cli/bench/limits.hpp): the one-matrix floor on
// the same cloud and the float3-copy roofline; and the machine (cli/bench/machine.hpp) and
// the Vulkan device and driver. --json writes all of it as one JSON object.
#include <cstddef>
#include <optional>
#include <ostream>
#include <string>

namespace probedeform {

// Probes within reach of a point on average, whatever --probes (see above).
inline constexpr double kProbesInReach = 8.0;

struct BenchOptions {
  std::size_t points = 1'000'000;
  std::size_t probes = 8;
  std::string cloud = "uniform";
  std::string blend = "lie";
  std::string weights = "inverse";
  std::optional<std::string> backend;  // as deform's: vulkan, else the CPU with a note
  std::optional<std::string> device;
  std::string io = "ply";  // none, ply or vdb
  int repeats = 3;
  bool json = false;
};

// Throws InputError naming the option ("--cloud: expected uniform, sphere or clustered")
// for a bad option, before anything is allocated or timed.
int run_bench(const BenchOptions& options, std::ostream& out);

}  // namespace probedeform
