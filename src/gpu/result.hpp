#pragma once
// Result<T>: a value, or the reason there is none. For outcomes a caller branches on, such
// as "no Vulkan device here" (after vk-bootstrap): not an
// exception, because running without a GPU is normal.
#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace probedeform::gpu {

template <class T>
class Result {
 public:
  Result(T value) : state_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  static Result failure(std::string reason) { return Result(Failure{std::move(reason)}); }

  explicit operator bool() const { return std::holds_alternative<T>(state_); }
  T& value() {
    assert(*this);
    return std::get<T>(state_);
  }
  const std::string& reason() const {
    assert(!*this);
    return std::get<Failure>(state_).reason;
  }

 private:
  struct Failure {
    std::string reason;
  };
  explicit Result(Failure failure) : state_(std::move(failure)) {}
  std::variant<T, Failure> state_;
};

}  // namespace probedeform::gpu
