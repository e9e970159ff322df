#include "cli/edit/command.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <iostream>

#include "cli/edit/server.hpp"
#include "cli/edit/session.hpp"

extern char** environ;

namespace probedeform {

namespace {

// Starts the desktop's browser on `url` without waiting for it; says so where it cannot.
void open_browser(const std::string& url, std::ostream& log) {
  const char* arguments[] = {"xdg-open", url.c_str(), nullptr};
  pid_t child = 0;
  if (posix_spawnp(&child, "xdg-open", nullptr, nullptr, const_cast<char* const*>(arguments), environ) != 0) {
    log << "probedeform: note: --open: cannot start xdg-open; open the URL by hand\n";
  }
}

}  // namespace

int run_edit(const EditOptions& options, std::ostream& log) {
  edit::Session session(options.rig, options.input);
  edit::Server server(session, options.port, log);
  log << "probedeform: edit: open " << server.url() << '\n' << std::flush;
  if (options.open) open_browser(server.url(), log);
  return server.run() ? 0 : 3;
}

}  // namespace probedeform
