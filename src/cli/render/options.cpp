// `render`'s command line: the options parsed and checked (see render_options.hpp), and
// the public parsers of --size and --camera (render_command.hpp).
#include "cli/render/options.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <string_view>

#include "util/error.hpp"

namespace probedeform {

namespace {

using detail::ColourMode;
using render::Rgb;

constexpr int kLargestPicture = 16384;  // render::Image's limit, which --compare-blends must respect
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kDark{26, 28, 34};
constexpr double kLargestPointSize = 256.0;

std::optional<double> parse_double(std::string_view token) {
  while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
  while (!token.empty() && token.back() == ' ') token.remove_suffix(1);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double value = 0.0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (token.empty() || error != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return value;
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  for (std::size_t begin = 0;;) {
    const std::size_t end = text.find(separator, begin);
    parts.push_back(text.substr(begin, end == std::string_view::npos ? std::string_view::npos : end - begin));
    if (end == std::string_view::npos) return parts;
    begin = end + 1;
  }
}

Rgb parse_background(const std::optional<std::string>& text) {
  if (!text || *text == "white") return kWhite;
  if (*text == "dark") return kDark;
  throw InputError("--background: expected white or dark, got '" + *text + "'");
}

ColourMode parse_colour_mode(const std::optional<std::string>& text, const std::optional<std::string>& stiffness) {
  using Kind = ColourMode::Kind;
  if (!text) return {};
  const std::string& mode = *text;
  auto named = [&](std::string_view prefix) -> std::optional<std::string> {
    if (mode.rfind(prefix, 0) != 0) return std::nullopt;
    std::string name = mode.substr(prefix.size());
    if (name.empty()) throw InputError("--color: " + mode + ": expected a name after '" + std::string(prefix) + "'");
    return name;
  };
  if (auto probe = named("weight:")) return {Kind::Weight, *probe, mode};
  if (auto attribute = named("attribute:")) return {Kind::Attribute, *attribute, mode};
  if (mode == "displacement") return {Kind::Displacement, "", mode};
  if (mode == "energy") return {Kind::Energy, "", mode};
  if (mode == "stiffness") return {Kind::Stiffness, stiffness.value_or("stiffness"), mode};
  throw InputError("--color: unknown mode '" + mode +
                   "' (weight:NAME, displacement, energy, stiffness, attribute:NAME)");
}

std::vector<detail::PanelChoice> parse_blend_list(const std::string& text) {
  std::vector<detail::PanelChoice> panels;
  for (std::string_view name : split(text, ',')) {
    if (name == "rest") {
      panels.push_back({std::nullopt, true});
      continue;
    }
    const auto mode = parse_blend_mode(name);
    if (!mode) {
      throw InputError("--compare-blends: unknown mode '" + std::string(name) +
                       "' (rest, lie, lie-origin, se3, log3, log4, quat, dq, linear)");
    }
    panels.push_back({*mode, false});
  }
  return panels;
}

}  // namespace

PictureSize parse_picture_size(const std::string& text) {
  const auto fail = [&] {
    return InputError("--size: expected WxH with " + std::to_string(kSmallestSide) +
                      " <= W, H <= " + std::to_string(kLargestSide) + ", got '" + text + "'");
  };
  const auto parts = split(text, 'x');
  if (parts.size() != 2) throw fail();
  std::array<int, 2> sides{};
  for (int k = 0; k < 2; ++k) {
    const std::string_view part = parts[k];
    const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), sides[k]);
    if (part.empty() || error != std::errc() || end != part.data() + part.size()) throw fail();
    if (sides[k] < kSmallestSide || sides[k] > kLargestSide) throw fail();
  }
  return {sides[0], sides[1]};
}

render::Camera parse_camera(const std::string& text) {
  const auto parts = split(text, ',');
  std::vector<double> numbers;
  for (std::string_view part : parts) {
    const auto number = parse_double(part);
    if (!number) {
      throw InputError("--camera: '" + std::string(part) +
                       "' is not a number (expected FX,FY,FZ,AX,AY,AZ,UX,UY,UZ,FOV)");
    }
    numbers.push_back(*number);
  }
  if (numbers.size() != 10) {
    throw InputError("--camera: expected 10 numbers FX,FY,FZ,AX,AY,AZ,UX,UY,UZ,FOV, got " +
                     std::to_string(numbers.size()));
  }
  render::Camera camera;
  camera.from = Vec3(numbers[0], numbers[1], numbers[2]);
  camera.at = Vec3(numbers[3], numbers[4], numbers[5]);
  camera.up = Vec3(numbers[6], numbers[7], numbers[8]);
  camera.fov_degrees = numbers[9];
  render::check_camera(camera);
  return camera;
}

namespace detail {

Request parse_request(const RenderOptions& options) {
  Request request;
  std::string extension = std::filesystem::path(options.output).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (extension != ".png")
    throw InputError("-o: " + options.output + ": the picture is a PNG file: expected a .png path");
  if (options.size) request.size = parse_picture_size(*options.size);
  request.background = parse_background(options.background);
  request.text_colour = request.background == kWhite ? Rgb{20, 20, 24} : Rgb{232, 232, 236};
  if (options.camera) request.camera = parse_camera(*options.camera);
  request.colour = parse_colour_mode(options.color, options.stiffness);
  if (options.point_size) {
    const double size = *options.point_size;
    if (!(size > 0.0 && size <= kLargestPointSize)) {
      throw InputError("--point-size: expected a radius in pixels in (0, 256]");
    }
    request.point_size = size;
  }
  if (options.frame && !std::isfinite(*options.frame)) throw InputError("--frame: expected a finite number");
  request.frame = options.frame.value_or(1.0);
  if (!options.rig) {
    if (options.frame) throw InputError("--frame: only means something with --rig");
    if (options.compare_blends) throw InputError("--compare-blends: needs --rig");
    if (options.blend) throw InputError("--blend: needs --rig");
    if (options.weights) throw InputError("--weights: needs --rig");
    if (options.arap) throw InputError("--arap: needs --rig");
    using Kind = ColourMode::Kind;
    if (request.colour.kind == Kind::Weight || request.colour.kind == Kind::Displacement ||
        request.colour.kind == Kind::Energy) {
      throw InputError("--color: " + request.colour.text + ": needs --rig");
    }
  }
  if (!options.arap) {
    if (options.iterations) throw InputError("--iterations: only means something with --arap");
    if (options.stiffness && request.colour.kind != ColourMode::Kind::Stiffness) {
      throw InputError("--stiffness: only means something with --arap (or --color stiffness)");
    }
    if (request.colour.kind == ColourMode::Kind::Energy) {
      throw InputError("--color: energy: the ARAP energy per face needs --arap (and a mesh)");
    }
  }
  if (options.iterations && *options.iterations < 1) throw InputError("--iterations: expected a whole number >= 1");
  if (options.compare_blends) {
    if (options.blend) throw InputError("--blend: cannot be combined with --compare-blends");
    request.compare = parse_blend_list(*options.compare_blends);
    const bool rest = std::any_of(request.compare.begin(), request.compare.end(),
                                  [](const PanelChoice& panel) { return panel.rest; });
    if (rest && request.colour.kind == ColourMode::Kind::Energy) {
      throw InputError("--compare-blends: rest: --color energy is the energy of a deformed mesh");
    }
    if (static_cast<long>(request.compare.size()) * request.size.width > kLargestPicture) {
      throw InputError("--compare-blends: " + std::to_string(request.compare.size()) + " panels " +
                       std::to_string(request.size.width) + " pixels wide make a picture wider than " +
                       std::to_string(kLargestPicture) + " pixels");
    }
  }
  return request;
}

}  // namespace detail

}  // namespace probedeform
