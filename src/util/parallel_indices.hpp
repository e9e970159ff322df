#pragma once
// body(i) for i = 0 .. count - 1 on every core (TBB), for work a few microseconds an index
// (a rig's probes: a polar decomposition and a matrix log each), with the error a serial
// loop would give: where several indices throw, the exception of the lowest one is
// rethrown, whatever the threads' timing.
#include <cstddef>
#include <exception>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace probedeform {

template <class Body>
void parallel_indices(std::size_t count, Body&& body) {
  std::vector<std::exception_ptr> errors(count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 16), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      try {
        body(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  });
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

}  // namespace probedeform
