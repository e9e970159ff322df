#pragma once
// What the shared library libprobedeform exports: only what include/probedeform/ declares
// (everything else in it is hidden, so that its internals cannot clash with a program's).
#if defined(__GNUC__)
#define PROBEDEFORM_API __attribute__((visibility("default")))
#else
#define PROBEDEFORM_API
#endif
