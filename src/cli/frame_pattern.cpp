#include "cli/frame_pattern.hpp"

#include <cctype>
#include <charconv>

namespace probedeform {

FramePattern::FramePattern(std::string path) : path_(std::move(path)) {
  // Only the file name may hold the token: folders named "#1" are left alone.
  const std::size_t name_begin = path_.find_last_of('/') == std::string::npos ? 0 : path_.find_last_of('/') + 1;
  const std::size_t hash = path_.find('#', name_begin);
  if (hash != std::string::npos) {
    std::size_t end = hash;
    while (end < path_.size() && path_[end] == '#') ++end;
    token_begin_ = hash;
    token_length_ = end - hash;
    width_ = static_cast<int>(token_length_);
    return;
  }
  const std::size_t dollar = path_.find("$F", name_begin);
  if (dollar != std::string::npos) {
    std::size_t end = dollar + 2;
    while (end < path_.size() && std::isdigit(static_cast<unsigned char>(path_[end]))) ++end;
    token_begin_ = dollar;
    token_length_ = end - dollar;
    width_ = end > dollar + 2 ? std::max(1, std::stoi(path_.substr(dollar + 2, end - dollar - 2))) : 1;
  }
}

std::string FramePattern::path_for(int frame) const {
  if (!is_sequence()) return path_;
  std::string digits = std::to_string(frame < 0 ? -frame : frame);
  if (digits.size() < static_cast<std::size_t>(width_)) {
    digits.insert(0, static_cast<std::size_t>(width_) - digits.size(), '0');
  }
  if (frame < 0) digits.insert(0, 1, '-');
  return path_.substr(0, token_begin_) + digits + path_.substr(token_begin_ + token_length_);
}

std::optional<FrameRange> parse_frame_range(const std::string& text) {
  auto parse_int = [](const char* begin, const char* end, int& value) {
    const auto [ptr, error] = std::from_chars(begin, end, value);
    return error == std::errc() ? ptr : nullptr;
  };
  const char* begin = text.data();
  const char* end = begin + text.size();
  FrameRange range;
  const char* after_first = parse_int(begin, end, range.first);
  if (!after_first) return std::nullopt;
  if (after_first == end) {
    range.last = range.first;
    return range;
  }
  if (*after_first != '-') return std::nullopt;
  const char* after_last = parse_int(after_first + 1, end, range.last);
  if (after_last != end || range.last < range.first) return std::nullopt;
  return range;
}

}  // namespace probedeform
