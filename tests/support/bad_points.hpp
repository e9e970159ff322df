#pragma once
// Each point stands alone (deform/point_isolation.hpp), the same checks for every backend:
// a point with a NaN, +Inf, -Inf or finite 1e308 coordinate, put first, in the middle or
// last of a chunk, comes out bit for bit as it went in (1e308: as the double reference
// deforms it alone), with its vectors and normals (and velocity) unchanged, and every other
// point comes out bit for bit as in the same run without that point.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "math/probe.hpp"
#include "support/random_rig.hpp"

namespace probedeform::testing {

// What a deformer is handed, and what it gives back.
using DeformCall = std::function<void(const DeformFrame&, const PointBuffers&)>;
using VelocityCall = std::function<void(const DeformFrame&, const DeformFrame&, double, std::span<const double>,
                                        std::span<const double>, std::span<double>)>;

// 2^61: beyond float's bound and still blended in double (inverse weights reach it).
inline const std::vector<double> kBadCoordinates = {std::numeric_limits<double>::quiet_NaN(),
                                                    std::numeric_limits<double>::infinity(),
                                                    -std::numeric_limits<double>::infinity(), 1e308, -0x1p61};

struct BadCloud {
  std::vector<double> rest, mask, vectors, normals;  // one attribute of each kind
  std::size_t size() const { return rest.size() / 3; }
};

// n points in [lo, hi]³, a mask in [0, 1], vectors and unit normals.
inline BadCloud random_bad_cloud(RandomGeometry& random, std::size_t n, double lo, double hi) {
  BadCloud cloud;
  for (std::size_t i = 0; i < 3 * n; ++i) cloud.rest.push_back(random.uniform(lo, hi));
  for (std::size_t i = 0; i < n; ++i) cloud.mask.push_back(random.uniform(0.0, 1.0));
  for (std::size_t i = 0; i < 3 * n; ++i) cloud.vectors.push_back(random.uniform(-2.0, 2.0));
  cloud.normals = random.unit_vectors(n);
  return cloud;
}

// `cloud` with a point inserted at `at`: a copy of its neighbour's values with `coordinate`
// (0, 1 or 2) set to `value`, or with the mask set to `mask`.
inline BadCloud with_point(const BadCloud& cloud, std::size_t at, int coordinate, double value, double mask = 0.5) {
  BadCloud out = cloud;
  const std::size_t from = at < cloud.size() ? at : at - 1;
  const auto insert3 = [&](std::vector<double>& v, const std::vector<double>& source) {
    v.insert(v.begin() + static_cast<std::ptrdiff_t>(3 * at), source.begin() + static_cast<std::ptrdiff_t>(3 * from),
             source.begin() + static_cast<std::ptrdiff_t>(3 * from + 3));
  };
  insert3(out.rest, cloud.rest);
  insert3(out.vectors, cloud.vectors);
  insert3(out.normals, cloud.normals);
  out.rest[3 * at + static_cast<std::size_t>(coordinate)] = value;
  out.mask.insert(out.mask.begin() + static_cast<std::ptrdiff_t>(at), mask);
  return out;
}

struct BadResult {
  std::vector<double> positions, vectors, normals;
};

inline BadResult deform_cloud(const DeformCall& deform, const DeformFrame& frame, const BadCloud& cloud,
                              bool with_mask = true) {
  BadResult r{std::vector<double>(cloud.rest.size()), cloud.vectors, cloud.normals};
  deform(frame, PointBuffers{cloud.rest,
                             r.positions,
                             with_mask ? std::span<const double>(cloud.mask) : std::span<const double>(),
                             {r.vectors},
                             {r.normals}});
  return r;
}

inline std::vector<double> velocity_of(const VelocityCall& add_velocity, const DeformFrame& before,
                                       const DeformFrame& after, const BadCloud& cloud) {
  std::vector<double> velocity = cloud.vectors;
  add_velocity(before, after, 24.0, cloud.rest, cloud.mask, velocity);
  return velocity;
}

// Whether a[3i ..] and b[3j ..] hold the same bits.
inline bool same_bits(const std::vector<double>& a, std::size_t i, const std::vector<double>& b, std::size_t j) {
  return std::memcmp(a.data() + 3 * i, b.data() + 3 * j, 3 * sizeof(double)) == 0;
}

// Every point of `with` but `at` against point (i < at ? i : i - 1) of `without`, bit for bit.
inline void expect_others_unchanged(const std::vector<double>& with, const std::vector<double>& without, std::size_t at,
                                    const std::string& what) {
  std::size_t differ = 0, first = 0;
  for (std::size_t i = 0; i < with.size() / 3; ++i) {
    if (i == at || same_bits(with, i, without, i < at ? i : i - 1)) continue;
    if (differ++ == 0) first = i;
  }
  EXPECT_EQ(differ, 0u) << what << ": " << differ << " other points differ, the first " << first;
}

inline std::string describe_bad(double value, std::size_t at, int coordinate) {
  return "coordinate " + std::to_string(coordinate) + " = " + std::to_string(value) + " at point " + std::to_string(at);
}

// Case v of a point inserted at `at`: kBadCoordinates[v] in coordinate at % 3, or (v one
// past them) finite coordinates and a NaN mask.
struct BadCase {
  BadCloud cloud;
  std::string name;
  bool far = false;  // finite: the double reference's
};

inline BadCase bad_case(const BadCloud& cloud, std::size_t at, std::size_t v, const std::string& what) {
  if (v == kBadCoordinates.size()) {
    return {with_point(cloud, at, 0, cloud.rest[3 * (at % cloud.size())], std::numeric_limits<double>::quiet_NaN()),
            what + ", a NaN mask at point " + std::to_string(at), false};
  }
  const int coordinate = static_cast<int>(at % 3);
  return {with_point(cloud, at, coordinate, kBadCoordinates[v]),
          what + ", " + describe_bad(kBadCoordinates[v], at, coordinate), std::isfinite(kBadCoordinates[v])};
}

// The checks of this file's header for `deform`, at each of `places` (indices in the cloud
// with the point inserted), for every bad coordinate and for a NaN mask value.
inline void expect_each_point_stands_alone(const DeformCall& deform, const DeformFrame& frame, const BadCloud& cloud,
                                           std::span<const std::size_t> places, const std::string& what) {
  const BadResult without = deform_cloud(deform, frame, cloud);
  for (const std::size_t at : places) {
    for (std::size_t v = 0; v <= kBadCoordinates.size(); ++v) {
      const auto [bad, case_name, far] = bad_case(cloud, at, v, what);
      const BadResult with = deform_cloud(deform, frame, bad);
      if (far) {
        // Far: the double reference's result, which takes it as any point.
        const BadCloud alone{std::vector<double>(bad.rest.begin() + 3 * at, bad.rest.begin() + 3 * at + 3),
                             {bad.mask[at]},
                             std::vector<double>(bad.vectors.begin() + 3 * at, bad.vectors.begin() + 3 * at + 3),
                             std::vector<double>(bad.normals.begin() + 3 * at, bad.normals.begin() + 3 * at + 3)};
        const BadResult reference =
            deform_cloud([](const DeformFrame& f, const PointBuffers& p) { deform_points(f, p); }, frame, alone);
        EXPECT_TRUE(same_bits(with.positions, at, reference.positions, 0)) << case_name << ": position";
        EXPECT_TRUE(same_bits(with.vectors, at, reference.vectors, 0)) << case_name << ": vector";
        EXPECT_TRUE(same_bits(with.normals, at, reference.normals, 0)) << case_name << ": normal";
      } else {
        EXPECT_TRUE(same_bits(with.positions, at, bad.rest, at)) << case_name << ": position";
        EXPECT_TRUE(same_bits(with.vectors, at, bad.vectors, at)) << case_name << ": vector";
        EXPECT_TRUE(same_bits(with.normals, at, bad.normals, at)) << case_name << ": normal";
      }
      expect_others_unchanged(with.positions, without.positions, at, case_name + ", positions");
      expect_others_unchanged(with.vectors, without.vectors, at, case_name + ", vectors");
      expect_others_unchanged(with.normals, without.normals, at, case_name + ", normals");
    }
  }
}

// The same for the velocity from motion (the cloud's vectors as the velocity read).
inline void expect_each_velocity_stands_alone(const VelocityCall& add_velocity, const DeformFrame& before,
                                              const DeformFrame& after, const BadCloud& cloud,
                                              std::span<const std::size_t> places, const std::string& what) {
  const std::vector<double> without = velocity_of(add_velocity, before, after, cloud);
  for (const std::size_t at : places) {
    for (std::size_t v = 0; v <= kBadCoordinates.size(); ++v) {
      const auto [bad, case_name, far] = bad_case(cloud, at, v, what);
      const std::vector<double> with = velocity_of(add_velocity, before, after, bad);
      if (far) {
        std::vector<double> alone(bad.vectors.begin() + 3 * at, bad.vectors.begin() + 3 * at + 3);
        add_motion_velocity(before, after, 24.0, std::span(bad.rest).subspan(3 * at, 3),
                            std::span(bad.mask).subspan(at, 1), alone);
        EXPECT_TRUE(same_bits(with, at, alone, 0)) << case_name << ": velocity";
      } else {
        EXPECT_TRUE(same_bits(with, at, bad.vectors, at)) << case_name << ": velocity";
      }
      expect_others_unchanged(with, without, at, case_name + ", velocities");
    }
  }
}

// A frame of `count` random probes near [-2, 2]³ (inverse weights: every probe reaches
// every point), or a jittered lattice of side³ probes at spacing 1 (cutoff weights, about 8
// in reach of a point inside: the backends' probe grids), blended with lie.
inline DeformFrame lie_frame(RandomGeometry& random, int count) {
  DeformFrame frame;
  for (int i = 0; i < count; ++i) {
    const Mat4 rest = random.frame(1.5);
    const ProbeParameters p = parametrise(rest, random.pose_of(rest, 2.0));
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(0.5, 2.0), random.uniform(0.5, 1.5)});
    frame.probe_names.push_back("p" + std::to_string(i));
  }
  return frame;
}

inline DeformFrame lattice_frame(RandomGeometry& random, int side) {
  DeformFrame frame;
  WeightSettings cutoff;
  cutoff.falloff = Falloff::Cutoff;
  frame.weights.rotation = frame.weights.stretch = frame.weights.translation = cutoff;
  for (int i = 0; i < side * side * side; ++i) {
    Mat4 rest = random.frame(0.3);
    rest.topRightCorner<3, 1>() += Vec3(i % side, i / side % side, i / side / side);
    const ProbeParameters p = parametrise(rest, random.pose_of(rest, 2.0));
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(1.1, 1.4), random.uniform(0.5, 1.5)});
    frame.probe_names.push_back("p" + std::to_string(i));
  }
  return frame;
}

// The same probes half a frame on: each pose moved a little; with `spheres_move`, the
// centres too (a grid's cells and lists change), else they stay.
inline DeformFrame moved_frame(const DeformFrame& frame, RandomGeometry& random, bool spheres_move = false) {
  DeformFrame moved = frame;
  for (std::size_t i = 0; i < moved.probes.size(); ++i) {
    ProbeParameters p = moved.probes[i].parameters;
    p.displacement += random.vector(0.2);
    p.omega += random.vector(0.1);
    if (spheres_move) p.centre += random.vector(0.3);
    moved.probes[i] = prepare_blend_probe(BlendMode::Lie, p, "p");
    moved.weight_probes[i].centre = p.centre;
  }
  return moved;
}

// A frame of `count` random probes with cutoff weights, unnormalised, and a probe 'tip' of
// strength 1e15 and radius 0.5 at (10, 10, 10) that stretches: exp(Ȳ) overflows at the
// points within its reach (`twin`: a second probe like it).
inline DeformFrame overflowing_frame(RandomGeometry& random, int count, bool twin = false) {
  DeformFrame frame = lie_frame(random, count);
  for (WeightSettings* ramp : {&frame.weights.rotation, &frame.weights.stretch, &frame.weights.translation}) {
    ramp->falloff = Falloff::Cutoff;
    ramp->normalisation = Normalisation::None;
  }
  for (const char* name : {"tip", "twin"}) {
    if (std::string(name) == "twin" && !twin) break;
    ProbeParameters p;
    p.centre = Vec3(10.0, 10.0, 10.0);
    p.log_stretch = Vec3(0.7, 0.7, 0.7).asDiagonal();
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, name));
    frame.weight_probes.push_back({p.centre, 0.5, 1e15});
    frame.probe_names.push_back(name);
  }
  return frame;
}

// A point within the reach of overflowing_frame's tip.
inline void put_at_the_tip(BadCloud& cloud, std::size_t k) {
  for (std::size_t a = 0; a < 3; ++a) cloud.rest[3 * k + a] = 10.1;
}

}  // namespace probedeform::testing
