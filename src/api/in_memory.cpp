// The facade's rigs and points made in memory rather than read from a file: what a program
// that edits a rig (probedeform edit) deforms.
#include <memory>
#include <utility>

#include "api/handles.hpp"
#include "io/xyz.hpp"
#include "util/error.hpp"

namespace probedeform::api {

Rig parse_rig(const std::string& json_text, const std::string& source) {
  return Rig(std::make_shared<const Rig::Impl>(Rig::Impl{::probedeform::parse_rig(json_text, source), source}));
}

Points make_points(const std::vector<double>& xyz, const std::string& name) {
  if (xyz.size() % 3 != 0) throw InputError(name + ": " + std::to_string(xyz.size()) + " coordinates, not 3 a point");
  auto file = std::make_unique<io::XyzFile>(xyz);
  return Points(std::make_unique<Points::Impl>(Points::Impl{std::move(file), name}));
}

}  // namespace probedeform::api
