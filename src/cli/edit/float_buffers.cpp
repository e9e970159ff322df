#include "cli/edit/float_buffers.hpp"

#include <new>
#include <utility>

namespace probedeform::edit {

std::shared_ptr<std::vector<float>> FloatBuffers::take(std::size_t size) {
  std::unique_ptr<std::vector<float>> buffer;
  {
    const std::lock_guard lock(idle_->mutex);
    if (!idle_->buffers.empty()) {
      buffer = std::move(idle_->buffers.back());
      idle_->buffers.pop_back();
    }
  }
  if (!buffer) buffer = std::make_unique<std::vector<float>>();
  buffer->resize(size);
  const auto give_back = [idle = std::weak_ptr<Idle>(idle_)](std::vector<float>* dropped) {
    std::unique_ptr<std::vector<float>> owned(dropped);
    const std::shared_ptr<Idle> kept = idle.lock();
    if (!kept) return;  // the FloatBuffers is gone: freed here
    const std::lock_guard lock(kept->mutex);
    try {
      kept->buffers.push_back(std::move(owned));
    } catch (const std::bad_alloc&) {  // no room to keep it: freed, and the next take makes one
    }
  };
  return {buffer.release(), give_back};
}

}  // namespace probedeform::edit
