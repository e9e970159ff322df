#pragma once
// Messages are one line on stderr, whatever a file name or a library below put in them.
#include <exception>
#include <string>
#include <string_view>

namespace probedeform {

// `text` without its trailing white space, and each line break or other control character
// inside it written as an escape ("\n", "\x1b"), so that it prints as one line.
std::string one_line(std::string_view text);

// What a library below probedeform says in an exception, as one line and without the class
// name that OpenVDB or nlohmann::json puts first ("RuntimeError: Attribute name ..." ->
// "Attribute name ...").
std::string foreign_message(const std::exception& error);

}  // namespace probedeform
