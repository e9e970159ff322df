#pragma once
// A mesh file's faces by vertex index, polygons of any size: face f's vertices are
// indices[offsets[f] .. offsets[f + 1]).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace probedeform::io {

struct Polygons {
  std::vector<std::size_t> offsets = {0};
  std::vector<std::uint32_t> indices;

  std::size_t size() const { return offsets.size() - 1; }
  std::size_t corners(std::size_t face) const { return offsets[face + 1] - offsets[face]; }
};

}  // namespace probedeform::io
