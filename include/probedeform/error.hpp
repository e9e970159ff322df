#pragma once
// The exceptions probedeform throws, all derived from probedeform::Error. The message is
// complete and names its subject first ("rig.json: probes[2].radius: expected a number"),
// so a program can print it after "probedeform: error: " as the command line does (which
// exits with status 2 for an Error, 3 for an EnvironmentError).
#include <stdexcept>
#include <string>

#include "probedeform/export.hpp"

namespace probedeform {

class PROBEDEFORM_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file, rig or option the user gave is malformed or inconsistent.
class PROBEDEFORM_API InputError : public Error {
 public:
  using Error::Error;
};

// The operating system refused a read or write (missing file, unwritable folder).
class PROBEDEFORM_API IoError : public Error {
 public:
  using Error::Error;
};

// The environment refused what a valid request needed: a full disk, a quota, an I/O error,
// a signal. Nothing was lost, and the same request may succeed later.
class PROBEDEFORM_API EnvironmentError : public Error {
 public:
  using Error::Error;
};

// The request is valid but asks for something this build does not do.
class PROBEDEFORM_API UnsupportedError : public Error {
 public:
  using Error::Error;
};

}  // namespace probedeform
