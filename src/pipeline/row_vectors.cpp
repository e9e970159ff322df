#include "pipeline/row_vectors.hpp"

#include <optional>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "io/ply.hpp"

namespace probedeform {

namespace {

// Points a task reads or writes: 16k points are 4 MB of rows of a 3DGS file.
constexpr std::size_t kTaskPoints = 16384;

// The three properties' floats where they lie, point i of property k at first[k][i * stride].
struct FloatTriple {
  std::array<float*, 3> first{};
  std::size_t stride = 1;
};

std::optional<FloatTriple> float_triple(io::PointFile& file, const std::array<std::string, 3>& names, std::size_t begin,
                                        std::size_t count) {
  auto* ply = dynamic_cast<io::PlyFile*>(&file);
  io::PlyElement* vertex = ply == nullptr ? nullptr : ply->find_element("vertex");
  if (vertex == nullptr || begin + count > vertex->count()) return std::nullopt;
  FloatTriple triple;
  for (std::size_t k = 0; k < 3; ++k) {
    io::PlyProperty* property = vertex->find(names[k]);
    if (property == nullptr || property->is_list() || property->type() != io::ScalarType::Float32) return std::nullopt;
    const io::StridedSpan<float> view = property->in_place<float>();
    if (view.first == nullptr || (k > 0 && view.stride != triple.stride)) return std::nullopt;
    triple.first[k] = view.first;
    triple.stride = view.stride;
  }
  return triple;
}

// f(i, at) for points [0, count) of the batch, `at` the index of point begin + i's floats in
// each property, on every core.
template <class F>
void for_each_point(const FloatTriple& triple, std::size_t begin, std::size_t count, const F& f) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, kTaskPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i < range.end(); ++i) f(i, (begin + i) * triple.stride);
                    });
}

}  // namespace

void read_vec3_rows(io::PointFile& file, const std::array<std::string, 3>& names, std::size_t begin,
                    std::span<double> xyz) {
  const std::size_t count = xyz.size() / 3;
  const std::optional<FloatTriple> triple = float_triple(file, names, begin, count);
  if (!triple) return file.read_vec3_range(names, begin, xyz);
  for_each_point(*triple, begin, count, [&](std::size_t i, std::size_t at) {
    for (std::size_t k = 0; k < 3; ++k) xyz[3 * i + k] = triple->first[k][at];
  });
}

void write_vec3_rows(io::PointFile& file, const std::array<std::string, 3>& names, std::size_t begin,
                     std::span<const double> xyz) {
  const std::size_t count = xyz.size() / 3;
  const std::optional<FloatTriple> triple = float_triple(file, names, begin, count);
  if (!triple) return file.write_vec3_range(names, begin, xyz);
  for_each_point(*triple, begin, count, [&](std::size_t i, std::size_t at) {
    for (std::size_t k = 0; k < 3; ++k) triple->first[k][at] = round_to_float(xyz[3 * i + k]);
  });
}

}  // namespace probedeform
