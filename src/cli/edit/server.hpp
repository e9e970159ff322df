#pragma once
// The editor's web server: cpp-httplib on 127.0.0.1, serving the embedded page
// (cli/edit/assets.hpp) and the session's operations (cli/edit/session.hpp).
//
// Every request is refused with 403 unless it
//  - comes from a loopback address (127.0.0.0/8 or ::1),
//  - names this server by its Host header (127.0.0.1:PORT or localhost:PORT, so that a page
//    of another site that rebinds its name to 127.0.0.1 is refused), and its Origin, where
//    it sends one, is this server's,
//  - begins its path with /TOKEN/, the run's random 128-bit token.
// Paths are names in the embedded table or the API below; none reaches the file system.
// Bodies above `body_limit` bytes are refused (413). Each refused or failed request writes
// one line to the log: "probedeform: edit: STATUS METHOD /PATH: why" (the token elided).
//
// The API, under /TOKEN/api/ (bodies: the rig JSON as the page edits it):
//   GET  scene                      {"rig": TEXT, "rig_path", "input", "points", "shown"}
//   GET  points                     the subset at rest, Float32 x y z (little-endian)
//   GET  subset                     the subset's indices in the input, Uint32
//   GET  faces                      the input's triangles, 3 Uint32 indices into the subset
//                                   each, where it is a mesh shown whole; else empty
//   POST preview?frame=F            the subset deformed, Float32 x y z
//   POST weights?frame=F&probe=I    probe I's weight at each subset point, Float32
//   POST frames?frame=F             each probe's rest and posed frame, JSON
//   POST save                       writes the rig file; {"saved": RIG}
#include <cstddef>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>

#include "cli/edit/session.hpp"

namespace probedeform::edit {

// Large enough for a rig of about 50,000 probes with keys.
inline constexpr std::size_t kBodyLimit = 16u << 20;

class Server {
 public:
  // Binds 127.0.0.1:`port` (0: a free port). Throws InputError "--port: ..." where it cannot.
  Server(Session& session, int port, std::ostream& log, std::size_t body_limit = kBodyLimit);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;
  const std::string& token() const;
  // http://127.0.0.1:PORT/TOKEN/
  std::string url() const;
  // Serves until stop() (from another thread); returns false if it could not serve.
  bool run();
  void stop();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// 32 hexadecimal digits from the system's random source.
std::string random_token();

}  // namespace probedeform::edit
