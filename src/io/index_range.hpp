#pragma once
// The one check of every range call (PointFile's *_range, Column's ranges): the values
// [begin, begin + count) must lie among the first `size`. std::out_of_range otherwise,
// "<what> [begin, end) of size".
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace probedeform::io {

inline void check_index_range(std::size_t begin, std::size_t count, std::size_t size, std::string_view what) {
  if (begin > size || count > size - begin) {
    throw std::out_of_range(std::string(what) + " [" + std::to_string(begin) + ", " + std::to_string(begin + count) +
                            ") of " + std::to_string(size));
  }
}

}  // namespace probedeform::io
