// one_line and foreign_message: whatever a file name or a library put in a message, it
// prints as one line, and without the library's class name.
#include "pipeline/one_line.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

namespace probedeform {
namespace {

TEST(OneLine, EscapesLineBreaksAndControlCharacters) {
  EXPECT_EQ(one_line("a\nb.ply: cannot open"), "a\\nb.ply: cannot open");
  EXPECT_EQ(one_line("carriage\rreturn\ttab\x1b[31m"), "carriage\\rreturn\\ttab\\x1b[31m");
  EXPECT_EQ(one_line("trailing\n\n  "), "trailing");  // a message's own last newline is not part of it
  EXPECT_EQ(one_line("caf\xc3\xa9"), "caf\xc3\xa9");  // UTF-8 stays as it is
  EXPECT_EQ(one_line(""), "");
}

TEST(OneLine, ForeignMessageDropsTheClassName) {
  EXPECT_EQ(foreign_message(std::runtime_error("RuntimeError: Attribute name contains invalid characters - a.b")),
            "Attribute name contains invalid characters - a.b");
  EXPECT_EQ(foreign_message(std::runtime_error("[json.exception.type_error.316] invalid UTF-8 byte at index 4: 0x2E")),
            "invalid UTF-8 byte at index 4: 0x2E");
  // Not a class name: a sentence with "Error: " inside, or a subject that is a path.
  EXPECT_EQ(foreign_message(std::runtime_error("Read Error: short")), "Read Error: short");
  EXPECT_EQ(foreign_message(std::runtime_error("a.ply: bad\nline")), "a.ply: bad\\nline");
}

}  // namespace
}  // namespace probedeform
