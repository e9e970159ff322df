#pragma once
// Float32 buffers kept between the editor's answers (cli/edit/session.hpp): take() hands out
// one that no answer holds, a new one only where every kept one is held, and the last copy of
// a taken buffer dropped gives it back. So an answer after the first writes into memory that is
// already there, instead of allocating and zeroing 4 bytes a value per request. As many are
// kept as were ever held at once (one per request in flight). Any thread may take and drop; a
// buffer dropped after its FloatBuffers is gone is freed.
#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

namespace probedeform::edit {

class FloatBuffers {
 public:
  // A buffer of `size` floats, their values unspecified (what its last answer left there).
  std::shared_ptr<std::vector<float>> take(std::size_t size);

 private:
  struct Idle {
    std::mutex mutex;
    std::vector<std::unique_ptr<std::vector<float>>> buffers;
  };
  std::shared_ptr<Idle> idle_ = std::make_shared<Idle>();
};

}  // namespace probedeform::edit
