// `render` in a build without pictures (PROBEDEFORM_WITH_RENDER=OFF; this file replaces the
// folder's others there): one error naming the picture that was asked for.
#include "cli/render/command.hpp"
#include "util/error.hpp"

namespace probedeform {

int run_render(const RenderOptions& options, std::ostream&) {
  throw UnsupportedError(options.output + ": this build has no picture support (PROBEDEFORM_WITH_RENDER=OFF)");
}

}  // namespace probedeform
