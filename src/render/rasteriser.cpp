#include "render/rasteriser.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace probedeform::render {

namespace {

// Head-light shading of a surface with unit normal n seen along unit direction v to the
// eye (two-sided, so the sign of n does not matter):
//   colour * (kAmbient + kDiffuse * |n · v|),  kAmbient = 0.25, kDiffuse = 0.75.
constexpr double kAmbient = 0.25;
constexpr double kDiffuse = 0.75;

double light(double n_dot_v) { return kAmbient + kDiffuse * std::abs(n_dot_v); }

// A segment wins the depth test against a surface up to this many pixels' world length
// behind it, so an axis drawn on (or just inside) a surface still shows.
constexpr double kSegmentBiasPixels = 2.0;

std::uint8_t channel(double value) { return static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L)); }

Rgb scaled(Rgb colour, double factor) {
  return {channel(colour.r * factor), channel(colour.g * factor), channel(colour.b * factor)};
}

// Twice the signed area of (a, b, p) in picture coordinates (y down): positive when p is to
// the right of a -> b as seen on the screen.
double edge(double ax, double ay, double bx, double by, double px, double py) {
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

// Top-left fill rule for a triangle with positive edge() area: a pixel centre exactly on
// an edge belongs to the triangle only if that edge is a top edge (horizontal, interior
// below) or a left edge (going up the screen). Two triangles sharing an edge see it in
// opposite directions, so exactly one of them owns the centres on it.
bool owns_edge(double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  return dy < 0.0 || (dy == 0.0 && dx > 0.0);
}

bool inside(double w, bool owned) { return w > 0.0 || (w == 0.0 && owned); }

// The pixel range [first, last] whose centres i + 0.5 can lie in [low, high], clipped to
// [0, size).
void pixel_span(double low, double high, int size, int& first, int& last) {
  first = static_cast<int>(std::clamp(std::floor(low - 0.5), 0.0, static_cast<double>(size)));
  last = static_cast<int>(std::clamp(std::ceil(high - 0.5), -1.0, static_cast<double>(size - 1)));
}

}  // namespace

Rasteriser::Rasteriser(const Camera& camera, int width, int height, Rgb background)
    : projection_(camera, width, height),
      image_(width, height, background),
      depth_(static_cast<std::size_t>(width) * height, std::numeric_limits<double>::infinity()) {}

void Rasteriser::shade(int x, int y, double depth, Rgb colour) {
  double& stored = depth_[static_cast<std::size_t>(y) * image_.width() + x];
  if (depth < stored) {  // strict: of two at the same depth, the first drawn stays
    stored = depth;
    image_.at(x, y) = colour;
  }
}

// Triangles with a corner at or behind the eye's plane are skipped (there is no clipping).
// Depth and colours are interpolated perspective-correctly: the barycentric weights of a
// pixel centre in the picture, divided by each corner's depth, are linear in 1/depth.
void Rasteriser::triangle(const Vec3& a, const Vec3& b, const Vec3& c, Rgb colour_a, Rgb colour_b, Rgb colour_c) {
  const Vec3 normal = (b - a).cross(c - a);
  if (!(normal.norm() > 0.0)) return;
  const auto pa = projection_.project(a), pb = projection_.project(b), pc = projection_.project(c);
  if (!pa || !pb || !pc) return;
  std::array<Projection::Pixel, 3> p = {*pa, *pb, *pc};
  std::array<Rgb, 3> colour = {colour_a, colour_b, colour_c};
  double area = edge(p[0].x, p[0].y, p[1].x, p[1].y, p[2].x, p[2].y);
  if (!(area != 0.0) || !std::isfinite(area)) return;
  if (area < 0.0) {  // make the area positive so that the fill rule sees one orientation
    std::swap(p[1], p[2]);
    std::swap(colour[1], colour[2]);
    area = -area;
  }
  const Vec3 centroid = (a + b + c) / 3.0;
  const double intensity = light(normal.normalized().dot(projection_.ray_to(centroid)));
  // Edge k is the one opposite corner k.
  const bool own0 = owns_edge(p[1].x, p[1].y, p[2].x, p[2].y);
  const bool own1 = owns_edge(p[2].x, p[2].y, p[0].x, p[0].y);
  const bool own2 = owns_edge(p[0].x, p[0].y, p[1].x, p[1].y);

  int x0, x1, y0, y1;
  pixel_span(std::min({p[0].x, p[1].x, p[2].x}), std::max({p[0].x, p[1].x, p[2].x}), image_.width(), x0, x1);
  pixel_span(std::min({p[0].y, p[1].y, p[2].y}), std::max({p[0].y, p[1].y, p[2].y}), image_.height(), y0, y1);
  for (int j = y0; j <= y1; ++j) {
    const double py = j + 0.5;
    for (int i = x0; i <= x1; ++i) {
      const double px = i + 0.5;
      const double w0 = edge(p[1].x, p[1].y, p[2].x, p[2].y, px, py);
      const double w1 = edge(p[2].x, p[2].y, p[0].x, p[0].y, px, py);
      const double w2 = edge(p[0].x, p[0].y, p[1].x, p[1].y, px, py);
      if (!inside(w0, own0) || !inside(w1, own1) || !inside(w2, own2)) continue;
      // Perspective-correct weights: (w_k / depth_k) / sum, and depth = area / sum.
      const double q0 = w0 / p[0].depth, q1 = w1 / p[1].depth, q2 = w2 / p[2].depth;
      const double sum = q0 + q1 + q2;
      const double depth = area / sum;
      const double r = (q0 * colour[0].r + q1 * colour[1].r + q2 * colour[2].r) / sum;
      const double g = (q0 * colour[0].g + q1 * colour[1].g + q2 * colour[2].g) / sum;
      const double bl = (q0 * colour[0].b + q1 * colour[1].b + q2 * colour[2].b) / sum;
      shade(i, j, depth, {channel(r * intensity), channel(g * intensity), channel(bl * intensity)});
    }
  }
}

// The disc covers the pixel centres within radius_pixels of the projected centre. Each is
// shaded as the sphere of that radius seen head-on: at offset s = distance / radius the
// normal's component towards the eye is sqrt(1 - s²), and the sphere's front surface is
// that many radii nearer than the centre, so crowded splats overlap like balls.
void Rasteriser::splat(const Vec3& position, double radius_pixels, Rgb colour) {
  const auto centre = projection_.project(position);
  if (!centre || !(radius_pixels > 0.0) || !std::isfinite(radius_pixels)) return;
  const double radius_world = radius_pixels * projection_.pixel_size_at(centre->depth);
  const double r2 = radius_pixels * radius_pixels;
  int x0, x1, y0, y1;
  pixel_span(centre->x - radius_pixels, centre->x + radius_pixels, image_.width(), x0, x1);
  pixel_span(centre->y - radius_pixels, centre->y + radius_pixels, image_.height(), y0, y1);
  for (int j = y0; j <= y1; ++j) {
    const double dy = j + 0.5 - centre->y;
    for (int i = x0; i <= x1; ++i) {
      const double dx = i + 0.5 - centre->x;
      const double d2 = dx * dx + dy * dy;
      if (d2 > r2) continue;
      const double towards_eye = std::sqrt(std::max(0.0, 1.0 - d2 / r2));
      shade(i, j, centre->depth - towards_eye * radius_world, scaled(colour, light(towards_eye)));
    }
  }
}

// Inside when m = qᵀ Σ₂⁻¹ q <= k² (q the pixel centre's offset from the projected centre).
// The rim: pixels whose distance to the boundary along q, (k - sqrt(m)) |q| / sqrt(m) (the
// ellipse's radius in q's direction is k |q| / sqrt(m)), is below kGaussianRim.
void Rasteriser::gaussian(const Vec3& position, const Mat3& covariance, Rgb colour, double opacity) {
  const auto centre = projection_.project(position);
  if (!centre || !covariance.allFinite() || !(opacity > 0.0)) return;
  const Eigen::Matrix<double, 2, 3> p = projection_.jacobian(position);
  Eigen::Matrix2d sigma = p * covariance * p.transpose();
  sigma(0, 1) = sigma(1, 0) = 0.5 * (sigma(0, 1) + sigma(1, 0));
  sigma.diagonal().array() += kGaussianBlur;
  const double det = sigma.determinant();
  if (!(det > 0.0) || !std::isfinite(det)) return;
  const Eigen::Matrix2d inverse = sigma.inverse();
  const double alpha = std::min(opacity, 1.0);
  const double k2 = kGaussianSigmas * kGaussianSigmas;
  // The bounding box of the ellipse: k sqrt(Σ₂ₓₓ) and k sqrt(Σ₂ᵧᵧ) either side.
  const double half_x = kGaussianSigmas * std::sqrt(sigma(0, 0));
  const double half_y = kGaussianSigmas * std::sqrt(sigma(1, 1));
  int x0, x1, y0, y1;
  pixel_span(centre->x - half_x, centre->x + half_x, image_.width(), x0, x1);
  pixel_span(centre->y - half_y, centre->y + half_y, image_.height(), y0, y1);
  const Rgb rim = scaled(colour, kGaussianRimShade);
  for (int j = y0; j <= y1; ++j) {
    const double dy = j + 0.5 - centre->y;
    for (int i = x0; i <= x1; ++i) {
      const double dx = i + 0.5 - centre->x;
      const double m = inverse(0, 0) * dx * dx + 2.0 * inverse(0, 1) * dx * dy + inverse(1, 1) * dy * dy;
      if (m > k2) continue;
      double& stored = depth_[static_cast<std::size_t>(j) * image_.width() + i];
      if (centre->depth > stored) continue;  // behind something drawn; of equal depth, blended
      stored = centre->depth;
      const double r = std::sqrt(m);
      const bool on_rim = r > 0.0 && (kGaussianSigmas - r) * std::hypot(dx, dy) / r < kGaussianRim;
      const Rgb over = on_rim ? rim : colour;
      Rgb& pixel = image_.at(i, j);
      pixel = {channel(alpha * over.r + (1.0 - alpha) * pixel.r), channel(alpha * over.g + (1.0 - alpha) * pixel.g),
               channel(alpha * over.b + (1.0 - alpha) * pixel.b)};
    }
  }
}

// Covers the pixel centres within width_pixels / 2 of the projected segment. The depth at
// a pixel is the segment's at the nearest point (perspective-correct along it); the pixel
// is drawn if that is less than the stored depth plus kSegmentBiasPixels' world length.
// Segments with an end at or behind the eye's plane are skipped.
void Rasteriser::segment(const Vec3& a, const Vec3& b, double width_pixels, Rgb colour) {
  const auto pa = projection_.project(a), pb = projection_.project(b);
  if (!pa || !pb || !(width_pixels > 0.0) || !std::isfinite(width_pixels)) return;
  const double half = 0.5 * width_pixels;
  const double ex = pb->x - pa->x, ey = pb->y - pa->y;
  const double length2 = ex * ex + ey * ey;
  int x0, x1, y0, y1;
  pixel_span(std::min(pa->x, pb->x) - half, std::max(pa->x, pb->x) + half, image_.width(), x0, x1);
  pixel_span(std::min(pa->y, pb->y) - half, std::max(pa->y, pb->y) + half, image_.height(), y0, y1);
  for (int j = y0; j <= y1; ++j) {
    const double py = j + 0.5;
    for (int i = x0; i <= x1; ++i) {
      const double px = i + 0.5;
      const double t = length2 > 0.0 ? std::clamp(((px - pa->x) * ex + (py - pa->y) * ey) / length2, 0.0, 1.0) : 0.0;
      const double cx = pa->x + t * ex - px, cy = pa->y + t * ey - py;
      if (cx * cx + cy * cy > half * half) continue;
      const double depth = 1.0 / ((1.0 - t) / pa->depth + t / pb->depth);
      double& stored = depth_[static_cast<std::size_t>(j) * image_.width() + i];
      if (depth < stored + kSegmentBiasPixels * projection_.pixel_size_at(depth)) {
        stored = std::min(stored, depth);
        image_.at(i, j) = colour;
      }
    }
  }
}

}  // namespace probedeform::render
