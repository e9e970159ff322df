#pragma once
// Running the executable as a user would, for the command-line tests.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace probedeform::testing {

namespace fs = std::filesystem;

struct RunResult {
  int status = -1;
  std::string out;
  std::string err;
};

inline std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

inline fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(PROBEDEFORM_TEST_TMP) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Runs `probedeform ARGS` with stdout and stderr captured in files; `environment` is put
// before the command ("VK_ICD_FILENAMES=/none").
inline RunResult run(const std::string& args, const fs::path& dir, const std::string& environment = "") {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string command =
      environment + " " + std::string(PROBEDEFORM_EXE) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int raw = std::system(command.c_str());
  RunResult result;
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  result.out = read_file(out);
  result.err = read_file(err);
  fs::remove(out);
  fs::remove(err);
  return result;
}

inline std::string asset(const std::string& name) { return std::string(PROBEDEFORM_ASSETS) + "/" + name; }

inline void write_text(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// True when `devices` lists a usable Vulkan device (CI has lavapipe; elsewhere maybe not).
inline bool have_vulkan(const fs::path& dir) {
  const auto report = nlohmann::json::parse(run("devices --json", dir).out);
  for (const auto& device : report["devices"]) {
    if (device["usable"].get<bool>()) return true;
  }
  return false;
}

// Starts `arguments` (the program's path first) with stderr to /dev/null, without waiting:
// its process id, or -1 (a test failure) where it could not start. Never kill(-1, ...) on it.
inline pid_t spawn_quiet(const std::vector<std::string>& arguments) {
  std::vector<char*> argv;
  for (const std::string& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int failed = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  EXPECT_EQ(failed, 0) << std::strerror(failed);
  return failed == 0 ? pid : -1;
}

// One line on stderr, in the contract's form, naming `subject`.
inline void expect_one_error_line(const RunResult& r, const std::string& subject) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("probedeform: error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(subject), std::string::npos) << r.err;
}

// Nothing but the files the test itself put there: no output, no temporary file.
inline void expect_only(const fs::path& dir, std::size_t files) {
  std::size_t count = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++count;
  EXPECT_EQ(count, files);
}

}  // namespace probedeform::testing
