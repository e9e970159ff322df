#include "cli/bench/limits.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cstring>
#include <memory>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Geometry>

namespace probedeform {

namespace {

// Points per TBB task: large enough that scheduling is nothing beside 64k points of work.
constexpr std::size_t kGrain = std::size_t{1} << 16;

using Clock = std::chrono::steady_clock;

template <class Pass>
double best_seconds(int repeats, Pass pass) {
  pass();  // pages in the output, warms the thread pool
  double best = 1e300;
  for (int r = 0; r < std::max(1, repeats); ++r) {
    const Clock::time_point start = Clock::now();
    pass();
    best = std::min(best, std::chrono::duration<double>(Clock::now() - start).count());
  }
  return best;
}

LimitTiming limit_timing(std::size_t points, double seconds, double bytes_per_point) {
  const auto n = static_cast<double>(points);
  return {points, seconds, n / seconds, bytes_per_point * n / seconds};
}

}  // namespace

void affine_transform_points(const Mat4& affine, std::span<const double> rest, std::span<double> out) {
  assert(rest.size() == out.size() && rest.size() % 3 == 0);
  // The twelve numbers as locals, so the loop holds them in registers.
  const double a00 = affine(0, 0), a01 = affine(0, 1), a02 = affine(0, 2), t0 = affine(0, 3);
  const double a10 = affine(1, 0), a11 = affine(1, 1), a12 = affine(1, 2), t1 = affine(1, 3);
  const double a20 = affine(2, 0), a21 = affine(2, 1), a22 = affine(2, 2), t2 = affine(2, 3);
  const double* const in = rest.data();
  double* const to = out.data();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rest.size() / 3, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i < range.end(); ++i) {
                        const double x = in[3 * i], y = in[3 * i + 1], z = in[3 * i + 2];
                        to[3 * i] = a00 * x + a01 * y + a02 * z + t0;
                        to[3 * i + 1] = a10 * x + a11 * y + a12 * z + t1;
                        to[3 * i + 2] = a20 * x + a21 * y + a22 * z + t2;
                      }
                    });
}

LimitTiming time_affine_floor(std::span<const double> rest, std::span<double> out, int repeats) {
  const Mat3 linear = Eigen::AngleAxisd(std::numbers::pi / 9.0, Vec3(1.0, 2.0, 3.0).normalized()).toRotationMatrix() *
                      Vec3(1.1, 0.95, 1.0).asDiagonal();
  const Mat4 affine = make_affine(linear, Vec3(0.1, -0.05, 0.02));
  const double seconds = best_seconds(repeats, [&] { affine_transform_points(affine, rest, out); });
  return limit_timing(rest.size() / 3, seconds, 6.0 * sizeof(double));
}

LimitTiming time_float3_copy(std::size_t points, int repeats) {
  const std::size_t floats = 3 * points;
  const std::unique_ptr<float[]> from(new float[floats]), to(new float[floats]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, floats, 3 * kGrain),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i < range.end(); ++i) from[i] = static_cast<float>(i % 1024);
                    });
  const double seconds = best_seconds(repeats, [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        std::memcpy(&to[3 * range.begin()], &from[3 * range.begin()], 3 * range.size() * sizeof(float));
                      });
  });
  return limit_timing(points, seconds, 6.0 * sizeof(float));
}

}  // namespace probedeform
