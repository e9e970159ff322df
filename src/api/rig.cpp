#include <utility>

#include "api/handles.hpp"

namespace probedeform::api {

std::string version() { return PROBEDEFORM_VERSION; }

Rig::Rig(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

std::size_t Rig::probe_count() const { return impl_->rig.probes.size(); }
double Rig::fps() const { return impl_->rig.fps; }
const std::string& Rig::path() const { return impl_->path; }
std::optional<std::string> Rig::mask_attribute() const { return impl_->rig.weights.mask; }

Rig load_rig(const std::string& path) {
  return Rig(std::make_shared<const Rig::Impl>(Rig::Impl{::probedeform::load_rig(path), path}));
}

}  // namespace probedeform::api
