// make_vdb_cache: the inputs of the end-to-end VDB benchmark
// (bench/vdb_cache_bench.sh), seeded, the same on every run.
//
//   build/bench/make_vdb_cache [--points N] [--out DIR]
//
// Writes into DIR:
//   cache.vdb        N points (default 10M) in a few Gaussian blobs inside [-3, 3]³: one
//                    PointDataGrid "points", P fxpt16 with the voxel size that
//                    openvdb::points::computeVoxelSize picks for 8 points per voxel, `v`
//                    (vec3s), `id` (int32, the point's index in generation order) and `Cd`
//                    (vec3s, its blob's colour).
//   rig.json         8 probes over the cloud, rest and pose as row-major matrices (each pose
//                    moved, turned and scaled a little), inverse weights power 2, linear
//                    normalisation, blend lie.
//   linear_blend.ax  the same weights and a plain linear blend of the probes' transforms
//                    A_i = M_i M0_i^-1, for OpenVDB AX (`vdb_ax --opt O3 -i cache.vdb -f
//                    linear_blend.ax -o out.vdb`): what `probedeform deform rig.json
//                    cache.vdb --blend linear` computes, in float.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/points/PointAttribute.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointCount.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "bench_program.hpp"
#include "bench_scene.hpp"
#include "math/probe.hpp"

namespace probedeform::bench {
namespace {

constexpr std::size_t kDefaultPoints = 10'000'000;
constexpr int kProbeCount = 8;
constexpr int kBlobCount = 5;
constexpr double kBoxHalfWidth = 3.0;         // points lie in [-3, 3]³
constexpr double kBlobCentreRange = 2.0;      // blob centres and probes in [-2, 2]³
constexpr std::uint32_t kPointsPerVoxel = 8;  // Houdini's and vdb_tool's default
// The rig's weights: inverse falloff s r / d^p, every probe of radius and strength 1.
constexpr double kWeightPower = 2.0;
constexpr double kProbeRadius = 1.0;

struct Cloud {
  std::vector<openvdb::Vec3f> positions, velocities, colours;
  std::vector<openvdb::Int32> ids;
};

// Points drawn from kBlobCount Gaussian blobs of different sizes, each with its own drift
// velocity and colour; every point also gets a little velocity noise (so `v` is not
// uniform per blob) and is clamped into the box.
Cloud make_cloud(std::size_t points, RandomGeometry& random) {
  struct Blob {
    Vec3 centre, drift;
    double sigma;
    openvdb::Vec3f colour;
  };
  std::vector<Blob> blobs;
  for (int b = 0; b < kBlobCount; ++b) {
    const Vec3 centre = random.vector(kBlobCentreRange), drift = random.vector(1.0);
    const double sigma = random.uniform(0.3, 0.8);
    const openvdb::Vec3f colour(static_cast<float>(random.uniform(0, 1)), static_cast<float>(random.uniform(0, 1)),
                                static_cast<float>(random.uniform(0, 1)));
    blobs.push_back({centre, drift, sigma, colour});
  }
  SeededRandom& draws = random.engine();
  constexpr double kVelocityNoise = 0.1;
  Cloud cloud;
  cloud.positions.resize(points);
  cloud.velocities.resize(points);
  cloud.colours.resize(points);
  cloud.ids.resize(points);
  for (std::size_t i = 0; i < points; ++i) {
    const Blob& blob = blobs[static_cast<std::size_t>(draws.uniform() * kBlobCount)];
    openvdb::Vec3f p, v;
    for (int k = 0; k < 3; ++k) {
      const double x = blob.centre[k] + blob.sigma * draws.normal();
      p[k] = static_cast<float>(std::clamp(x, -kBoxHalfWidth, kBoxHalfWidth));
      v[k] = static_cast<float>(blob.drift[k] + kVelocityNoise * draws.normal());
    }
    cloud.positions[i] = p;
    cloud.velocities[i] = v;
    cloud.colours[i] = blob.colour;
    cloud.ids[i] = static_cast<openvdb::Int32>(i);
  }
  return cloud;
}

// OpenVDB's own recipe for a point grid from flat arrays: bucket once, then every attribute in that order.
void write_cache(const Cloud& cloud, const std::filesystem::path& path) {
  namespace points = openvdb::points;
  const points::PointAttributeVector<openvdb::Vec3f> positions(cloud.positions);
  const float voxel_size = points::computeVoxelSize(positions, kPointsPerVoxel);
  const auto transform = openvdb::math::Transform::createLinearTransform(voxel_size);
  const auto index = openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(positions, *transform);
  auto grid =
      points::createPointDataGrid<points::FixedPointCodec<false>, points::PointDataGrid>(*index, positions, *transform);
  auto& tree = grid->tree();
  points::appendAttribute<openvdb::Vec3f>(tree, "v");
  points::populateAttribute(tree, index->tree(), "v", points::PointAttributeVector<openvdb::Vec3f>(cloud.velocities));
  points::appendAttribute<openvdb::Int32>(tree, "id");
  points::populateAttribute(tree, index->tree(), "id", points::PointAttributeVector<openvdb::Int32>(cloud.ids));
  points::appendAttribute<openvdb::Vec3f>(tree, "Cd");
  points::populateAttribute(tree, index->tree(), "Cd", points::PointAttributeVector<openvdb::Vec3f>(cloud.colours));
  grid->setName("points");
  openvdb::io::File(path.string()).write({grid});
  std::printf("make_vdb_cache: %s: %llu points, voxel size %g, %llu leaves\n", path.c_str(),
              static_cast<unsigned long long>(points::pointCount(tree)), static_cast<double>(voxel_size),
              static_cast<unsigned long long>(tree.leafCount()));
}

struct Probe {
  Mat4 rest, pose;
};

// Rest frames at random places over the blobs with random axes; each pose turns the frame
// by up to 0.6 rad, scales it by 0.85-1.2 along random axes, and moves it by up to 0.3.
std::vector<Probe> make_probes(RandomGeometry& random) {
  constexpr double kMaxTurn = 0.6, kMinScale = 0.85, kMaxScale = 1.2, kMaxMove = 0.3;
  std::vector<Probe> probes;
  for (int i = 0; i < kProbeCount; ++i) {
    const Vec3 centre = random.vector(kBlobCentreRange);
    const Mat3 axes = random.rotation(std::numbers::pi);
    const Mat3 change = random.rotation(kMaxTurn) * random.stretch(kMinScale, kMaxScale);
    probes.push_back({make_affine(axes, centre), make_affine(change * axes, centre + random.vector(kMaxMove))});
  }
  return probes;
}

nlohmann::json row_major(const Mat4& m) {
  nlohmann::json values = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) values.push_back(m(r, c));
  }
  return values;
}

void write_rig(const std::vector<Probe>& probes, const std::filesystem::path& path) {
  nlohmann::json rig = {{"version", 1},
                        {"blend", "lie"},
                        {"weights", {{"mode", "inverse"}, {"power", kWeightPower}, {"normalise", "linear"}}}};
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < probes.size(); ++i) {
    list.push_back({{"name", "p" + std::to_string(i)},
                    {"radius", kProbeRadius},
                    {"rest", {{"matrix", row_major(probes[i].rest)}}},
                    {"pose", {{"matrix", row_major(probes[i].pose)}}}});
  }
  rig["probes"] = list;
  std::ofstream(path) << rig.dump(2) << '\n';
}

// An AX float literal: 9 significant digits round-trip a float; AX wants a decimal point
// (1.0f, 1.0e-24f, not 1f).
std::string float_literal(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  std::string literal = text;
  if (literal.find('.') == std::string::npos) literal.insert(std::min(literal.find('e'), literal.size()), ".0");
  return literal + "f";
}

std::string vec3f_literal(const Vec3& v) {
  return "{" + float_literal(v[0]) + ", " + float_literal(v[1]) + ", " + float_literal(v[2]) + "}";
}

// The AX kernel. AX has no arrays, so the probes are unrolled. Each transform is blended
// element-wise as columns (Σ w_i a_ij for column j of Â_i, Σ w_i b_i for its offset
// b_i = T(A_i)): vector × scalar, not AX's matrix × scalar, which it compiles to a matrix
// product (with a warning). With weights summing to 1, x' = Ā x + b̄ is
// docs/math.md's linear blend x + Σ w_i (A_i x - x), and v' = Ā v is the deformer's J v.
void write_ax(const std::vector<Probe>& probes, const std::filesystem::path& path) {
  std::ofstream ax(path);
  ax << "// Generated by bench/make_vdb_cache for rig.json: inverse weights w_i = r_i / d_i^2,\n"
        "// normalised to sum 1, and a plain linear blend of the probes' transforms\n"
        "// A_i = M_i M0_i^-1, applied to P and (its linear part) to v.\n"
        "vec3f x = v@P;  // world space; a bare @P would be a float attribute\n"
        "vec3f a0 = {0.0f, 0.0f, 0.0f};  // the columns of the blended linear part\n"
        "vec3f a1 = {0.0f, 0.0f, 0.0f};\n"
        "vec3f a2 = {0.0f, 0.0f, 0.0f};\n"
        "vec3f b = {0.0f, 0.0f, 0.0f};   // the blended offset\n"
        "float total = 0.0f;\n"
        "float w = 0.0f;\n";
  // A point closer to a centre than kOnCentreDistance (relative to the radius) takes that
  // probe alone (math.md "Weights"): flooring d² at that distance squared gives the same
  // weights to float precision, without a branch (1e-24 is still a normal float).
  const double floor_d2 = kOnCentreDistance * kOnCentreDistance * kProbeRadius * kProbeRadius;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const Mat4 a = probe_transform(probes[i].rest, probes[i].pose);
    ax << "// probe p" << i << "\n"
       << "vec3f c" << i << " = " << vec3f_literal(translation_part(probes[i].rest)) << ";\n"
       << "w = " << float_literal(kProbeRadius) << " / max(lengthsq(x - c" << i << "), " << float_literal(floor_d2)
       << ");\n"
       << "total += w;\n";
    for (int j = 0; j < 3; ++j) {
      ax << "a" << j << " += w * " << vec3f_literal(a.block<3, 1>(0, j)) << ";\n";
    }
    ax << "b += w * " << vec3f_literal(translation_part(a)) << ";\n";
  }
  ax << "float normalise = 1.0f / total;\n"
        "a0 *= normalise;\n"
        "a1 *= normalise;\n"
        "a2 *= normalise;\n"
        "b *= normalise;\n"
        "v@P = a0 * x[0] + a1 * x[1] + a2 * x[2] + b;\n"
        "vec3f velocity = v@v;\n"
        "v@v = a0 * velocity[0] + a1 * velocity[1] + a2 * velocity[2];\n";
}

int run(int argc, char** argv) {
  CLI::App app("Writes the VDB benchmark's cache.vdb, rig.json and linear_blend.ax");
  std::size_t points = kDefaultPoints;
  std::filesystem::path out = ".";
  app.add_option("--points", points, "number of points")->check(CLI::PositiveNumber);
  app.add_option("--out", out, "output folder (created if missing)");
  CLI11_PARSE(app, argc, argv);
  std::filesystem::create_directories(out);
  openvdb::initialize();
  RandomGeometry random(kSceneSeed);
  const std::vector<Probe> probes = make_probes(random);
  write_rig(probes, out / "rig.json");
  write_ax(probes, out / "linear_blend.ax");
  write_cache(make_cloud(points, random), out / "cache.vdb");
  return 0;
}

}  // namespace
}  // namespace probedeform::bench

int main(int argc, char** argv) {
  return probedeform::bench::run_main("make_vdb_cache", probedeform::bench::run, argc, argv);
}
