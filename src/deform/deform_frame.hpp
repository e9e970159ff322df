#pragma once
// Everything the vertex deformer needs for one frame, computed once per frame on the CPU:
// each probe's blend data (its 12 numbers and what the mode derives from them) and its
// weight data. Per point, only weights and the blend remain.
#include <string>
#include <vector>

#include "math/blend.hpp"
#include "rig/rig.hpp"
#include "util/huge_page_allocator.hpp"
#include "weights/point_weights.hpp"

namespace probedeform {

struct DeformFrame {
  BlendMode blend = BlendMode::Lie;
  WeightConfig weights;
  // Huge pages: a BlendProbe is about 640 bytes, so 10,000 probes are 6.4 MB of fresh memory
  // a frame, and faulting it in 4 KiB pages took 28 of the 33 ms of preparing such a frame
  // here (`bench --backend simd --points 100000 --probes 10000 --weights cutoff`).
  HugePageVector<BlendProbe> probes;
  std::vector<WeightProbe> weight_probes;  // same order as probes
  std::vector<std::string> probe_names;    // same order, for messages; may be empty
};

// The rig evaluated at `frame` (fractional allowed) and prepared for its blend mode.
// Throws InputError when the mode cannot represent a probe, or when the weights ask for
// harmonic weights (meshes only).
DeformFrame make_deform_frame(const Rig& rig, double frame);
// The same for the mesh deformer, which also takes harmonic weights (it computes them
// itself, mesh/mesh_weights.hpp).
DeformFrame make_mesh_deform_frame(const Rig& rig, double frame);

}  // namespace probedeform
