// `edit` in a build without the editor (PROBEDEFORM_WITH_EDITOR=OFF: no cpp-httplib, or no
// three.js in web/node_modules; this file replaces the folder's others there): one error.
#include "cli/edit/command.hpp"
#include "util/error.hpp"

namespace probedeform {

int run_edit(const EditOptions& options, std::ostream&) {
  throw UnsupportedError(options.rig + ": this build has no editor (PROBEDEFORM_WITH_EDITOR=OFF)");
}

}  // namespace probedeform
