#pragma once
// `probedeform edit RIG INPUT [--port P] [--open]`: the probe editor in a browser. A web
// server on 127.0.0.1 only serves one page (src/cli/edit/server.hpp): INPUT's points (a
// stratified subset of at most kPreviewBudget), each probe of RIG as a gizmo, a timeline of
// the rig's keys, the deformation previewed live, and save, which writes RIG and nothing else.
// The one line "probedeform: edit: open http://127.0.0.1:PORT/TOKEN/" goes to `log`; the
// server then runs until the process is stopped (SIGINT, SIGTERM).
#include <optional>
#include <ostream>
#include <string>

namespace probedeform {

struct EditOptions {
  std::string rig;
  std::string input;
  int port = 0;       // 0: any free port
  bool open = false;  // start the desktop's browser on the URL (xdg-open)
};

// Throws probedeform::Error for a bad rig, input or port before anything is served.
int run_edit(const EditOptions& options, std::ostream& log);

}  // namespace probedeform
