// Generates the bundled assets (README "Assets"): meshes and clouds that reproduce the
// paper's examples. Deterministic: the same bytes on every run and machine (fixed seeds,
// std::mt19937 only, no distribution objects whose output is implementation-defined).
//
//   plate.ply      41x41 grid mesh in the xy plane                      (Figure 6)
//   pillar.ply     a capped cylinder with a painted `stiffness`         (Figure 8)
//   tentacle.ply   a tapered, curved tube, its tip at z = 3             (Figure 2)
//   particles.ply  100k points with v, id and a colour                  (Figure 3)
//   sphere.xyz     2000 points of a sphere with normals (text)
//   splats.ply     3072 Gaussian splats on an upright torus, SH degree 3 (3DGS layout)
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "io/column.hpp"
#include "io/ply.hpp"

namespace {

using probedeform::io::Column;
using probedeform::io::PlyEncoding;
using probedeform::io::PlyFile;
using probedeform::io::ScalarType;
constexpr double kPi = std::numbers::pi;

struct Mesh {
  std::vector<float> x, y, z;
  std::vector<std::int32_t> triangles;  // 3 per face
  void add_vertex(double px, double py, double pz) {
    x.push_back(static_cast<float>(px));
    y.push_back(static_cast<float>(py));
    z.push_back(static_cast<float>(pz));
  }
  std::int32_t vertex_count() const { return static_cast<std::int32_t>(x.size()); }
  void add_triangle(std::int32_t a, std::int32_t b, std::int32_t c) { triangles.insert(triangles.end(), {a, b, c}); }
};

PlyFile to_ply(const Mesh& mesh, const std::string& comment) {
  PlyFile ply(PlyEncoding::BinaryLittleEndian);
  ply.add_comment("probedeform asset: " + comment);
  auto& vertex = ply.add_element("vertex", mesh.x.size());
  vertex.add_property("x", Column(mesh.x));
  vertex.add_property("y", Column(mesh.y));
  vertex.add_property("z", Column(mesh.z));
  auto& face = ply.add_element("face", mesh.triangles.size() / 3);
  face.add_list_property("vertex_indices", ScalarType::UInt8, 3, Column(mesh.triangles));
  return ply;
}

// A (columns + 1) x (rows + 1) grid of quads, each split into two triangles.
void add_grid_faces(Mesh& mesh, std::int32_t first, int columns, int rows, bool wrap_columns) {
  const int stride = wrap_columns ? columns : columns + 1;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      const std::int32_t a = first + r * stride + c;
      const std::int32_t b = first + r * stride + (wrap_columns ? (c + 1) % columns : c + 1);
      const std::int32_t d = a + stride, e = b + stride;
      mesh.add_triangle(a, b, e);
      mesh.add_triangle(a, e, d);
    }
  }
}

Mesh make_plate() {
  constexpr int n = 40;
  Mesh mesh;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) mesh.add_vertex(-1.0 + 2.0 * i / n, -1.0 + 2.0 * j / n, 0.0);
  }
  add_grid_faces(mesh, 0, n, n, false);
  return mesh;
}

// A tube of `rings` circles of `segments` vertices around the centreline `centre(s)`,
// s in [0, 1], radius `radius(s)`, closed by a fan at each end.
template <class Centre, class Radius>
Mesh make_tube(int rings, int segments, Centre centre, Radius radius) {
  Mesh mesh;
  for (int r = 0; r <= rings; ++r) {
    const double s = static_cast<double>(r) / rings;
    const auto c = centre(s);
    for (int k = 0; k < segments; ++k) {
      const double a = 2.0 * kPi * k / segments;
      mesh.add_vertex(c[0] + radius(s) * std::cos(a), c[1] + radius(s) * std::sin(a), c[2]);
    }
  }
  add_grid_faces(mesh, 0, segments, rings, true);
  const auto bottom = centre(0.0), top = centre(1.0);
  const std::int32_t bottom_centre = mesh.vertex_count();
  mesh.add_vertex(bottom[0], bottom[1], bottom[2]);
  const std::int32_t top_centre = mesh.vertex_count();
  mesh.add_vertex(top[0], top[1], top[2]);
  const std::int32_t last_ring = rings * segments;
  for (int k = 0; k < segments; ++k) {
    const std::int32_t next = (k + 1) % segments;
    mesh.add_triangle(bottom_centre, next, k);
    mesh.add_triangle(top_centre, last_ring + k, last_ring + next);
  }
  return mesh;
}

Mesh make_pillar() {
  return make_tube(40, 24, [](double s) { return std::array<double, 3>{0.0, 0.0, 2.0 * s}; },
                   [](double) { return 0.3; });
}

// Stiffness painted on the pillar: soft (0.1) in a band around the middle, 1 elsewhere.
std::vector<float> pillar_stiffness(const Mesh& mesh) {
  std::vector<float> stiffness;
  for (float z : mesh.z) stiffness.push_back(std::abs(z - 1.0f) < 0.3f ? 0.1f : 1.0f);
  return stiffness;
}

Mesh make_tentacle() {
  // Along z from 0 to 3, curving gently towards +x, tapering to a fifth of its radius.
  return make_tube(120, 16, [](double s) { return std::array<double, 3>{0.4 * s * s, 0.0, 3.0 * s}; },
                   [](double s) { return 0.25 * (1.0 - 0.8 * s); });
}

// Uniform in [0, 1) from the raw 32-bit engine output (portable, unlike the distributions).
double unit(std::mt19937& random) { return static_cast<double>(random()) / 4294967296.0; }

PlyFile make_particles() {
  // 100k points in a thick torus around the z axis, moving on circles (v tangent), with
  // an id and a colour that shows the angle around the torus.
  constexpr std::size_t n = 100'000;
  std::mt19937 random(3);
  std::vector<float> x(n), y(n), z(n), vx(n), vy(n), vz(n);
  std::vector<std::int32_t> id(n);
  std::vector<std::uint8_t> red(n), green(n), blue(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * unit(random);
    const double b = 2.0 * kPi * unit(random);
    const double r = 0.35 * std::sqrt(unit(random));
    const double ring = 1.0 + r * std::cos(b);
    x[i] = static_cast<float>(ring * std::cos(a));
    y[i] = static_cast<float>(ring * std::sin(a));
    z[i] = static_cast<float>(r * std::sin(b));
    vx[i] = static_cast<float>(-0.5 * std::sin(a));
    vy[i] = static_cast<float>(0.5 * std::cos(a));
    vz[i] = 0.0f;
    id[i] = static_cast<std::int32_t>(i);
    red[i] = static_cast<std::uint8_t>(127.5 + 127.0 * std::cos(a));
    green[i] = static_cast<std::uint8_t>(127.5 + 127.0 * std::cos(a - 2.0 * kPi / 3.0));
    blue[i] = static_cast<std::uint8_t>(127.5 + 127.0 * std::cos(a + 2.0 * kPi / 3.0));
  }
  PlyFile ply(PlyEncoding::BinaryLittleEndian);
  ply.add_comment("probedeform asset: particle torus (Figure 3)");
  auto& vertex = ply.add_element("vertex", n);
  vertex.add_property("x", Column(x));
  vertex.add_property("y", Column(y));
  vertex.add_property("z", Column(z));
  vertex.add_property("vx", Column(vx));
  vertex.add_property("vy", Column(vy));
  vertex.add_property("vz", Column(vz));
  vertex.add_property("id", Column(id));
  vertex.add_property("red", Column(red));
  vertex.add_property("green", Column(green));
  vertex.add_property("blue", Column(blue));
  return ply;
}

void write_sphere_xyz(const std::filesystem::path& path) {
  // A Fibonacci sphere: evenly spread, deterministic, with outward normals.
  constexpr int n = 2000;
  std::ofstream out(path, std::ios::binary);
  out << "# probedeform asset: unit sphere, x y z nx ny nz\n";
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double zc = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(1.0 - zc * zc);
    const double a = golden * i;
    char line[160];
    const double px = r * std::cos(a), py = r * std::sin(a);
    std::snprintf(line, sizeof line, "%.6f %.6f %.6f %.6f %.6f %.6f\n", px, py, zc, px, py, zc);
    out << line;
  }
}

// A rotation matrix (columns) as a unit quaternion w x y z with w >= 0 (Shepperd: from the
// largest of the four squared components, so that no division is by a small number).
std::array<double, 4> quaternion_of(const std::array<std::array<double, 3>, 3>& columns) {
  const auto m = [&](int r, int c) { return columns[c][r]; };
  const double trace = m(0, 0) + m(1, 1) + m(2, 2);
  std::array<double, 4> q{};
  if (trace >= m(0, 0) && trace >= m(1, 1) && trace >= m(2, 2)) {
    const double w = 0.5 * std::sqrt(1.0 + trace);
    q = {w, (m(2, 1) - m(1, 2)) / (4 * w), (m(0, 2) - m(2, 0)) / (4 * w), (m(1, 0) - m(0, 1)) / (4 * w)};
  } else if (m(0, 0) >= m(1, 1) && m(0, 0) >= m(2, 2)) {
    const double x = 0.5 * std::sqrt(1.0 + m(0, 0) - m(1, 1) - m(2, 2));
    q = {(m(2, 1) - m(1, 2)) / (4 * x), x, (m(0, 1) + m(1, 0)) / (4 * x), (m(0, 2) + m(2, 0)) / (4 * x)};
  } else if (m(1, 1) >= m(2, 2)) {
    const double y = 0.5 * std::sqrt(1.0 - m(0, 0) + m(1, 1) - m(2, 2));
    q = {(m(0, 2) - m(2, 0)) / (4 * y), (m(0, 1) + m(1, 0)) / (4 * y), y, (m(1, 2) + m(2, 1)) / (4 * y)};
  } else {
    const double z = 0.5 * std::sqrt(1.0 - m(0, 0) - m(1, 1) + m(2, 2));
    q = {(m(1, 0) - m(0, 1)) / (4 * z), (m(0, 2) + m(2, 0)) / (4 * z), (m(1, 2) + m(2, 1)) / (4 * z), z};
  }
  if (q[0] < 0.0) {
    for (double& c : q) c = -c;
  }
  return q;
}

PlyFile make_splats() {
  // 64 x 48 splats on a torus standing in the xz plane (ring radius 1 around the y axis,
  // tube radius 0.35), facing a camera on -y: each a flat ellipse tangent to the surface,
  // long along the ring, short around the tube, thin along the normal, on a staggered grid
  // with a little jitter. Colour (f_dc): a rainbow around the ring, darker bands around the
  // tube. View-dependent colour (f_rest, degree 3): brighter seen along the normal (band
  // 1), and a small seeded pattern in bands 2 and 3. Zero normals, as 3DGS writes them.
  constexpr int ring = 64, tube = 48;
  constexpr std::size_t n = ring * tube;
  constexpr double kRing = 1.0, kTube = 0.35;
  constexpr double kSh0 = 0.28209479177387814;  // Y_0^0: colour = kSh0 f_dc + 0.5
  constexpr double kSh1 = 0.4886025119029199;   // band 1's constant
  constexpr int kRest = 15;                     // coefficients per channel, degree 3
  std::mt19937 random(11);
  std::vector<std::vector<float>> columns(62, std::vector<float>(n));
  std::vector<std::string> names = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int k = 0; k < 3 * kRest; ++k) names.push_back("f_rest_" + std::to_string(k));
  for (const char* name : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    names.push_back(name);
  }
  const auto set = [&](const std::string& name, std::size_t i, double value) {
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (names[c] == name) columns[c][i] = static_cast<float>(value);
    }
  };
  for (int j = 0; j < tube; ++j) {
    for (int i = 0; i < ring; ++i) {
      const std::size_t s = static_cast<std::size_t>(j) * ring + i;
      const double a = 2.0 * kPi * (i + 0.5 * (j % 2) + 0.3 * (unit(random) - 0.5)) / ring;
      const double b = 2.0 * kPi * (j + 0.3 * (unit(random) - 0.5)) / tube;
      const std::array<double, 3> radial = {std::cos(a), 0.0, std::sin(a)};
      const std::array<double, 3> along_ring = {-std::sin(a), 0.0, std::cos(a)};
      std::array<double, 3> normal{}, around_tube{};
      for (int k = 0; k < 3; ++k) {
        normal[k] = std::cos(b) * radial[k] + std::sin(b) * (k == 1 ? 1.0 : 0.0);
        around_tube[k] = -std::sin(b) * radial[k] + std::cos(b) * (k == 1 ? 1.0 : 0.0);
      }
      const double ring_radius = kRing + kTube * std::cos(b);
      set("x", s, kRing * radial[0] + kTube * normal[0]);
      set("y", s, kTube * normal[1]);
      set("z", s, kRing * radial[2] + kTube * normal[2]);
      // Axes: around the tube, along the ring, the normal (a right-handed frame).
      const auto q = quaternion_of({around_tube, along_ring, normal});
      for (int k = 0; k < 4; ++k) set("rot_" + std::to_string(k), s, q[k]);
      set("scale_0", s, std::log(0.75 * kPi * kTube / tube));
      set("scale_1", s, std::log(0.75 * kPi * ring_radius / ring));
      set("scale_2", s, std::log(0.004));
      set("opacity", s, std::log(0.9 / 0.1) - 1.5 * unit(random));  // sigmoid: 0.66 to 0.9
      const double band = (j / 4) % 2 == 0 ? 1.0 : 0.7;
      for (int c = 0; c < 3; ++c) {
        const double colour = band * (0.5 + 0.45 * std::cos(a - 2.0 * kPi * c / 3.0));
        set("f_dc_" + std::to_string(c), s, (colour - 0.5) / kSh0);
        // Band 1 (-C1 y, C1 z, -C1 x): -0.15 (d . n), d the unit direction from the eye to
        // the splat, so that a splat facing the eye is brighter. Bands 2 and 3: small noise.
        const auto rest = [&](int k) -> float& { return columns[9 + c * kRest + k][s]; };
        const double gain = 0.15 / kSh1;
        rest(0) = static_cast<float>(gain * normal[1]);
        rest(1) = static_cast<float>(-gain * normal[2]);
        rest(2) = static_cast<float>(gain * normal[0]);
        for (int k = 3; k < kRest; ++k) rest(k) = static_cast<float>(0.04 * (unit(random) - 0.5));
      }
    }
  }
  PlyFile ply(PlyEncoding::BinaryLittleEndian);
  ply.add_comment("probedeform asset: Gaussian splats on a torus, SH degree 3");
  auto& vertex = ply.add_element("vertex", n);
  for (std::size_t c = 0; c < names.size(); ++c) vertex.add_property(names[c], Column(columns[c]));
  return ply;
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path dir = argc > 1 ? argv[1] : ".";
  std::filesystem::create_directories(dir);
  to_ply(make_plate(), "plate, 41x41 grid (Figure 6)").save(dir / "plate.ply");
  const Mesh pillar = make_pillar();
  PlyFile pillar_ply = to_ply(pillar, "pillar with painted stiffness (Figure 8)");
  pillar_ply.find_element("vertex")->add_property("stiffness", Column(pillar_stiffness(pillar)));
  pillar_ply.save(dir / "pillar.ply");
  to_ply(make_tentacle(), "tentacle, tapered curved tube (Figure 2)").save(dir / "tentacle.ply");
  make_particles().save(dir / "particles.ply");
  write_sphere_xyz(dir / "sphere.xyz");
  make_splats().save(dir / "splats.ply");
  std::printf("assets written to %s\n", dir.string().c_str());
  return 0;
}
