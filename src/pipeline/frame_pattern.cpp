#include "pipeline/frame_pattern.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "util/error.hpp"

namespace probedeform {

namespace {

constexpr const char* kTokenList =
    "frame tokens are $F, $F4 (padded to 4 digits), ${F}, ${F4}, $FF (fractional) and ####";
// $F17 and wider: a slip (no frame number has that many digits).
constexpr int kMaxWidth = 16;

bool is_name_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

[[noreturn]] void malformed_range(const std::string& text) {
  throw InputError("--frames: expected A, A-B or A-B:STEP (whole numbers), got '" + text + "'");
}

[[noreturn]] void bad_token(const std::string& path, const std::string& token, const std::string& what) {
  throw InputError(path + ": '" + token + "' " + what);
}

}  // namespace

FramePattern::FramePattern(std::string path) : path_(std::move(path)) {
  const std::size_t slash = path_.find_last_of('/');
  const std::size_t name_begin = slash == std::string::npos ? 0 : slash + 1;
  std::string text;
  const auto flush_text = [&] {
    if (!text.empty()) pieces_.push_back({Kind::Text, std::move(text), 1});
    text.clear();
  };
  std::size_t i = 0;
  while (i < path_.size()) {
    const char c = path_[i];
    if (c == '*' && i >= name_begin) {
      if (has_part())
        bad_token(path_, "*", "appears twice in the file name: one '*' stands for the part of a split frame");
      flush_text();
      pieces_.push_back({Kind::Part, {}, 1});
      ++i;
      continue;
    }
    if (c == '#' && i >= name_begin) {
      std::size_t end = i;
      while (end < path_.size() && path_[end] == '#') ++end;
      flush_text();
      pieces_.push_back({Kind::Frame, {}, static_cast<int>(end - i)});
      i = end;
      continue;
    }
    const bool braced = c == '$' && i + 1 < path_.size() && path_[i + 1] == '{';
    if (c != '$' || (!braced && !(i + 1 < path_.size() && is_name_start(path_[i + 1])))) {
      text += c;  // a '$' before anything but a name or '{' is part of the name
      ++i;
      continue;
    }
    const std::size_t name_begin_at = i + (braced ? 2 : 1);
    std::size_t end = name_begin_at;
    while (end < path_.size() && is_name_char(path_[end])) ++end;
    const std::string name = path_.substr(name_begin_at, end - name_begin_at);
    std::string token = path_.substr(i, end - i);
    if (braced) {
      if (end >= path_.size() || path_[end] != '}')
        bad_token(path_, token, "has no closing '}' (" + std::string(kTokenList) + ")");
      token += '}';
      ++end;
    }
    flush_text();
    if (name == "F") {
      pieces_.push_back({Kind::Frame, {}, 1});
    } else if (name == "FF") {
      pieces_.push_back({Kind::FloatFrame, {}, 1});
    } else if (name.size() > 1 && name[0] == 'F' && std::all_of(name.begin() + 1, name.end(), [](char d) {
                 return std::isdigit(static_cast<unsigned char>(d));
               })) {
      int width = 0;
      const auto [ptr, error] = std::from_chars(name.data() + 1, name.data() + name.size(), width);
      if (name[1] == '0' || error != std::errc() || width > kMaxWidth) {
        bad_token(path_, token, "is not a padding width: expected $F1 to $F" + std::to_string(kMaxWidth));
      }
      pieces_.push_back({Kind::Frame, {}, width});
    } else {
      bad_token(path_, token,
                std::string("is not a frame token (") + kTokenList +
                    (braced ? "" : "; write ${F4} before a letter, digit or _") + ")");
    }
    i = end;
  }
  flush_text();
}

bool FramePattern::is_sequence() const {
  return std::any_of(pieces_.begin(), pieces_.end(),
                     [](const Piece& p) { return p.kind == Kind::Frame || p.kind == Kind::FloatFrame; });
}

bool FramePattern::has_part() const {
  return std::any_of(pieces_.begin(), pieces_.end(), [](const Piece& p) { return p.kind == Kind::Part; });
}

bool FramePattern::needs_whole_frames() const {
  return std::any_of(pieces_.begin(), pieces_.end(), [](const Piece& p) { return p.kind == Kind::Frame; });
}

std::string FramePattern::path_for(double frame, const std::string& part) const {
  std::string path;
  for (const Piece& piece : pieces_) {
    if (piece.kind == Kind::Text) {
      path += piece.text;
    } else if (piece.kind == Kind::Part) {
      path += part;
    } else if (piece.kind == Kind::FloatFrame) {
      char text[32];
      std::snprintf(text, sizeof text, "%.15g", frame == 0.0 ? 0.0 : frame);  // no "-0"
      path += text;
    } else {
      const long long whole = std::llround(frame);
      std::string digits = std::to_string(whole < 0 ? -whole : whole);
      if (digits.size() < static_cast<std::size_t>(piece.width)) {
        digits.insert(0, static_cast<std::size_t>(piece.width) - digits.size(), '0');
      }
      if (whole < 0) digits.insert(0, 1, '-');
      path += digits;
    }
  }
  return path;
}

std::vector<int> FrameRange::frames() const {
  std::vector<int> list;
  for (long long f = first; f <= last; f += step) list.push_back(static_cast<int>(f));
  return list;
}

FrameRange parse_frame_range(const std::string& text) {
  const auto parse_int = [](const char* begin, const char* end, int& value) -> const char* {
    const auto [ptr, error] = std::from_chars(begin, end, value);
    return error == std::errc() ? ptr : nullptr;
  };
  const char* begin = text.data();
  const char* end = begin + text.size();
  FrameRange range;
  const char* at = parse_int(begin, end, range.first);
  if (!at) malformed_range(text);
  range.last = range.first;
  if (at != end) {
    if (*at != '-') malformed_range(text);
    at = parse_int(at + 1, end, range.last);
    if (!at) malformed_range(text);
    if (at != end) {
      if (*at != ':') malformed_range(text);
      const char* step_end = parse_int(at + 1, end, range.step);
      if (!step_end || step_end != end) malformed_range(text);
      if (range.step < 1) throw InputError("--frames: " + text + ": STEP must be 1 or more");
    }
  }
  if (range.last < range.first) throw InputError("--frames: " + text + ": the first frame is after the last");
  const long long count = (static_cast<long long>(range.last) - range.first) / range.step + 1;
  if (count > kMaxFrames) {
    throw InputError("--frames: " + text + " holds " + std::to_string(count) + " frames; at most " +
                     std::to_string(kMaxFrames) + " in one run");
  }
  return range;
}

}  // namespace probedeform
