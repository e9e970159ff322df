#pragma once
// `probedeform render INPUT [--rig RIG] [--frame F] -o OUT.png ...`: a picture of a point
// file or a mesh, deformed by a rig or at rest, with the probes drawn as the paper's
// Figure 1 (red, green, blue segments along each probe's frame axes: thin and dim at the
// rest frame, thick and bright at the posed frame), optionally coloured by a per-point or
// per-face quantity with a colour bar, and optionally one panel per blend mode side by
// side (the paper's Figure 2). Drawn by the software rasteriser of src/render.
#include <optional>
#include <ostream>
#include <string>

#include "render/camera.hpp"

namespace probedeform {

struct RenderOptions {
  std::string input;                          // any file open_point_file reads
  std::string output;                         // .png
  std::optional<std::string> rig;             // deform before drawing, and draw the probes
  std::optional<double> frame;                // of the rig (default 1)
  std::optional<std::string> camera;          // "FX,FY,FZ,AX,AY,AZ,UX,UY,UZ,FOV"; default auto-framed
  std::optional<std::string> size;            // "WxH" of one panel (default 640x480)
  std::optional<std::string> background;      // white (default) or dark
  std::optional<std::string> color;           // weight:NAME, displacement, energy, stiffness, attribute:NAME
  std::optional<std::string> compare_blends;  // "lie,quat,linear": one panel per blend mode
  std::optional<std::string> blend;           // overrides the rig's blend
  std::optional<std::string> weights;         // overrides the rig's falloff (every component)
  bool arap = false;                          // meshes: the as-rigid-as-possible solve
  std::optional<int> iterations;              // --arap: solves per frame (default 1)
  std::optional<std::string> stiffness;       // --arap: face or vertex attribute giving α
  std::optional<double> point_size;           // splat radius in pixels (default from the count)
};

// The panel size of --size: "WxH" with kSmallestSide <= W, H <= kLargestSide.
inline constexpr int kSmallestSide = 16;
inline constexpr int kLargestSide = 8192;
struct PictureSize {
  int width = 640;
  int height = 480;
};
// Throws InputError "--size: ..." for anything else.
PictureSize parse_picture_size(const std::string& text);

// --camera: ten comma-separated numbers, from (3), at (3), up (3), vertical fov in degrees.
// Throws InputError "--camera: ..." for a wrong count, a token that is not a number, and
// everything render::check_camera refuses.
render::Camera parse_camera(const std::string& text);

// Runs the command; returns the exit status. Writes "probedeform: render: color MODE in
// [LOW, HIGH]" on `log` with --color. Throws probedeform::Error for bad input, having
// written nothing.
int run_render(const RenderOptions& options, std::ostream& log);

}  // namespace probedeform
