// Every refusal is one line, "probedeform: error: <file or option>: <what is wrong>", exit
// status 2, for whatever a user can give: bad options of every subcommand, missing files,
// folders given as files, empty and foreign files of every format, broken rigs. An
// "internal error" is a bug, never the answer to a user's file.
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::run;
using testing::RunResult;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

// Arguments, with {dir} for the scratch folder, {rig} and {ply} for bundled assets; and
// what the line must name (each of them).
struct Case {
  std::string arguments;
  std::vector<std::string> names;
};

const std::vector<Case>& cases() {
  static const std::vector<Case> all = {
      // The command line itself.
      {"", {"command"}},
      {"nosuch", {"nosuch"}},
      {"--bogus", {"--bogus"}},
      // deform
      {"deform", {"RIG"}},
      {"deform {rig}", {"INPUT"}},
      {"deform {rig} {ply}", {"--output"}},
      {"deform {rig} {ply} -o", {"--output"}},
      {"deform {rig} {ply} -o {dir}/o.ply --bogus", {"--bogus"}},
      {"deform {rig} {ply} -o {dir}/o.ply --bogus a b", {"--bogus"}},
      {"deform {rig} {ply} -o {dir}/o.ply extra", {"extra"}},
      {"deform {rig} {ply} -o {dir}/o.ply --frames abc", {"--frames"}},
      {"deform {rig} {ply} -o {dir}/o.ply --frames 5-2", {"--frames"}},
      {"deform {rig} {ply} -o {dir}/o.ply --frame abc", {"--frame"}},
      {"deform {rig} {ply} -o {dir}/o.ply --frame 1 --frames 1-3", {"--frame", "--frames"}},
      {"deform {rig} {ply} -o {dir}/o.ply --iterations 1.5", {"--iterations"}},
      {"deform {rig} {ply} -o {dir}/o.ply --check=x", {"--check"}},
      {"deform {rig} {ply} -o {dir}/o.ply --blend nope", {"--blend"}},
      {"deform {rig} {ply} -o {dir}/o.ply --weights nope", {"--weights"}},
      {"deform {rig} {ply} -o {dir}/o.ply --backend nope", {"--backend"}},
      {"deform {rig} {ply} -o {dir}/o.ply --position-codec fxpt16", {"--position-codec"}},
      {"deform {rig} {ply} -o {dir}/o.obj", {"o.obj"}},
      {"deform {rig} {ply} -o {dir}/o.ply --arap --backend simd --iterations 0", {"--iterations"}},
      {"deform {rig} {ply} -o {dir}/o.ply --arap --stiffness nope", {"--stiffness"}},
      // info, compare, convert, bench, render, devices
      {"info", {"FILE"}},
      {"info {ply} extra", {"extra"}},
      {"info --json=x {ply}", {"--json"}},
      {"compare {ply}", {"B"}},
      {"compare {ply} {ply} --tolerance x", {"--tolerance"}},
      {"compare {ply} {ply} --tolerance -1", {"--tolerance"}},
      {"convert {ply}", {"OUTPUT"}},
      {"convert {ply} {dir}/o.vdb --voxel-size x", {"--voxel-size"}},
      {"convert {ply} {dir}/o.vdb --voxel-size 0", {"--voxel-size"}},
      {"convert {ply} {dir}/o.vdb --position-codec nope", {"--position-codec"}},
      {"convert {ply} {dir}/o.obj", {"o.obj"}},
      {"convert {ply} {dir}/o", {"o"}},
      {"bench --points x", {"--points"}},
      {"bench --repeats 0", {"--repeats"}},
      {"bench --cloud nope", {"--cloud"}},
      {"bench --bogus", {"--bogus"}},
      {"render", {"INPUT"}},
      {"render {ply} -o {dir}/o.png --size abc", {"--size"}},
      {"render {ply} -o {dir}/o.png --camera 1,2", {"--camera"}},
      {"render {ply} -o {dir}/o.txt", {"o.txt"}},
      {"devices --bogus", {"--bogus"}},
      // Missing files.
      {"deform {dir}/nowhere.json {ply} -o {dir}/o.ply", {"nowhere.json"}},
      {"deform {rig} {dir}/nowhere.ply -o {dir}/o.ply", {"nowhere.ply"}},
      {"deform {rig} {dir}/nowhere.####.ply -o {dir}/o.####.ply --frames 1-3", {"nowhere.0001.ply"}},
      {"info {dir}/nowhere.vdb", {"nowhere.vdb"}},
      {"info {dir}/nowhere.txt", {"nowhere.txt"}},
      {"compare {dir}/nowhere.ply {ply}", {"nowhere.ply"}},
      {"compare {ply} {dir}/nowhere.xyz", {"nowhere.xyz"}},
      {"convert {dir}/nowhere.ply {dir}/o.vdb", {"nowhere.ply"}},
      {"render {dir}/nowhere.ply -o {dir}/o.png", {"nowhere.ply"}},
      {"render {ply} -o {dir}/o.png --rig {dir}/nowhere.json", {"nowhere.json"}},
      // A file name with a line break in it is written with an escape, on the one line.
      {"info \"{dir}/line$(printf '\\nbreak').ply\"", {"line\\nbreak.ply"}},
      // Folders given as files.
      {"deform {dir}/folder.json {ply} -o {dir}/o.ply", {"folder.json"}},
      {"deform {rig} {ply} -o {dir}/folder.ply", {"folder.ply"}},
      {"convert {ply} {dir}/folder.vdb", {"folder.vdb"}},
      // Rigs: empty, not JSON, a JSON syntax error over several lines, an unknown key.
      {"deform {dir}/empty.json {ply} -o {dir}/o.ply", {"empty.json"}},
      {"deform {dir}/junk.json {ply} -o {dir}/o.ply", {"junk.json"}},
      {"deform {dir}/syntax.json {ply} -o {dir}/o.ply", {"syntax.json"}},
      {"deform {dir}/key.json {ply} -o {dir}/o.ply", {"key.json", "probez"}},
      {"render {ply} -o {dir}/o.png --rig {dir}/syntax.json", {"syntax.json"}},
      // OpenVDB refuses an attribute name that PLY allows: its RuntimeError once reached
      // the user as "internal error" with no file named.
      {"convert {dir}/dotted.ply {dir}/o.vdb", {"o.vdb", "dotted.ply", "mass.kg"}},
  };
  return all;
}

// The formats whose empty or foreign file is an error. A zero-byte .xyz or .obj is a cloud
// of no points (what the writers write for one), so only their foreign bytes are tried.
const char* const kFormats[] = {"ply", "xyz", "obj", "off", "vdb"};
bool empty_is_valid(const std::string& format) { return format == "xyz" || format == "obj"; }

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

class OneLineMessage : public ::testing::Test {
 protected:
  void SetUp() override {
    // A folder of each test's own: ctest runs the tests of this fixture at once.
    dir_ = scratch(std::string("one_line_message_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    for (const char* format : kFormats) fs::create_directory(dir_ / (std::string("folder.") + format));
    fs::create_directory(dir_ / "folder.json");
    for (const std::string format : {"ply", "xyz", "obj", "off", "vdb", "json"}) {
      write_text(dir_ / ("empty." + format), "");
      // Bytes of no format: a control character first, then binary.
      std::string junk = "\x01\x7f\xfe";
      for (int i = 0; i < 200; ++i) junk += static_cast<char>((i * 73 + 11) & 0xff);
      write_text(dir_ / ("junk." + format), junk);
    }
    write_text(dir_ / "syntax.json",
               "{\"version\": 1, \"probes\": [\n  {\"rest\": {\"position\": [0, 0, 0]}},\n"
               "  {\"rest\" {\"position\": [1, 0, 0]}}\n]}\n");
    write_text(dir_ / "key.json", R"({"version": 1, "probez": []})");
    write_text(dir_ / "dotted.ply",
               "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
               "property float mass.kg\nend_header\n0 0 0 1\n1 1 1 2\n");
  }

  RunResult run_case(const std::string& arguments) const {
    std::string command = replaced(arguments, "{dir}", dir_.string());
    command = replaced(command, "{rig}", asset("rigs/plate_bend.json"));
    command = replaced(command, "{ply}", asset("plate.ply"));
    return run(command, dir_);
  }

  // The contract, and nothing written: no o.* output appears in the folder.
  void expect_refused(const std::string& arguments, const std::vector<std::string>& names) const {
    SCOPED_TRACE("probedeform " + arguments);
    const RunResult r = run_case(arguments);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(r.err.rfind("probedeform: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(r.err.empty() || r.err.back() != '\n') << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    // After the prefix, the subject comes first: "<file or option>: ".
    const std::string rest = r.err.substr(std::min(r.err.size(), std::string("probedeform: error: ").size()));
    EXPECT_NE(rest.find(": "), std::string::npos) << r.err;
    for (const std::string& name : names) EXPECT_NE(r.err.find(name), std::string::npos) << name << " in " << r.err;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      EXPECT_NE(entry.path().stem(), "o") << entry.path() << " was written";
    }
  }

  fs::path dir_;
};

TEST_F(OneLineMessage, EveryBadOptionAndFile) {
  for (const Case& c : cases()) expect_refused(c.arguments, c.names);
}

// Every reading command on every format's folder, empty file and foreign bytes.
TEST_F(OneLineMessage, EveryFormatsFolderEmptyAndForeignFile) {
  for (const std::string format : kFormats) {
    for (const std::string kind : {"folder", "empty", "junk"}) {
      if (kind == "empty" && empty_is_valid(format)) continue;
      if (kind == "junk" && format == "obj") continue;  // OBJ ignores the lines it does not know
      const std::string file = kind + "." + format;
      const std::string path = "{dir}/" + file;
      expect_refused("info " + path, {file});
      expect_refused("info --json " + path, {file});
      expect_refused("deform {rig} " + path + " -o {dir}/o." + format, {file});
      expect_refused("compare " + path + " {ply}", {file});
      expect_refused("compare {ply} " + path, {file});
      if (format != "obj" && format != "off") expect_refused("convert " + path + " {dir}/o.ply", {file});
      expect_refused("render " + path + " -o {dir}/o.png", {file});
    }
  }
}

// Without a Vulkan device the default backend says which backend it chose; a refusal found
// while planning the file must still be the only line (the choice is said after the plan).
TEST_F(OneLineMessage, NoVulkanNoteDoesNotPrecedeARefusal) {
  SCOPED_TRACE("VK_ICD_FILENAMES=/none");
  const RunResult r = run(replaced(replaced("deform {rig} {ply} -o {dir}/o.ply --vector nope", "{dir}", dir_.string()),
                                   "{rig} {ply}", asset("rigs/plate_bend.json") + " " + asset("plate.ply")),
                          dir_, "VK_ICD_FILENAMES=/none");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("probedeform: error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// A comment that is not UTF-8 once stopped `info --json` with nlohmann's internal error.
TEST_F(OneLineMessage, JsonReportOfBytesThatAreNotUtf8) {
  write_text(dir_ / "latin.ply",
             "ply\nformat ascii 1.0\ncomment caf\xe9\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n0 0 0\n");
  const RunResult info = run_case("info --json {dir}/latin.ply");
  EXPECT_EQ(info.status, 0) << info.err;
  EXPECT_TRUE(nlohmann::json::accept(info.out)) << info.out;
  const RunResult compare = run_case("compare --json {dir}/latin.ply {dir}/latin.ply");
  EXPECT_EQ(compare.status, 0) << compare.err;
  EXPECT_TRUE(nlohmann::json::accept(compare.out)) << compare.out;
}

}  // namespace
}  // namespace probedeform
