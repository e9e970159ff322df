// `farm slurm`'s scripts where the paths hold blanks and characters special to the shell or to
// sbatch: each #SBATCH line read as sbatch reads it, and each command line run by bash, give
// back the paths exactly.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

// A folder name with what breaks naive quoting: blanks, both quotes, '#' (a comment to sbatch),
// '%' (a file name pattern in --output), '$', '`', '\', ';' and '&'.
constexpr const char* kAwkward = "a farm #1 'q' \"dq\" 100% $HOME `x` back\\slash ;&";

std::string shell_word(const std::string& text) {
  std::string word = "'";
  for (const char c : text) word += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return word + "'";
}

// The arguments of one "#SBATCH ..." line as sbatch takes them: split at blanks outside quotes,
// ' and " quote, a backslash escapes the next character, an unquoted '#' ends the line.
std::vector<std::string> sbatch_arguments(const std::string& line) {
  std::vector<std::string> arguments;
  std::size_t i = std::string("#SBATCH").size();
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i == line.size()) break;
    std::string argument;
    char quote = 0;
    bool escaped = false, comment = false;
    for (; i < line.size() && (quote || !std::isspace(static_cast<unsigned char>(line[i]))); ++i) {
      const char c = line[i];
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
        continue;
      } else if (quote) {
        if (c == quote) {
          quote = 0;
          continue;
        }
      } else if (c == '"' || c == '\'') {
        quote = c;
        continue;
      } else if (c == '#') {
        comment = true;
        break;
      }
      argument += c;
    }
    EXPECT_EQ(quote, 0) << "unmatched quote in " << line;
    if (!argument.empty()) arguments.push_back(argument);
    if (comment) break;
  }
  return arguments;
}

// Every #SBATCH argument of `script`.
std::vector<std::string> sbatch_options(const std::string& script) {
  std::vector<std::string> options;
  std::size_t at = 0;
  while (at < script.size()) {
    const std::size_t end = script.find('\n', at);
    const std::string line = script.substr(at, end - at);
    if (line.starts_with("#SBATCH")) {
      for (std::string& a : sbatch_arguments(line)) options.push_back(std::move(a));
    }
    at = end == std::string::npos ? script.size() : end + 1;
  }
  return options;
}

// The runs of the stub executable, each the list of its arguments.
std::vector<std::vector<std::string>> stub_calls(const fs::path& record) {
  std::vector<std::vector<std::string>> calls(1);
  const std::string text = read_file(record);
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end - at);
    if (line == "--end--") {
      calls.emplace_back();
    } else {
      calls.back().push_back(line);
    }
    at = end + 1;
  }
  calls.pop_back();
  return calls;
}

TEST(FarmScript, AwkwardPathsSurviveSbatchAndTheShell) {
  const fs::path dir = fs::canonical(scratch("farm_script")) / kAwkward;
  fs::create_directories(dir / "in put");
  fs::create_directories(dir / "out put");
  fs::copy_file(asset("rigs/pillar_twist.json"), dir / "my rig.json");
  for (int f = 1; f <= 4; ++f)
    fs::copy_file(asset("pillar.ply"), dir / "in put" / ("c 000" + std::to_string(f) + ".ply"));
  // A probedeform that only says how it was called.
  const fs::path stub = dir / "pro bedeform $x";
  write_text(stub, "#!/bin/sh\nprintf '%s\\n' \"$@\" >> \"$STUB_RECORD\"\necho --end-- >> \"$STUB_RECORD\"\n");
  fs::permissions(stub, fs::perms::owner_all);
  const std::string rig = "my rig.json", input = "in put/c ####.ply", output = "out put/c ####.ply";
  const auto r = run("farm slurm " + shell_word(rig) + " " + shell_word(input) + " -o " + shell_word(output) +
                         " --frames 1-4 --tasks 3 --partition 'big nodes' --time 1:00:00 --executable " +
                         shell_word(stub.string()),
                     scratch("farm_script_log"), "cd " + shell_word(dir.string()) + " &&");
  ASSERT_EQ(r.status, 0) << r.err;
  const fs::path farm = dir / "out put" / "farm";
  const std::string array = read_file(farm / "array.sbatch"), check = read_file(farm / "check.sbatch");

  // sbatch's reading: the folder itself for --chdir; for --output, '%' of the path doubled
  // ("%%", sbatch's own escape) and the job's patterns kept.
  std::string logs_pattern;
  for (const char c : (farm / "logs").string()) logs_pattern += c == '%' ? std::string("%%") : std::string(1, c);
  const std::vector<std::string> array_options = sbatch_options(array);
  const std::vector<std::string> expected = {"--job-name=probedeform",  "--array=0-2",
                                             "--chdir=" + dir.string(), "--output=" + logs_pattern + "/task-%A_%a.out",
                                             "--partition=big nodes",   "--time=1:00:00"};
  EXPECT_EQ(array_options, expected) << array;
  const std::vector<std::string> check_options = sbatch_options(check);
  ASSERT_EQ(check_options.size(), 5u) << check;
  EXPECT_EQ(check_options[1], "--chdir=" + dir.string());
  EXPECT_EQ(check_options[2], "--output=" + logs_pattern + "/check-%j.out");
  EXPECT_EQ(check_options[3], "--partition=big nodes");

  // bash's reading of the command lines, as a task and the check job run them.
  const fs::path record = scratch("farm_script_calls") / "calls.txt";
  const std::string environment = "cd " + shell_word(dir.string()) + " && STUB_RECORD=" + shell_word(record.string());
  ASSERT_EQ(std::system(
                (environment + " SLURM_ARRAY_TASK_ID=1 bash " + shell_word((farm / "array.sbatch").string())).c_str()),
            0);
  ASSERT_EQ(std::system((environment + " bash " + shell_word((farm / "check.sbatch").string())).c_str()), 0);
  const auto calls = stub_calls(record);
  ASSERT_EQ(calls.size(), 3u);
  EXPECT_EQ(calls[0],
            (std::vector<std::string>{"deform", rig, input, "-o", output, "--frames", "1-4", "--chunk", "1/3",
                                      "--skip-existing", "--manifest", (farm / "manifests" / "task-1.json").string()}));
  EXPECT_EQ(calls[1], (std::vector<std::string>{"manifest", "merge", (farm / "manifest.json").string()}));
  EXPECT_EQ(calls[2],
            (std::vector<std::string>{"manifest", "check", (farm / "manifest.json").string(), "--frames", "1-4"}));
}

// Plain values are written as they are, so the scripts stay easy to read.
TEST(FarmScript, PlainValuesAreNotQuoted) {
  const fs::path dir = scratch("farm_script_plain");
  for (int f = 1; f <= 2; ++f) fs::copy_file(asset("pillar.ply"), dir / ("in.000" + std::to_string(f) + ".ply"));
  const auto r = run("farm slurm " + asset("rigs/pillar_twist.json") + " " + (dir / "in.####.ply").string() + " -o " +
                         (dir / "o.####.ply").string() + " --frames 1-2 --tasks 2 --mem 4G --partition short",
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string array = read_file(dir / "farm/array.sbatch");
  EXPECT_NE(array.find("#SBATCH --output=" + (dir / "farm/logs").string() + "/task-%A_%a.out\n"), std::string::npos)
      << array;
  EXPECT_NE(array.find("#SBATCH --mem=4G\n"), std::string::npos) << array;
  EXPECT_NE(array.find("#SBATCH --partition=short\n"), std::string::npos) << array;
}

}  // namespace
}  // namespace probedeform
