#pragma once
// `render`'s command line, parsed and checked before any file is read: the picture's size
// and background, the camera, what --color asks for, the blend modes of --compare-blends,
// and every option that means nothing without another.
#include <optional>
#include <string>
#include <vector>

#include "cli/render/command.hpp"
#include "math/blend.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"

namespace probedeform::detail {

// What --color asks for.
struct ColourMode {
  enum class Kind { None, Weight, Displacement, Energy, Stiffness, Attribute };
  Kind kind = Kind::None;
  std::string name;  // the probe (weight) or attribute (attribute, stiffness)
  std::string text;  // as written, for the label and the range line
};

// One panel: with the rig's blend (`blend` nothing: untitled), with a blend of
// --compare-blends, or the file at rest with the probes at their rest frames ("rest").
struct PanelChoice {
  std::optional<BlendMode> blend;
  bool rest = false;
};

// Everything the command line asks for that needs no file: checked before anything is read.
struct Request {
  PictureSize size;
  render::Rgb background;
  render::Rgb text_colour;
  std::optional<render::Camera> camera;
  ColourMode colour;
  std::vector<PanelChoice> compare;  // empty: one panel with the rig's blend
  std::optional<double> point_size;
  double frame = 1.0;
};

// Throws InputError naming the option for a bad value or a combination that means nothing.
Request parse_request(const RenderOptions& options);

}  // namespace probedeform::detail
