// libFuzzer target for the rig file layer: parse_rig on arbitrary bytes and, when they
// parse, evaluate_rig at a key-like frame and a fractional one. Any outcome but a result
// or a probedeform::Error (a crash, a sanitizer report, another exception type, a NaN in
// the parameters of a rig that parsed) is a finding.
//   build-fuzz/tests/fuzz/fuzz_rig -max_total_time=180 tests/fuzz/corpus/rig
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "rig/rig.hpp"
#include "util/error.hpp"

namespace {

// A rig that parsed and evaluated must give finite parameters: the parser's checks exist
// so that nothing non-finite reaches the blend.
void check_finite(const std::vector<probedeform::ProbeAtFrame>& probes) {
  for (const auto& probe : probes) {
    const auto& p = probe.parameters;
    if (!p.omega.allFinite() || !p.log_stretch.allFinite() || !p.displacement.allFinite() || !p.centre.allFinite()) {
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const probedeform::Rig rig = probedeform::parse_rig(text, "fuzz.json");
    for (const double frame : {1.0, 2.5}) check_finite(probedeform::evaluate_rig(rig, frame));
  } catch (const probedeform::Error&) {
    // Rejected input, with a message: the expected outcome for most bytes.
  }
  return 0;
}
