// The splats' float path of TypedBatch (pipeline/typed_attributes.hpp) where the simd
// kernel hands J and R_J over as float columns and each splat's row is read once (a tile
// transposed in registers, math/splat_block.hpp splat_rows_to_tile) against the path every
// other plan takes (double maps, scalar by scalar): the same bits in every property, on a
// 3DGS file kept in its rows as read and on one held in columns. And TypedBatch::deform_one_pass
// (the positions, normals and splats in one kernel pass) against the two calls it stands for
// (SimdDeformer::deform_points for the batch, then deform): the same bits, the same points
// isolated, the same point named where one is deformed to a non-finite position.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "deform/non_finite_point.hpp"
#include "io/column.hpp"
#include "io/ply.hpp"
#include "pipeline/attribute_plan.hpp"
#include "pipeline/point_attributes.hpp"
#include "pipeline/typed_attributes.hpp"
#include "simd/simd_deformer.hpp"
#include "support/bad_points.hpp"
#include "support/random_rig.hpp"

namespace probedeform::testing {
namespace {

constexpr std::size_t kSplats = 2100;  // not a whole number of blocks or pieces

// The 3DGS layout: x y z nx ny nz f_dc_0..2 f_rest_0..44 opacity scale_0..2 rot_0..3.
io::PlyFile splats(RandomGeometry& random) {
  io::PlyFile file;
  auto& vertex = file.add_element("vertex", kSplats);
  std::vector<std::string> names = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int c = 0; c < 45; ++c) names.push_back("f_rest_" + std::to_string(c));
  for (const char* name : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
    names.emplace_back(name);
  for (const std::string& name : names) {
    const bool scale = name.starts_with("scale_"), position = name.size() == 1;
    std::vector<float> values(kSplats);
    for (float& v : values) {
      v = static_cast<float>(scale ? random.uniform(-6.0, -1.0) : random.uniform(position ? -2.0 : -1.0, 2.0));
    }
    if (name == "x") values[9] = std::numeric_limits<float>::quiet_NaN();  // left unchanged
    vertex.add_property(name, io::Column(values));
  }
  return file;
}

DeformFrame lie_frame(RandomGeometry& random) {
  DeformFrame frame;
  frame.blend = BlendMode::Lie;
  for (int i = 0; i < 6; ++i) {
    const Mat4 rest = random.frame(1.5);
    const ProbeParameters p = parametrise(rest, random.pose_of(rest, 2.0));
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(0.8, 2.0), random.uniform(0.5, 1.5)});
  }
  return frame;
}

// Points [begin, end) of `file` deformed by the splat rules, by the float columns or not.
void deform_splats(io::PlyFile& file, const DeformFrame& frame, std::size_t begin, std::size_t end,
                   bool float_columns) {
  AttributePlan plan = plan_attributes(file, AttributeRequest{}, "splats.ply");
  ASSERT_TRUE(plan.splats.has_value());
  // nx ny nz are the backend's normals in a deform run (pipeline/file_plan.cpp): splats alone.
  plan.attributes.clear();
  const std::size_t n = end - begin;
  std::vector<double> rest(3 * n), deformed(3 * n);
  file.read_vec3_range({"x", "y", "z"}, begin, rest);
  const simd::SimdDeformer simd;
  (void)simd.deform_points(frame, {rest, deformed, {}, {}, {}});
  TypedBatch batch;
  batch.read(file, plan, begin, n);
  batch.deform(plan, frame, rest, {}, deformed, &simd, float_columns);
  batch.write(file, plan);
}

void expect_same_bits(const io::PlyFile& a, const io::PlyFile& b, const io::PlyFile& input) {
  std::size_t changed = 0;
  for (const io::AttributeInfo& info : a.attributes()) {
    const std::vector<double> x = a.read_scalar(info.name), y = b.read_scalar(info.name);
    ASSERT_EQ(x.size(), y.size());
    EXPECT_EQ(std::memcmp(x.data(), y.data(), x.size() * sizeof(double)), 0) << info.name;
    const std::vector<double> before = input.read_scalar(info.name);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const bool same = std::memcmp(&x[i], &before[i], sizeof(double)) == 0;
      changed += same ? 0 : 1;
      // Outside the batch, the unchanged splat, and what no rule touches: as they were.
      const bool kept =
          i < 3 || i >= kSplats - 5 || i == 9 ||
          !(info.name.starts_with("scale_") || info.name.starts_with("rot_") || info.name.starts_with("f_rest_"));
      if (kept) {
        EXPECT_TRUE(same) << info.name << " of splat " << i;
      }
    }
  }
  EXPECT_GT(changed, 40 * kSplats);  // the rules did change the splats
}

TEST(TypedSplatRows, FloatColumnsAndRowsGiveTheSameBits) {
  RandomGeometry random(12);
  const io::PlyFile input = splats(random);
  const DeformFrame frame = lie_frame(random);
  // In its columns, as made.
  io::PlyFile columns_new = input, columns_old = input;
  deform_splats(columns_new, frame, 3, kSplats - 5, true);
  deform_splats(columns_old, frame, 3, kSplats - 5, false);
  expect_same_bits(columns_new, columns_old, input);
  // In its rows as read.
  const fs::path dir = scratch("typed_splat_rows");
  input.save(dir / "splats.ply");
  io::PlyFile rows_new = io::PlyFile::load(dir / "splats.ply"), rows_old = io::PlyFile::load(dir / "splats.ply");
  ASSERT_TRUE(rows_new.find_element("vertex")->find("rot_0")->in_rows());
  deform_splats(rows_new, frame, 3, kSplats - 5, true);
  deform_splats(rows_old, frame, 3, kSplats - 5, false);
  ASSERT_TRUE(rows_new.find_element("vertex")->find("rot_0")->in_rows());
  expect_same_bits(rows_new, rows_old, input);
  expect_same_bits(rows_new, columns_new, input);
}

// What a batch of all of `file`'s splats comes out as: positions, normals, what was
// isolated, or the error's text and point.
struct Deformed {
  std::vector<double> positions, normals;
  IsolatedPoints isolated;
  std::string error;
  std::size_t error_point = 0;
};

enum class Pass { Two, One, OneBound };

// The splats of `file` deformed with `mask`: in the two calls, or in one kernel pass with the
// positions and normals in buffers or bound in the file (TypedBatch::bind_positions,
// bind_normals); the positions and normals written to the file after, where not bound
// (bound, `positions` and `normals` are left as they were read).
Deformed deform_batch(io::PlyFile& file, const DeformFrame& frame, std::span<const double> mask, Pass pass) {
  AttributePlan plan = plan_attributes(file, AttributeRequest{}, "splats.ply");
  plan.attributes.clear();  // nx ny nz are the backend's normals
  const std::size_t n = file.point_count();
  const AttributeTriple xyz = {"x", "y", "z"}, nxyz = {"nx", "ny", "nz"};
  std::vector<double> rest(3 * n);
  file.read_vec3_range(xyz, 0, rest);
  Deformed out{rest, std::vector<double>(3 * n), {}, {}, 0};
  file.read_vec3_range(nxyz, 0, out.normals);
  const simd::SimdDeformer simd;
  TypedBatch batch;
  batch.read(file, plan, 0, n);
  EXPECT_TRUE(batch.float_splats_only(plan));
  const bool bound = pass == Pass::OneBound;
  EXPECT_EQ(bound && batch.bind_positions(file, xyz) && batch.bind_normals(file, nxyz), bound);
  try {
    if (pass == Pass::Two) {
      out.isolated = simd.deform_points(frame, {rest, out.positions, mask, {}, {out.normals}});
      batch.deform(plan, frame, rest, mask, out.positions, &simd);
    } else if (bound) {
      out.isolated = batch.deform_one_pass(plan, frame, {}, mask, {}, {}, simd);
    } else {
      out.isolated = batch.deform_one_pass(plan, frame, out.positions, mask, {}, {out.normals}, simd);
    }
  } catch (const NonFinitePointError& error) {
    out.error = error.what();
    out.error_point = error.point();
  }
  if (!bound) {
    file.write_vec3_range(xyz, 0, out.positions);
    file.write_vec3_range(nxyz, 0, out.normals);
  }
  return out;
}

void expect_same(const std::vector<double>& a, const std::vector<double>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0) << what;
}

// With a mask (one NaN), a NaN splat and one beyond float's reach (computed in double), by
// brute force (6 probes) and with the probe grid (125 probes, cutoff weights).
TEST(TypedSplatRows, OnePassGivesTheTwoCallsBits) {
  RandomGeometry random(13);
  io::PlyFile input = splats(random);
  auto& vertex = *input.find_element("vertex");
  vertex.find("y")->values().values<float>()[20] = 0x1p61F;  // far: the reference takes it
  std::vector<double> mask(kSplats);
  for (double& m : mask) m = random.uniform(0.0, 1.0);
  mask[30] = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<std::string, DeformFrame>> frames = {{"brute force", lie_frame(random)},
                                                                   {"grid", lattice_frame(random, 5)}};
  const fs::path dir = scratch("typed_splat_one_pass");
  input.save(dir / "splats.ply");
  for (const auto& [what, frame] : frames) {
    for (const bool rows : {false, true}) {
      for (const Pass pass : {Pass::One, Pass::OneBound}) {
        const std::string name = what + (rows ? ", rows" : ", columns") + (pass == Pass::One ? "" : ", bound");
        io::PlyFile one = rows ? io::PlyFile::load(dir / "splats.ply") : input;
        io::PlyFile two = rows ? io::PlyFile::load(dir / "splats.ply") : input;
        const Deformed a = deform_batch(one, frame, mask, pass), b = deform_batch(two, frame, mask, Pass::Two);
        EXPECT_TRUE(a.error.empty() && b.error.empty()) << name << ": " << a.error << b.error;
        if (pass == Pass::One) {  // the doubles; bound, they are the file's values, compared below
          expect_same(a.positions, b.positions, name + ": positions");
          expect_same(a.normals, b.normals, name + ": normals");
        }
        EXPECT_EQ(a.isolated.non_finite, 1u) << name;
        EXPECT_EQ(a.isolated.nan_mask, 1u) << name;
        EXPECT_EQ(a.isolated.far, 1u) << name;
        EXPECT_EQ(b.isolated.non_finite, a.isolated.non_finite) << name;
        EXPECT_EQ(b.isolated.nan_mask, a.isolated.nan_mask) << name;
        EXPECT_EQ(b.isolated.far, a.isolated.far) << name;
        std::size_t changed = 0;
        for (const io::AttributeInfo& info : one.attributes()) {
          const std::vector<double> x = one.read_scalar(info.name), y = two.read_scalar(info.name);
          expect_same(x, y, name + ": " + info.name);
          const std::vector<double> before = input.read_scalar(info.name);
          for (std::size_t i = 0; i < x.size(); ++i) changed += std::memcmp(&x[i], &before[i], sizeof(double)) ? 1 : 0;
        }
        EXPECT_GT(changed, 20 * kSplats) << name;  // the rules did change the splats (the lattice: some)
      }
    }
  }
}

// Two splats deformed to non-finite positions, in different pieces: the lower is named.
TEST(TypedSplatRows, OnePassNamesTheLowestNonFinitePoint) {
  RandomGeometry random(14);
  io::PlyFile input = splats(random);
  auto& vertex = *input.find_element("vertex");
  for (const std::size_t k : {std::size_t{2060}, std::size_t{1500}}) {
    for (const char* axis : {"x", "y", "z"}) vertex.find(axis)->values().values<float>()[k] = 10.1F;  // at the tip
  }
  const DeformFrame frame = overflowing_frame(random, 8);
  io::PlyFile two = input;
  const Deformed b = deform_batch(two, frame, {}, Pass::Two);
  for (const Pass pass : {Pass::One, Pass::OneBound}) {
    io::PlyFile one = input;
    const Deformed a = deform_batch(one, frame, {}, pass);
    EXPECT_EQ(a.error_point, 1500u);
    EXPECT_EQ(a.error, b.error);
    EXPECT_EQ(a.error, "point 1500: deformed to a non-finite position (probe 'tip')");
  }
}

// The command line: a splat file with normals, a mask (one NaN), a NaN splat and a far one,
// deformed on the simd backend in one pass, positions and normals where they lie in the
// file's rows, against the same with --check (which takes the two calls): the same bytes,
// and the same points reported left unchanged or computed in double.
TEST(TypedSplatRows, OnePassWritesWhatTheTwoCallsWrite) {
  RandomGeometry random(15);
  io::PlyFile input = splats(random);
  auto& vertex = *input.find_element("vertex");
  vertex.find("y")->values().values<float>()[20] = 0x1p61F;
  std::vector<float> stiffness(kSplats);
  for (float& m : stiffness) m = static_cast<float>(random.uniform(0.0, 1.0));
  stiffness[30] = std::numeric_limits<float>::quiet_NaN();
  vertex.add_property("stiffness", io::Column(stiffness));
  const fs::path dir = scratch("typed_splat_one_pass_cli");
  input.save(dir / "splats.ply");
  write_text(dir / "rig.json", R"({"version": 1, "blend": "lie", "weights": {"mode": "inverse", "mask": "stiffness"},
    "probes": [{"name": "a", "radius": 2, "rest": {"position": [-1, 0, 0]},
                "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 70}, "scale": [2, 1, 1]}},
               {"name": "b", "radius": 2, "rest": {"position": [1, 0.5, 0]},
                "pose": {"rotate": {"axis": [1, 0, 0], "degrees": -50}, "translate": [0, 0.5, 0]}}]})");
  const auto deform = [&](const std::string& out, const std::string& options) {
    const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "splats.ply").string() + " -o " +
                                (dir / out).string() + " --backend simd" + options,
                            dir);
    EXPECT_EQ(r.status, 0) << r.err;
    std::string warning;  // the line about the points left unchanged
    for (std::size_t at = 0, end = 0; at < r.err.size(); at = end + 1) {
      end = r.err.find('\n', at);
      const std::string line = r.err.substr(at, end - at);
      if (line.find("left unchanged") != std::string::npos) warning = line;
      if (end == std::string::npos) break;
    }
    return warning;
  };
  const std::string one = deform("one.ply", ""), two = deform("two.ply", " --check");
  EXPECT_NE(one.find("1 point with non-finite coordinates left unchanged"), std::string::npos) << one;
  EXPECT_NE(one.find("1 point with a NaN mask left unchanged"), std::string::npos) << one;
  EXPECT_NE(one.find("computed in double"), std::string::npos) << one;
  EXPECT_EQ(one, two);
  const std::string written = read_file(dir / "one.ply");
  EXPECT_EQ(written, read_file(dir / "two.ply"));
  EXPECT_NE(written, read_file(dir / "splats.ply"));
}

}  // namespace
}  // namespace probedeform::testing
