#pragma once
// What the public handles of include/probedeform/probedeform.hpp hold: the internal rig and
// point file behind api::Rig and api::Points.
#include <memory>
#include <string>

#include "io/point_file.hpp"
#include "probedeform/probedeform.hpp"
#include "rig/rig.hpp"

namespace probedeform::api {

struct Rig::Impl {
  ::probedeform::Rig rig;
  std::string path;
};

struct Points::Impl {
  std::unique_ptr<io::PointFile> file;
  std::string path;
};

}  // namespace probedeform::api
