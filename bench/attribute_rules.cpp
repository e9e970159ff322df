// Nanoseconds per point of the attribute rules and per splat of the Gaussian-splat rules
// (src/math/attribute_rules.hpp, sh_rotation.hpp, splat_covariance.hpp), one thread.
//
//   cmake --build build --target bench_attribute_rules
//   build/bench/bench_attribute_rules
//
// Rows (per call, so per point or per splat):
//   splat/sh_rotation/<double|float>/degree:<K>: the band matrices D_1..D_K of one rotation;
//   splat/rotate_sh_channels/degree:<K>: applying them to one splat's 3 channels (float
//     coefficients, double arithmetic);
//   splat/rotate_splat_sh/degree:<K>: both, what a splat costs for its colour;
//   splat/rotate_sh/float/degree:3: both in float (the simd/GPU paths' template);
//   splat/deform_splat_shape/<double|float>: scale and rot through Σ' = J Σ Jᵀ;
//   splat/deform_splat_block/<L>_splats/degree:<K>: both for a block of L splats in double,
//     vectorised across them (math/splat_block.hpp), gathering the block included;
//   splat/deform_splat_block_float/<L>_splats/degree:<K>: the same in float (SplatBlockFloat);
//   attribute/<rule>: one point's attribute.
// Inputs are seeded: rotations of any angle, J = turn · stretch (eigenvalues 0.5 to 2),
// splats with log scales in [-6, 0] and unnormalised rot; each row cycles through kInputs of
// them so that branches see varied data.
#include <array>
#include <cstddef>
#include <numbers>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Geometry>

#include "bench_scene.hpp"
#include "google_benchmark_main.hpp"
#include "math/attribute_rules.hpp"
#include "math/rotation_quaternion.hpp"
#include "math/sh_rotation.hpp"
#include "math/splat_block.hpp"
#include "math/splat_covariance.hpp"
#include "math/types.hpp"

namespace probedeform {
namespace {

// Distinct inputs a row cycles through: varied for the branch predictor, small enough
// (256 splats' 45 floats: 46 kB) to stay in L2, so the rows time the arithmetic.
constexpr std::size_t kInputs = 256;

struct Inputs {
  std::vector<Mat3> rotations;
  std::vector<detail::Mat3Of<float>> rotations_float;
  std::vector<Mat3> linears;  // J
  std::vector<detail::Mat3Of<float>> linears_float;
  std::vector<SplatShape> splats;
  std::vector<SplatShapeOf<float>> splats_float;
  std::vector<std::array<float, 45>> f_rest;
  std::vector<Vec3> normals;
  std::vector<Vec4> quaternions;
  std::vector<AttributeFrame> frames;
};

detail::Mat3Of<float> to_float(const Mat3& m) {
  detail::Mat3Of<float> f;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) f[i][k] = static_cast<float>(m(i, k));
  }
  return f;
}

Inputs make_inputs() {
  RandomGeometry random(bench::kSceneSeed);
  Inputs in;
  for (std::size_t i = 0; i < kInputs; ++i) {
    in.rotations.push_back(random.rotation(std::numbers::pi));
    in.rotations_float.push_back(to_float(in.rotations.back()));
    in.linears.push_back(random.rotation(std::numbers::pi) * random.stretch(0.5, 2.0));
    in.linears_float.push_back(to_float(in.linears.back()));
    SplatShape splat;
    splat.log_scale = random.vector(3.0) - Vec3::Constant(3.0);
    splat.rotation = Vec4(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1));
    in.splats.push_back(splat);
    SplatShapeOf<float> splat_float;
    for (int k = 0; k < 3; ++k) splat_float.log_scale[k] = static_cast<float>(splat.log_scale[k]);
    splat_float.rotation = {static_cast<float>(splat.rotation[0]), static_cast<float>(splat.rotation[1]),
                            static_cast<float>(splat.rotation[2]), static_cast<float>(splat.rotation[3])};
    in.splats_float.push_back(splat_float);
    std::array<float, 45> f_rest;
    for (float& c : f_rest) c = static_cast<float>(random.uniform(-0.5, 0.5));
    in.f_rest.push_back(f_rest);
    in.normals.push_back(random.unit_vector());
    const Vec3 axis = random.unit_vector();
    in.quaternions.push_back(Vec4(axis.x(), axis.y(), axis.z(), random.uniform(-1, 1)).normalized());
    AttributeFrame frame;
    frame.map.linear = in.linears.back();
    frame.map.offset = random.vector(1.0);
    frame.rotation = random.rotation(std::numbers::pi);
    in.frames.push_back(frame);
  }
  return in;
}

Inputs& inputs() {
  static Inputs in = make_inputs();
  return in;
}

// A row calling f(i) for input i = 0, 1, ... kInputs - 1 in turn.
template <class F>
void add_row(const std::string& name, F f) {
  benchmark::RegisterBenchmark(name.c_str(), [f](benchmark::State& state) {
    std::size_t i = 0;
    for (auto _ : state) {
      f(i);
      if (++i == kInputs) i = 0;
    }
  });
}

void register_attribute_rules() {
  Inputs& in = inputs();
  for (int degree = 1; degree <= 3; ++degree) {
    const std::string suffix = "/degree:" + std::to_string(degree);
    add_row("splat/sh_rotation/double" + suffix, [&in, degree](std::size_t i) {
      ShRotation d = sh_rotation(in.rotations[i], degree);
      benchmark::DoNotOptimize(d);
    });
    add_row("splat/rotate_sh_channels" + suffix, [&in, degree](std::size_t i) {
      static const ShRotation d = sh_rotation(Mat3(Eigen::AngleAxisd(1.0, Vec3::UnitY())), 3);
      ShRotation at_degree = d;
      at_degree.degree = degree;
      rotate_sh_channels(at_degree, in.f_rest[i].data());
      benchmark::DoNotOptimize(in.f_rest[i].data());
    });
    add_row("splat/rotate_splat_sh" + suffix, [&in, degree](std::size_t i) {
      rotate_splat_sh(in.rotations[i], std::span<float>(in.f_rest[i].data(), 3 * sh_rest_count(degree)));
      benchmark::DoNotOptimize(in.f_rest[i].data());
    });
  }
  add_row("splat/sh_rotation/float/degree:3", [&in](std::size_t i) {
    ShRotationOf<float> d = sh_rotation(in.rotations_float[i], 3);
    benchmark::DoNotOptimize(d);
  });
  add_row("splat/rotate_sh/float/degree:3", [&in](std::size_t i) {
    rotate_sh_channels(sh_rotation(in.rotations_float[i], 3), in.f_rest[i].data());
    benchmark::DoNotOptimize(in.f_rest[i].data());
  });
  add_row("splat/deform_splat_shape/double", [&in](std::size_t i) {
    SplatShape out = deform_splat_shape(in.linears[i], in.splats[i]);
    benchmark::DoNotOptimize(out);
  });
  add_row("splat/deform_splat_shape/float", [&in](std::size_t i) {
    SplatShapeOf<float> out = deform_splat_shape(in.linears_float[i], in.splats_float[i]);
    benchmark::DoNotOptimize(out);
  });
  // A block of kSplatLanes splats, one splat a lane: both rules in double, the same bits as
  // deform_splat_shape and rotate_splat_sh; then the float block (SplatBlockFloat, the simd
  // backend's) of kSplatFloatLanes. Divide by the lanes for a splat's share.
  const auto add_block_rows = [&]<class Block>(const std::string& kind) {
    using Number = typename Block::Lanes::value_type;
    constexpr std::size_t kLanes = std::tuple_size_v<typename Block::Lanes>;
    for (int degree = 1; degree <= 3; ++degree) {
      const std::string name = "splat/" + kind + "/" + std::to_string(kLanes) + "_splats/degree:";
      add_row(name + std::to_string(degree), [&in, degree](std::size_t i) {
        Block block;
        for (std::size_t l = 0; l < kLanes; ++l) {
          const std::size_t s = (i + l * 31) % kInputs;
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) {
              block.linear[static_cast<std::size_t>(3 * r + c)][l] = static_cast<Number>(in.linears[s](r, c));
              block.rotation[static_cast<std::size_t>(3 * r + c)][l] = static_cast<Number>(in.rotations[s](r, c));
            }
          }
          for (std::size_t k = 0; k < 3; ++k) {
            block.log_scale[k][l] = static_cast<Number>(in.splats[s].log_scale(static_cast<Eigen::Index>(k)));
          }
          for (std::size_t k = 0; k < 4; ++k) {
            block.rot[k][l] = static_cast<Number>(in.splats[s].rotation(static_cast<Eigen::Index>(k)));
          }
          for (std::size_t c = 0; c < 45; ++c) block.f_rest[c][l] = in.f_rest[s][c];
        }
        deform_splat_block(block, degree);
        benchmark::DoNotOptimize(block);
      });
    }
  };
  add_block_rows.template operator()<SplatBlock>("deform_splat_block");
  add_block_rows.template operator()<SplatBlockFloat>("deform_splat_block_float");
  add_row("attribute/deform_normal", [&in](std::size_t i) {
    Vec3 out = deform_normal(in.linears[i], in.normals[i]);
    benchmark::DoNotOptimize(out);
  });
  add_row("attribute/deform_quaternion_xyzw", [&in](std::size_t i) {
    Vec4 out = deform_quaternion_xyzw(in.rotations[i], in.quaternions[i]);
    benchmark::DoNotOptimize(out);
  });
  add_row("attribute/deform_attribute/matrix:16", [&in](std::size_t i) {
    std::array<double, 16> m = {1, 0, 0, 1, 0, 1, 0, 2, 0, 0, 1, 3, 0, 0, 0, 1};
    deform_attribute(AttributeType::Matrix, in.frames[i], m);
    benchmark::DoNotOptimize(m);
  });
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  return probedeform::bench::run_google_benchmarks(argc, argv, probedeform::register_attribute_rules);
}
