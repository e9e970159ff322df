#pragma once
// `deform` on a triangle mesh with the mesh deformer: --arap (the as-rigid-as-possible
// solve), or harmonic weights vertex by vertex. On the CPU, double precision.
#include <ostream>
#include <vector>

#include "cli/deform_command.hpp"
#include "cli/deform_plan.hpp"
#include "cli/run_summary.hpp"
#include "rig/rig.hpp"

namespace probedeform {

// True when `deform` takes the mesh deformer: --arap, or a rig with harmonic weights.
bool needs_mesh_deformer(const DeformOptions& options, const Rig& rig);

// Deforms every frame; the factor (and the weights) are reused while the rest mesh stays
// the same. Adds each frame to `summary` and fills `report`; the summary is the caller's to
// print. Throws InputError for an input without faces and bad mesh options.
int run_mesh_deform(const DeformOptions& options, const Rig& rig, const std::vector<FrameJob>& jobs, std::ostream& log,
                    RunSummary& summary, RunReport& report);

}  // namespace probedeform
