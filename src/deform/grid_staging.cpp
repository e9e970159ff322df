#include "deform/grid_staging.hpp"

#include <cassert>
#include <cstdint>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace probedeform {

namespace {

// Point i's values to or from partition position partition_of[i], for points begin ..
// end - 1: within a stretch of memory order the positions of one bucket ascend, so the
// staged side is about 1024 streams.
template <std::size_t Width, bool ToStaged>
void move_range(const PointGridOrder& order, const double* __restrict from, double* __restrict to, std::size_t begin,
                std::size_t end) {
  const std::uint32_t* partition_of = order.partition_of.data();
  for (std::size_t i = begin; i != end; ++i) {
    const std::size_t staged = Width * std::size_t{partition_of[i]}, memory = Width * i;
    for (std::size_t k = 0; k < Width; ++k) {
      if constexpr (ToStaged) {
        to[staged + k] = from[memory + k];
      } else {
        to[memory + k] = from[staged + k];
      }
    }
  }
}

template <bool ToStaged>
void move_range(const PointGridOrder& order, std::size_t width, const double* from, double* to, std::size_t begin,
                std::size_t end) {
  assert(width == 1 || width == 3 || width == 9);
  if (width == 9) {  // a 3x3 matrix a point (the simd backend's J and R_J)
    move_range<9, ToStaged>(order, from, to, begin, end);
  } else if (width == 3) {
    move_range<3, ToStaged>(order, from, to, begin, end);
  } else {
    move_range<1, ToStaged>(order, from, to, begin, end);
  }
}

template <bool ToStaged>
void move_points(const PointGridOrder& order, std::size_t width, const double* from, double* to) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.partition_of.size(), 16384),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      move_range<ToStaged>(order, width, from, to, range.begin(), range.end());
                    });
}

}  // namespace

void stage_points(const PointGridOrder& order, std::span<const double> source, std::size_t width,
                  std::span<double> staged) {
  assert(source.size() == width * order.partition_of.size() && staged.size() == source.size());
  move_points<true>(order, width, source.data(), staged.data());
}

void stage_point_range(const PointGridOrder& order, std::span<const double> source, std::size_t width,
                       std::span<double> staged, std::size_t begin, std::size_t end) {
  assert(source.size() == width * order.partition_of.size() && staged.size() == source.size());
  assert(begin <= end && end <= order.partition_of.size());
  move_range<true>(order, width, source.data(), staged.data(), begin, end);
}

std::span<double> stage_points(const PointGridOrder& order, std::span<const double> source, std::size_t width,
                               HugePageVector<double>& staged) {
  staged.resize(source.size());
  stage_points(order, source, width, std::span<double>(staged));
  return staged;
}

void unstage_points(const PointGridOrder& order, std::span<const double> staged, std::size_t width,
                    std::span<double> target) {
  assert(target.size() == width * order.partition_of.size() && staged.size() == target.size());
  move_points<false>(order, width, staged.data(), target.data());
}

}  // namespace probedeform
