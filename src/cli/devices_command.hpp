#pragma once
// `probedeform devices [--json]`: the Vulkan devices, in the order the deformer prefers
// them, each usable one with its --device index, each other one with why it was passed over.
#include <ostream>

namespace probedeform {

// Returns 0; also where there is no Vulkan at all (that is said, not an error).
int run_devices(bool json, std::ostream& out);

}  // namespace probedeform
