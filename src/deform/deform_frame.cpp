#include "deform/deform_frame.hpp"

#include "util/error.hpp"
#include "util/parallel_indices.hpp"

namespace probedeform {

DeformFrame make_deform_frame(const Rig& rig, double frame) {
  for (const WeightSettings* settings : {&rig.weights.rotation, &rig.weights.stretch, &rig.weights.translation}) {
    if (settings->falloff == Falloff::Harmonic) {
      throw InputError("weights.mode: harmonic weights need a mesh and the mesh deformer (--arap)");
    }
  }
  return make_mesh_deform_frame(rig, frame);
}

DeformFrame make_mesh_deform_frame(const Rig& rig, double frame) {
  DeformFrame result;
  result.blend = rig.blend;
  result.weights = rig.weights;
  const std::vector<ProbeAtFrame> probes = evaluate_rig(rig, frame);
  result.probes.resize(probes.size());
  result.weight_probes.resize(probes.size());
  result.probe_names.resize(probes.size());
  parallel_indices(probes.size(), [&](std::size_t i) {
    const ProbeAtFrame& probe = probes[i];
    result.probes[i] = prepare_blend_probe(rig.blend, probe.parameters, probe.name);
    result.weight_probes[i] = {probe.parameters.centre, probe.radius, probe.strength};
    result.probe_names[i] = probe.name;
  });
  return result;
}

}  // namespace probedeform
