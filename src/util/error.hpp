#pragma once
// Error policy:
//  - asserts for invariants inside the library;
//  - typed exceptions, all derived from probedeform::Error, for bad input at public entry
//    points. The message is complete and names its subject first ("rig.json:
//    probes[2].radius: expected a number"), so main() prints it after "probedeform: error: ";
//  - Result-style returns for outcomes a caller branches on (no Vulkan device).
// main() maps Error to exit status 2 and one line on stderr, EnvironmentError to 3.
// The classes are the installed library's (include/probedeform/error.hpp), so that a
// program using the library catches what the code inside it throws.
#include "probedeform/error.hpp"
