#pragma once
// CLI11's parse errors in the contract's form, "<option>: <what is wrong>": "rig is
// required" becomes "RIG: missing (probedeform deform --help)", "Could not convert:
// --frame = abc" becomes "--frame: expected a number, got 'abc'".
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace probedeform {

// The message for `error`, thrown by `app.parse` on `arguments` (argv without argv[0]).
std::string usage_message(const CLI::App& app, const CLI::ParseError& error, const std::vector<std::string>& arguments);

// The subcommand the command line named ("deform"), or "probedeform" before one was read.
std::string running_command(const CLI::App& app);

}  // namespace probedeform
