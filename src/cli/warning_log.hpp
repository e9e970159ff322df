#pragma once
// A log that passes everything on to another stream and keeps the warning lines
// ("probedeform: warning: ..."), for `deform --json`: the warnings reach the report however
// deep in the run they were said, and stderr reads as it does without --json.
#include <ostream>
#include <streambuf>
#include <string>
#include <vector>

namespace probedeform {

class WarningLog : public std::ostream {
 public:
  // `target` may discard what it is given (a stream without a buffer, for --quiet): the
  // warnings are kept all the same.
  explicit WarningLog(std::ostream& target);
  WarningLog(const WarningLog&) = delete;
  WarningLog& operator=(const WarningLog&) = delete;

  // Each warning without its "probedeform: warning: ", in the order said.
  const std::vector<std::string>& warnings() const { return buffer_.warnings; }

 private:
  struct Buffer : std::streambuf {
    std::streambuf* target = nullptr;
    std::string line;
    bool in_escape = false;
    std::vector<std::string> warnings;
    int_type overflow(int_type c) override;
    int sync() override;
  };
  Buffer buffer_;
};

}  // namespace probedeform
