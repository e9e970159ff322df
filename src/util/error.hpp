#pragma once
// Error policy (shared/docs/style.md, point 5):
//  - asserts for invariants inside the library;
//  - typed exceptions, all derived from probedeform::Error, for bad input at public entry
//    points. The message is complete and names its subject first ("rig.json:
//    probes[2].radius: expected a number"), so main() prints it after "probedeform: error: ";
//  - Result-style returns for outcomes a caller branches on (no Vulkan device).
// main() maps Error to exit status 2 and one line on stderr.
#include <stdexcept>
#include <string>

namespace probedeform {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file, rig or option the user gave is malformed or inconsistent.
class InputError : public Error {
 public:
  using Error::Error;
};

// The operating system refused a read or write (missing file, unwritable folder).
class IoError : public Error {
 public:
  using Error::Error;
};

// The request is valid but asks for something this build does not do.
class UnsupportedError : public Error {
 public:
  using Error::Error;
};

}  // namespace probedeform
