#include "cli/usage_message.hpp"

#include <algorithm>
#include <cctype>
#include <string_view>

#include "pipeline/one_line.hpp"

namespace probedeform {

namespace {

bool starts_with(std::string_view text, std::string_view prefix) { return text.substr(0, prefix.size()) == prefix; }

// The text between `before` and `after` in `text` ("Could not convert: " NAME " = "), or "".
std::string between(std::string_view text, std::string_view before, std::string_view after) {
  const auto start = text.find(before);
  if (start == std::string_view::npos) return {};
  text.remove_prefix(start + before.size());
  return std::string(after.empty() ? text : text.substr(0, text.find(after)));
}

template <typename Kind>
bool is_a(const CLI::ParseError& error) {
  return dynamic_cast<const Kind*>(&error) != nullptr;
}

const CLI::App* subcommand_of(const CLI::App& app) {
  const auto parsed = app.get_subcommands();
  return parsed.empty() ? nullptr : parsed.front();
}

// A positional argument is named as the usage line names it (RIG, INPUT); options as given.
std::string display_name(const std::string& name) {
  if (starts_with(name, "-")) return name;
  std::string upper = name;
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return upper;
}

const CLI::Option* option_of(const CLI::App& app, const std::string& name) {
  const CLI::App* command = subcommand_of(app);
  return command ? command->get_option_no_throw(name) : app.get_option_no_throw(name);
}

// What the option `name` of the running subcommand takes, in words.
std::string expected_value(const CLI::App& app, const std::string& name) {
  const CLI::Option* option = option_of(app, name);
  const std::string type = option ? option->get_type_name() : "";
  if (starts_with(type, "FLOAT")) return "a number";
  if (starts_with(type, "UINT")) return "a whole number >= 0";
  if (starts_with(type, "INT")) return "a whole number";
  return "a value";
}

std::string commands_of(const CLI::App& app) {
  std::string names;
  for (const CLI::App* command : app.get_subcommands([](const CLI::App*) { return true; })) {
    names += (names.empty() ? "" : ", ") + command->get_name();
  }
  return names;
}

std::string help_hint(const CLI::App& app) {
  const CLI::App* command = subcommand_of(app);
  return " (see probedeform" + (command ? " " + command->get_name() : std::string()) + " --help)";
}

}  // namespace

std::string usage_message(const CLI::App& app, const CLI::ParseError& error,
                          const std::vector<std::string>& arguments) {
  const std::string what = one_line(error.what());
  const CLI::App* command = subcommand_of(app);
  if (!command && !arguments.empty() && !is_a<CLI::ConversionError>(error)) {
    // "probedeform nosuch", "probedeform --bogus": CLI11 asks for a subcommand first.
    const std::string& first = arguments.front();
    if (!starts_with(first, "-")) return first + ": unknown command; expected one of " + commands_of(app);
    if (!app.get_option_no_throw(first.substr(0, first.find('=')))) {
      return first + ": unknown option; expected a command first, one of " + commands_of(app);
    }
  }
  if (is_a<CLI::RequiredError>(error)) {
    if (!command && starts_with(what, "A subcommand")) return "command: missing; expected one of " + commands_of(app);
    constexpr std::string_view kIsRequired = " is required";  // "rig is required"
    const auto is = what.rfind(kIsRequired);
    if (is != std::string::npos && is + kIsRequired.size() == what.size()) {
      return display_name(what.substr(0, is)) + ": missing" + help_hint(app);
    }
  }
  if (is_a<CLI::ExtrasError>(error)) {
    // "The following argument(s) were not expected: A B", in no promised order: name the
    // one the command line gives first.
    std::vector<std::string> extras;
    const std::string listed = between(what, "not expected: ", "");  // outlives the views into it
    for (std::string_view rest = listed; !rest.empty();) {
      extras.emplace_back(rest.substr(0, rest.find(' ')));
      rest.remove_prefix(std::min(rest.size(), extras.back().size() + 1));
    }
    if (extras.empty()) return (command ? command->get_name() + ": " : "") + what;
    const auto place = [&](const std::string& extra) {
      return std::find(arguments.begin(), arguments.end(), extra) - arguments.begin();
    };
    const std::string first = *std::min_element(extras.begin(), extras.end(),
                                                [&](const auto& x, const auto& y) { return place(x) < place(y); });
    const std::string tail = extras.size() > 1 ? " (and " + std::to_string(extras.size() - 1) + " more)" : "";
    const std::string where = command ? " of " + command->get_name() : "";
    return first + (starts_with(first, "-") ? ": unknown option" : ": unexpected argument") + where + tail +
           help_hint(app);
  }
  if (is_a<CLI::ConversionError>(error)) {
    if (starts_with(what, "Could not convert: ")) {
      const std::string name = between(what, "Could not convert: ", " = ");
      const std::string value = between(what, " = ", "");
      const CLI::Option* option = option_of(app, name);
      if (option && option->get_expected_max() == 0) return name + ": takes no value, got '" + value + "'";
      return display_name(name) + ": expected " + expected_value(app, name) + ", got '" + value + "'";
    }
    if (starts_with(what, "The value ")) {
      const std::string value = between(what, "The value ", " is not an allowed value for ");
      const std::string name = between(what, " is not an allowed value for ", "");
      return display_name(name) + ": '" + value + "' is not allowed";
    }
  }
  if (is_a<CLI::ValidationError>(error)) {
    // "--voxel-size: Failed parsing x as a FLOAT"
    const std::string value = between(what, "Failed parsing ", " as ");
    const std::string name = what.substr(0, what.find(": "));
    if (!value.empty() && starts_with(name, "-")) {
      return name + ": expected " + expected_value(app, name) + ", got '" + value + "'";
    }
  }
  if (is_a<CLI::ArgumentMismatch>(error)) {
    // "--output: 1 required TEXT missing"
    const std::string name = what.substr(0, what.find(": "));
    constexpr std::string_view kMissing = " missing";
    if (what.find(" required ") != std::string::npos && what.size() >= kMissing.size() &&
        what.substr(what.size() - kMissing.size()) == kMissing) {
      return display_name(name) + ": expected " + expected_value(app, name) + help_hint(app);
    }
  }
  if (is_a<CLI::ExcludesError>(error)) {
    const auto at = what.find(" excludes ");
    if (at != std::string::npos) return what.substr(0, at) + ": cannot be given with " + what.substr(at + 10);
  }
  if (is_a<CLI::RequiresError>(error)) {
    const auto at = what.find(" requires ");
    if (at != std::string::npos) return what.substr(0, at) + ": needs " + what.substr(at + 10) + " too";
  }
  // Others say "<option>: <what>" already; say which command where they do not.
  if (starts_with(what, "-") || !command) return what;
  return command->get_name() + ": " + what;
}

std::string running_command(const CLI::App& app) {
  const CLI::App* command = subcommand_of(app);
  return command ? command->get_name() : "probedeform";
}

}  // namespace probedeform
