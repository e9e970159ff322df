// The simd backend (simd/simd_deformer.hpp) beside a hand-written native float kernel of
// the same maths, on the same 10M points and 8 probes (lie blend, inverse weights p = 2,
// linear normalisation; bench/bench_scene.hpp): how close the backend comes to what a plain
// float loop of that blend does on this machine.
//
//   build/bench/bench_simd_floor [--runs N] [--points N]
//
// The floor: points as float structure of arrays (converted before timing), every probe's
// weight at every point (no reach filter, no grid; the probe count fixed at compile time, so
// the probe loops unroll), the sums, then Rodrigues and the exp of a symmetric matrix by the
// shaders' float maths (shaders/float_maths.h), one point per loop iteration for the
// compiler to vectorise (target_clones: AVX-512, AVX2, baseline), all cores through TBB. It
// leaves out what the backend owes its contract: doubles in and out, the local origin, the
// inverse falloff's on-centre rule and cap, the mask, the points it must leave alone. The backend:
// SimdDeformer::deform_points on the interleaved doubles, as the command line calls it. Each is timed best of N runs
// (default 5, the two alternating); prints both rates in points/s, their ratio, the median of the N ratios of a
// floor pass and the simd pass right after it (what a machine whose load changes from second to second moves least),
// and the largest difference of the two results. --points N (default 10M): a cloud of N points, each pass deforming it
// 10M / N times over (the same 10M point blends), so that a small N shows the rates where the points stay in the
// caches.
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include "../shaders/float_maths.h"
#include "bench_scene.hpp"
#include "deform/vertex_deformer.hpp"
#include "simd/simd_deformer.hpp"
#include "util/cpu_clones.hpp"

namespace probedeform {
namespace {

using namespace float_maths;

constexpr std::size_t kDefaultPoints = 10'000'000;
constexpr int kProbes = 8;
constexpr std::size_t kGrain = 4096;  // points per TBB task, as the backend's chunks

// The probes as the floor reads them: one float array per quantity.
struct FloorProbes {
  float cx[kProbes], cy[kProbes], cz[kProbes];  // centre c_i
  float strength_radius[kProbes];               // s_i r_i
  float omega[3][kProbes];                      // ω_i
  float y[6][kProbes];                          // Y_i: xx yy zz xy xz yz
  float t[3][kProbes];                          // t_i
};

struct FloorPoints {
  std::vector<float> x, y, z;
};

// Values, not references (std::min/max), so that no load is selected: one vector select each.
[[gnu::always_inline]] inline float vmin(float a, float b) { return a < b ? a : b; }
[[gnu::always_inline]] inline float vmax(float a, float b) { return a > b ? a : b; }

[[gnu::always_inline]] inline float round_nearest(float x) {  // to nearest even, |x| < 2^22 (all the reductions need)
  return (x + 12582912.0f) - 12582912.0f;
}

[[gnu::always_inline]] inline void sin_cos(float x, float& s, float& c) {
  const float q = round_nearest(x * kTwoOverPi);
  float r = x - q * kHalfPi1;
  r = r - q * kHalfPi2;
  r = r - q * kHalfPi3;
  const float z = r * r;
  const float sin_r = PROBEDEFORM_SIN_REDUCED(r, z);
  const float cos_r = PROBEDEFORM_COS_REDUCED(z);
  const int quadrant = static_cast<int>(q);
  const bool swap = (quadrant & 1) != 0;
  const float sin_abs = swap ? cos_r : sin_r;
  const float cos_abs = swap ? sin_r : cos_r;
  s = (quadrant & 2) != 0 ? -sin_abs : sin_abs;
  c = ((quadrant + 1) & 2) != 0 ? -cos_abs : cos_abs;
}

[[gnu::always_inline]] inline float acos_accurate(float x) {
  const float a = std::fabs(x);
  const bool outer = a > 0.5f;
  const float z = outer ? 0.5f * (1.0f - a) : a * a;
  const float t = outer ? std::sqrt(z) : a;
  const float asin_t = PROBEDEFORM_ASIN_REDUCED(t, z);
  const float acos_a = outer ? 2.0f * asin_t : kHalfPi - asin_t;
  return x < 0.0f ? kPi - acos_a : acos_a;
}

[[gnu::always_inline]] inline float expm1_reduced(float x, float& two_k) {
  const float y = vmin(vmax(x, kExpArgumentMin), kExpArgumentMax);
  const float k = round_nearest(y * kInverseLn2);
  float r = y - k * kLn2Hi;
  r = r - k * kLn2Lo;
  two_k = std::bit_cast<float>((static_cast<std::int32_t>(k) + 127) << 23);
  return PROBEDEFORM_EXPM1_REDUCED(r);
}

[[gnu::always_inline]] inline float exp_accurate(float x) {
  float two_k;
  const float em = expm1_reduced(x, two_k);
  return two_k + two_k * em;
}

[[gnu::always_inline]] inline float expm1(float x) {
  float two_k;
  const float em = expm1_reduced(x, two_k);
  return two_k * em + (two_k - 1.0f);
}

// One point: weights, sums, exp([ω̄]x) exp(Ȳ) (x - c̄) + c̄ + t̄.
[[gnu::always_inline]] inline void blend_point(const FloorProbes& p, float x, float y, float z, float& ox, float& oy,
                                               float& oz) {
  float w[kProbes];
  float total = 0.0f;
#pragma GCC unroll 8
  for (int i = 0; i < kProbes; ++i) {
    const float dx = x - p.cx[i], dy = y - p.cy[i], dz = z - p.cz[i];
    w[i] = p.strength_radius[i] / vmax(dx * dx + dy * dy + dz * dz, kFloatMinNormal);
    total += w[i];
  }
  const float inverse_total = 1.0f / total;
  float om[3] = {0, 0, 0}, ys[6] = {0, 0, 0, 0, 0, 0}, tr[3] = {0, 0, 0}, c[3] = {0, 0, 0};
#pragma GCC unroll 8
  for (int i = 0; i < kProbes; ++i) {
    const float wi = w[i] * inverse_total;
    for (int k = 0; k < 3; ++k) om[k] += wi * p.omega[k][i];
    for (int k = 0; k < 6; ++k) ys[k] += wi * p.y[k][i];
    for (int k = 0; k < 3; ++k) tr[k] += wi * p.t[k][i];
    c[0] += wi * p.cx[i];
    c[1] += wi * p.cy[i];
    c[2] += wi * p.cz[i];
  }
  // Rodrigues from one sincos of θ/2.
  const float xx = om[0] * om[0], yy = om[1] * om[1], zz = om[2] * om[2];
  const float theta2 = xx + yy + zz;
  const float theta = std::sqrt(theta2);
  float sin_half, cos_half;
  sin_cos(0.5f * theta, sin_half, cos_half);
  const bool small = theta2 < kSmallAngle2;
  const float sh = sin_half / theta;
  const float a = small ? 1.0f - theta2 * kRodriguesA2 : 2.0f * cos_half * sh;
  const float b = small ? 0.5f - theta2 * kRodriguesB2 : 2.0f * sh * sh;
  const float r[3][3] = {{1.0f - b * (yy + zz), b * om[0] * om[1] - a * om[2], b * om[0] * om[2] + a * om[1]},
                         {b * om[0] * om[1] + a * om[2], 1.0f - b * (xx + zz), b * om[1] * om[2] - a * om[0]},
                         {b * om[0] * om[2] - a * om[1], b * om[1] * om[2] + a * om[0], 1.0f - b * (xx + yy)}};
  // Smith's eigenvalues, then exp(Ȳ) in Newton's divided-difference form.
  const float q = (ys[0] + ys[1] + ys[2]) * (1.0f / 3.0f);
  const float bxx = ys[0] - q, byy = ys[1] - q, bzz = ys[2] - q;
  const float p2 = bxx * bxx + byy * byy + bzz * bzz + 2.0f * (ys[3] * ys[3] + ys[4] * ys[4] + ys[5] * ys[5]);
  const float pr = std::sqrt(p2 * (1.0f / 6.0f));
  const float ip = 1.0f / pr;
  const float nxx = bxx * ip, nyy = byy * ip, nzz = bzz * ip, nxy = ys[3] * ip, nxz = ys[4] * ip, nyz = ys[5] * ip;
  const float det = nxx * (nyy * nzz - nyz * nyz) - nxy * (nxy * nzz - nyz * nxz) + nxz * (nxy * nyz - nyy * nxz);
  const bool scalar = p2 == 0.0f;
  const float pp = scalar ? 0.0f : pr;
  const float rr = scalar ? 0.0f : vmin(vmax(0.5f * det, -1.0f), 1.0f);
  const float phi = acos_accurate(rr) * (1.0f / 3.0f);
  const float phi2 = phi * phi;
  const float sin_phi = PROBEDEFORM_SIN_TAYLOR(phi, phi2);
  const float cos_phi = PROBEDEFORM_COS_TAYLOR(phi2);
  const float l1 = q + 2.0f * pp * cos_phi;
  const float l3 = q - pp * (cos_phi + kSqrt3 * sin_phi);
  const float l2 = vmin(vmax(3.0f * q - l1 - l3, l3), l1);
  const float h1 = l1 - l2, h2 = l2 - l3, spread = l1 - l3, mean = (l1 + l2 + l3) * (1.0f / 3.0f);
  const float e2 = exp_accurate(l2), em1 = expm1(h1), em2 = expm1(-h2);
  const float f1 = e2 + e2 * em1;
  const float d1 = h1 == 0.0f ? e2 : e2 * (em1 / h1);
  const float d23 = h2 == 0.0f ? e2 : e2 * (-em2 / h2);
  const float d2 = spread < kConfluentSpread ? 0.5f * (e2 + e2 * (mean - l2)) : (d1 - d23) / spread;
  const float ax = ys[0] - l1, ay = ys[1] - l1, az = ys[2] - l1;
  const float bx = ys[0] - l2, by = ys[1] - l2, bz = ys[2] - l2;
  const float xy2 = ys[3] * ys[3], xz2 = ys[4] * ys[4], yz2 = ys[5] * ys[5];
  const float s[3][3] = {{f1 + d1 * ax + d2 * (ax * bx + xy2 + xz2),
                          d1 * ys[3] + d2 * 0.5f * ((ax + bx + ay + by) * ys[3] + 2.0f * ys[4] * ys[5]),
                          d1 * ys[4] + d2 * 0.5f * ((ax + bx + az + bz) * ys[4] + 2.0f * ys[3] * ys[5])},
                         {0.0f, f1 + d1 * ay + d2 * (xy2 + ay * by + yz2),
                          d1 * ys[5] + d2 * 0.5f * ((ay + by + az + bz) * ys[5] + 2.0f * ys[3] * ys[4])},
                         {0.0f, 0.0f, f1 + d1 * az + d2 * (xz2 + yz2 + az * bz)}};
  const float sym[3][3] = {{s[0][0], s[0][1], s[0][2]}, {s[0][1], s[1][1], s[1][2]}, {s[0][2], s[1][2], s[2][2]}};
  const float v[3] = {x - c[0], y - c[1], z - c[2]};
  float sv[3];
  for (int i = 0; i < 3; ++i) sv[i] = sym[i][0] * v[0] + sym[i][1] * v[1] + sym[i][2] * v[2];
  ox = r[0][0] * sv[0] + r[0][1] * sv[1] + r[0][2] * sv[2] + c[0] + tr[0];
  oy = r[1][0] * sv[0] + r[1][1] * sv[1] + r[1][2] * sv[2] + c[1] + tr[1];
  oz = r[2][0] * sv[0] + r[2][1] * sv[1] + r[2][2] * sv[2] + c[2] + tr[2];
}

PROBEDEFORM_CPU_CLONES void blend_range(const FloorProbes& p, const float* __restrict x, const float* __restrict y,
                                        const float* __restrict z, float* __restrict ox, float* __restrict oy,
                                        float* __restrict oz, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) blend_point(p, x[i], y[i], z[i], ox[i], oy[i], oz[i]);
}

FloorProbes floor_probes(const bench::Scene& scene) {
  FloorProbes p{};
  for (int i = 0; i < kProbes; ++i) {
    const ProbeParameters& q = scene.probes[static_cast<std::size_t>(i)];
    const WeightProbe& w = scene.weight_probes[static_cast<std::size_t>(i)];
    p.cx[i] = static_cast<float>(q.centre[0]);
    p.cy[i] = static_cast<float>(q.centre[1]);
    p.cz[i] = static_cast<float>(q.centre[2]);
    p.strength_radius[i] = static_cast<float>(w.strength * w.radius);
    for (int k = 0; k < 3; ++k) p.omega[k][i] = static_cast<float>(q.omega[k]);
    const Mat3& y = q.log_stretch;
    const double ys[6] = {y(0, 0), y(1, 1), y(2, 2), y(0, 1), y(0, 2), y(1, 2)};
    for (int k = 0; k < 6; ++k) p.y[k][i] = static_cast<float>(ys[k]);
    for (int k = 0; k < 3; ++k) p.t[k][i] = static_cast<float>(q.displacement[k]);
  }
  return p;
}

template <class Run>
double seconds(Run run) {
  const auto start = std::chrono::steady_clock::now();
  run();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int run(int runs, std::size_t points) {
  const std::size_t repeats = std::max<std::size_t>(1, kDefaultPoints / points);
  const bench::Scene scene = bench::make_scene(points, kProbes, /*attributes=*/false);
  const DeformFrame frame = bench::make_frame(scene, BlendMode::Lie);
  const FloorProbes probes = floor_probes(scene);
  FloorPoints in, out;
  for (auto* v : {&in.x, &in.y, &in.z, &out.x, &out.y, &out.z}) v->resize(points);
  for (std::size_t i = 0; i < points; ++i) {
    in.x[i] = static_cast<float>(scene.rest[3 * i]);
    in.y[i] = static_cast<float>(scene.rest[3 * i + 1]);
    in.z[i] = static_cast<float>(scene.rest[3 * i + 2]);
  }
  const auto floor_pass = [&] {
    for (std::size_t repeat = 0; repeat < repeats; ++repeat)
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points, kGrain),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          const std::size_t f = r.begin();
                          blend_range(probes, in.x.data() + f, in.y.data() + f, in.z.data() + f, out.x.data() + f,
                                      out.y.data() + f, out.z.data() + f, r.size());
                        });
  };
  const simd::SimdDeformer deformer;
  std::vector<double> deformed(3 * points);
  const PointBuffers buffers{scene.rest, deformed, {}, {}, {}};
  const auto simd_pass = [&] {
    for (std::size_t repeat = 0; repeat < repeats; ++repeat) deformer.deform_points(frame, buffers);
  };
  floor_pass();  // warm-up: pages in the outputs
  simd_pass();
  // Best of `runs` each, the two alternating, so that a machine whose load drifts (other jobs)
  // weighs on both alike.
  double floor_s = 1e300, simd_s = 1e300;
  std::vector<double> paired;  // floor time / simd time, pass by pass: the simd rate over the floor's
  for (int r = 0; r < runs; ++r) {
    const double f = seconds(floor_pass), s = seconds(simd_pass);
    floor_s = std::min(floor_s, f);
    simd_s = std::min(simd_s, s);
    paired.push_back(f / s);
  }
  std::sort(paired.begin(), paired.end());
  const std::size_t half = paired.size() / 2;
  const double median = paired.size() % 2 == 1 ? paired[half] : 0.5 * (paired[half - 1] + paired[half]);

  double largest = 0.0;  // the two results' largest difference, relative to the cloud's diagonal (6√3)
  for (std::size_t i = 0; i < points; ++i) {
    const double d[3] = {out.x[i] - deformed[3 * i], out.y[i] - deformed[3 * i + 1], out.z[i] - deformed[3 * i + 2]};
    largest = std::max(largest, std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
  }
  const double blended = static_cast<double>(points * repeats);
  const double floor_rate = blended / floor_s, simd_rate = blended / simd_s;
  std::printf("%zu points (%zu passes over them a run), %d probes, lie, inverse p = 2 linear, %d threads, best of %d\n",
              points, repeats, kProbes, tbb::info::default_concurrency(), runs);
  std::printf("floor (native float, structure of arrays): %.1fM points/s (%.1f ms)\n", floor_rate * 1e-6,
              floor_s * 1e3);
  std::printf("%s: %.1fM points/s (%.1f ms)\n", deformer.description().c_str(), simd_rate * 1e-6, simd_s * 1e3);
  std::printf("simd / floor: %.2fx (median of the %d paired runs %.2fx)\n", simd_rate / floor_rate, runs, median);
  std::printf("largest difference of the results: %.3g of the diagonal\n", largest / (6.0 * std::sqrt(3.0)));
  return 0;
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  int runs = 5;
  long points = static_cast<long>(probedeform::kDefaultPoints);
  for (int a = 1; a < argc; ++a) {
    const bool has_value = a + 1 < argc;
    if (has_value && std::strcmp(argv[a], "--runs") == 0) {
      runs = std::max(1, std::atoi(argv[++a]));
    } else if (has_value && std::strcmp(argv[a], "--points") == 0) {
      points = std::atol(argv[++a]);
      if (points < 1) {
        std::fprintf(stderr, "bench_simd_floor: --points wants a count of 1 or more\n");
        return 2;
      }
    } else {
      std::fprintf(stderr, "bench_simd_floor: unknown option %s (--runs N, --points N)\n", argv[a]);
      return 2;
    }
  }
  return probedeform::run(runs, static_cast<std::size_t>(points));
}
