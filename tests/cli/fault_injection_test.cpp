// Faults injected into real runs of the command line: a full disk, a
// read-only folder, writes in place, planted symbolic links, two writers at once, signals
// in the middle of a write, a killed run's leftovers, a full standard output, a corrupt frame
// in the middle of a sequence. Each asserts the exit status, one line on stderr, the
// destination untouched or complete, and no temporary file left: a fault loses nothing and
// leaves nothing behind.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

#include "cli/cli_support.hpp"
#include "support/small_file_system.hpp"
#include "util/atomic_file.hpp"
#include "util/seeded_random.hpp"

namespace probedeform::testing {
namespace {

// One probe at the origin, turned and moved: every point moves.
constexpr const char* kRig = R"({"version": 1, "probes": [{"name": "p", "radius": 2,
  "rest": {"position": [0, 0, 0]},
  "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 30}, "translate": [0.5, 0, 0]}}]})";

// A binary PLY of `n` points on a spiral (x y z float).
void write_points_ply(const fs::path& path, std::size_t n) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << n
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(n);
    const float xyz[3] = {static_cast<float>(std::cos(40 * t)), static_cast<float>(std::sin(40 * t)),
                          static_cast<float>(2 * t - 1)};
    out.write(reinterpret_cast<const char*>(xyz), sizeof xyz);
  }
}

void write_xyz(const fs::path& path, std::size_t n) {
  std::ofstream out(path);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    out << 0.001 * t << ' ' << 0.5 << ' ' << -0.002 * t << '\n';
  }
}

// A strip of 2 * columns vertices and triangles between them, as OBJ or OFF text.
void write_strip_mesh(const fs::path& path, std::size_t columns, bool off) {
  std::ofstream out(path);
  const std::size_t faces = 2 * (columns - 1);
  if (off) out << "OFF\n" << 2 * columns << ' ' << faces << " 0\n";
  for (std::size_t i = 0; i < columns; ++i) {
    for (int row = 0; row < 2; ++row) {
      out << (off ? "" : "v ") << 0.01 * static_cast<double>(i) << ' ' << row * 0.1 << " 0.25\n";
    }
  }
  for (std::size_t i = 0; i + 1 < columns; ++i) {
    const std::size_t a = 2 * i, b = a + 1, c = a + 2, d = a + 3;
    if (off) {
      out << "3 " << a << ' ' << c << ' ' << b << "\n3 " << b << ' ' << c << ' ' << d << '\n';
    } else {
      out << "f " << a + 1 << ' ' << c + 1 << ' ' << b + 1 << "\nf " << b + 1 << ' ' << c + 1 << ' ' << d + 1 << '\n';
    }
  }
}

// What a clean run writes for `input`, for comparing with what survived a fault.
std::string clean_output(const fs::path& dir, const std::string& input, const std::string& name) {
  const RunResult r = run(
      "deform " + (dir / "rig.json").string() + " " + input + " -o " + (dir / name).string() + " --backend cpu --quiet",
      dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return read_file(dir / name);
}

// One line on stderr in the contract's form, naming `subject`, with exit status `status`.
void expect_one_line(const RunResult& r, int status, const std::string& subject, const std::string& reason) {
  EXPECT_EQ(r.status, status) << r.err;
  EXPECT_EQ(r.err.rfind("probedeform: error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(subject), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(reason), std::string::npos) << r.err;
}

// Files in `dir` whose names mark them as temporary files of ours.
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".probedeform-") != std::string::npos || name.find(".tmp") != std::string::npos)
      found.push_back(name);
  }
  return found;
}

struct Inputs {
  fs::path dir;
  std::vector<std::string> files;  // one per format, each larger than the small disk
};

Inputs make_inputs(const std::string& name) {
  Inputs inputs{scratch(name), {}};
  const fs::path& dir = inputs.dir;
  write_text(dir / "rig.json", kRig);
  write_points_ply(dir / "in.ply", 2000);
  write_xyz(dir / "in.xyz", 2000);
  write_strip_mesh(dir / "in.obj", 400, false);
  write_strip_mesh(dir / "in.off", 400, true);
  const RunResult converted =
      run("convert " + (dir / "in.ply").string() + " " + (dir / "in.vdb").string() + " --position-codec null", dir);
  EXPECT_EQ(converted.status, 0) << converted.err;
  for (const char* file : {"in.ply", "in.xyz", "in.obj", "in.off", "in.vdb"})
    inputs.files.push_back((dir / file).string());
  return inputs;
}

std::string extension(const std::string& path) { return fs::path(path).extension().string(); }

// A full disk under every format's writer: exit 3 with the system's reason, the old file at
// the destination untouched, nothing else left there.
TEST(FaultInjection, AFullDiskLosesNothingInEveryFormat) {
  const Inputs inputs = make_inputs("fault_full_disk");
  const fs::path disk_dir = inputs.dir / "disk";
  fs::create_directories(disk_dir);
  const SmallFileSystem disk(disk_dir, "8k");
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  for (const std::string& input : inputs.files) {
    SCOPED_TRACE(input);
    const fs::path output = disk_dir / ("out" + extension(input));
    write_text(output, "old");
    const RunResult r =
        run("deform " + (inputs.dir / "rig.json").string() + " " + input + " -o " + output.string() + " --backend cpu",
            inputs.dir);
    expect_one_line(r, 3, output.string(), "No space left on device");
    EXPECT_EQ(read_file(output), "old");
    EXPECT_TRUE(temporaries(disk_dir).empty());
    fs::remove(output);
  }
  // convert writes through the same path.
  const fs::path converted = disk_dir / "converted.vdb";
  const RunResult r = run("convert " + inputs.files[0] + " " + converted.string(), inputs.dir);
  expect_one_line(r, 3, converted.string(), "No space left on device");
  EXPECT_FALSE(fs::exists(converted));
  EXPECT_TRUE(temporaries(disk_dir).empty());
}

// A file large enough that its rows go to the disk in one direct write (8 MiB or more) on a
// disk of 4 MiB: the same exit 3, the old file untouched, nothing left.
TEST(FaultInjection, AFullDiskUnderOneLargeWriteLosesNothing) {
  const fs::path dir = scratch("fault_full_disk_large");
  write_text(dir / "rig.json", kRig);
  write_points_ply(dir / "large.ply", 800000);  // 9.6 MB of rows
  const fs::path disk_dir = dir / "disk";
  fs::create_directories(disk_dir);
  const SmallFileSystem disk(disk_dir, "4m");
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  for (const char* backend : {"cpu", "simd"}) {
    SCOPED_TRACE(backend);
    const fs::path output = disk_dir / "out.ply";
    write_text(output, "old");
    const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "large.ply").string() + " -o " +
                                output.string() + " --backend " + backend,
                            dir);
    expect_one_line(r, 3, output.string(), "No space left on device");
    EXPECT_EQ(read_file(output), "old");
    EXPECT_TRUE(temporaries(disk_dir).empty());
  }
}

// In place (-o the input) on a disk with no room for a second copy: the input survives.
TEST(FaultInjection, AFullDiskInPlaceKeepsTheInput) {
  const Inputs inputs = make_inputs("fault_in_place");
  const fs::path disk_dir = inputs.dir / "disk";
  fs::create_directories(disk_dir);
  for (const char* name : {"in.ply", "in.vdb"}) {
    SCOPED_TRACE(name);
    // Room for the input and a few pages more, not for a second copy.
    const auto size = fs::file_size(inputs.dir / name);
    const SmallFileSystem disk(disk_dir, std::to_string((size / 4096 + 3) * 4) + "k");
    if (!disk.mounted()) GTEST_SKIP() << disk.reason();
    const fs::path input = disk_dir / name;
    fs::copy_file(inputs.dir / name, input);
    const std::string before = read_file(input);
    const RunResult r = run("deform " + (inputs.dir / "rig.json").string() + " " + input.string() + " -o " +
                                input.string() + " --backend cpu",
                            inputs.dir);
    expect_one_line(r, 3, input.string(), "No space left on device");
    EXPECT_EQ(read_file(input), before);
    EXPECT_TRUE(temporaries(disk_dir).empty());
  }
}

// A sequence that fills the disk part-way: the frames before are complete (the bytes of a
// clean run), the message says which were written, and nothing partial is left.
TEST(FaultInjection, ASequenceOnAFullDiskKeepsTheFramesBefore) {
  const Inputs inputs = make_inputs("fault_sequence");
  const std::string clean = clean_output(inputs.dir, inputs.files[0], "clean.ply");
  const fs::path disk_dir = inputs.dir / "disk";
  fs::create_directories(disk_dir);
  // Room for two frames of 24 kB (and a page or two), not three.
  const SmallFileSystem disk(disk_dir, "56k");
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  const RunResult r = run("deform " + (inputs.dir / "rig.json").string() + " " + inputs.files[0] + " -o " +
                              (disk_dir / "out.####.ply").string() + " --frames 1-5 --backend cpu --quiet",
                          inputs.dir);
  expect_one_line(r, 3, (disk_dir / "out.0003.ply").string(), "frames 1-2 were written, frames 3-5 not");
  EXPECT_EQ(read_file(disk_dir / "out.0001.ply"), clean);  // the rig does not move over frames
  EXPECT_EQ(read_file(disk_dir / "out.0002.ply"), clean);
  EXPECT_FALSE(fs::exists(disk_dir / "out.0003.ply"));
  EXPECT_TRUE(temporaries(disk_dir).empty());
}

// A frame whose header reads but whose body proves corrupt (a word where a number belongs,
// past what the header check reads): the run stops there with exit 2 naming that input,
// the frames before it are complete (the bytes of a clean run of each), and the message
// says which were written.
TEST(FaultInjection, ACorruptFrameMidSequenceKeepsTheFramesBefore) {
  const fs::path dir = scratch("fault_corrupt_frame");
  write_text(dir / "rig.json", kRig);
  const auto ascii_ply = [](std::size_t n, std::size_t bad) {
    std::string text = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(n) +
                       "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    for (std::size_t i = 0; i < n; ++i)
      text += i == bad ? "0.5 pear 0.25\n" : std::to_string(0.01 * static_cast<double>(i)) + " 0.5 0.25\n";
    return text;
  };
  const std::size_t n = 3000, none = n;
  for (int frame = 1; frame <= 5; ++frame) {
    char name[32];
    std::snprintf(name, sizeof name, "in.%04d.ply", frame);
    write_text(dir / name, ascii_ply(n, frame == 3 ? n - 10 : none));
  }
  const std::string clean = clean_output(dir, (dir / "in.0001.ply").string(), "clean.ply");
  const fs::path out_dir = dir / "out";
  fs::create_directories(out_dir);
  const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "in.####.ply").string() + " -o " +
                              (out_dir / "out.####.ply").string() + " --frames 1-5 --backend cpu --quiet",
                          dir);
  expect_one_line(r, 2, (dir / "in.0003.ply").string(), "frames 1-2 were written, frames 3-5 not");
  EXPECT_EQ(read_file(out_dir / "out.0001.ply"), clean);  // every frame's input holds the same points
  EXPECT_EQ(read_file(out_dir / "out.0002.ply"), clean);
  for (const char* absent : {"out.0003.ply", "out.0004.ply", "out.0005.ply"})
    EXPECT_FALSE(fs::exists(out_dir / absent));
  EXPECT_TRUE(temporaries(out_dir).empty());
}

// A read-only folder: exit 3 (the environment refused), the old file untouched.
TEST(FaultInjection, AReadOnlyFolderIsAnEnvironmentFault) {
  const Inputs inputs = make_inputs("fault_read_only");
  const fs::path disk_dir = inputs.dir / "disk";
  fs::create_directories(disk_dir);
  SmallFileSystem disk(disk_dir, "1m");
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  write_text(disk_dir / "out.ply", "old");
  ASSERT_TRUE(disk.make_read_only()) << std::strerror(errno);
  const RunResult r = run("deform " + (inputs.dir / "rig.json").string() + " " + inputs.files[0] + " -o " +
                              (disk_dir / "out.ply").string() + " --backend cpu",
                          inputs.dir);
  expect_one_line(r, 3, (disk_dir / "out.ply").string(), "Read-only file system");
  EXPECT_EQ(read_file(disk_dir / "out.ply"), "old");
}

// Links planted where a writer might look: the destination itself, names with our
// temporary prefix (the stale sweep opens those), and the names the old writer used. None
// is followed: the victim keeps its bytes.
TEST(FaultInjection, PlantedSymbolicLinksAreNeverFollowed) {
  const Inputs inputs = make_inputs("fault_links");
  const std::string clean = clean_output(inputs.dir, inputs.files[4], "clean.vdb");
  const fs::path victim = inputs.dir / "victim";
  write_text(victim, "precious");
  const fs::path output = inputs.dir / "out.vdb";
  const std::string prefix = AtomicFile::temporary_prefix(output);
  for (const char* suffix : {"aaaaaa", "zzzzzz", "000000"}) fs::create_symlink(victim, inputs.dir / (prefix + suffix));
  for (int pid = 1; pid < 64; ++pid) fs::create_symlink(victim, inputs.dir / (".out.vdb.tmp" + std::to_string(pid)));
  fs::create_symlink(victim, output);
  const RunResult r = run("deform " + (inputs.dir / "rig.json").string() + " " + inputs.files[4] + " -o " +
                              output.string() + " --backend cpu",
                          inputs.dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_file(victim), "precious");
  EXPECT_FALSE(fs::is_symlink(output));
  EXPECT_EQ(read_file(output), clean);
}

// Two runs writing the same output at once: both succeed, the output is one whole run's
// bytes (both write the same), and neither leaves a temporary file.
TEST(FaultInjection, TwoWritersAtOnceLeaveOneWholeFile) {
  const Inputs inputs = make_inputs("fault_two_writers");
  for (const std::string& input : {inputs.files[0], inputs.files[4]}) {
    SCOPED_TRACE(input);
    const std::string clean = clean_output(inputs.dir, input, "clean" + extension(input));
    const fs::path output = inputs.dir / ("both" + extension(input));
    const std::string command = std::string(PROBEDEFORM_EXE) + " deform " + (inputs.dir / "rig.json").string() + " " +
                                input + " -o " + output.string() + " --backend cpu --quiet";
    const int status =
        std::system(("(" + command + " & a=$!; " + command + " & b=$!; wait $a && wait $b) 2>&1").c_str());
    EXPECT_EQ(WEXITSTATUS(status), 0);
    EXPECT_EQ(read_file(output), clean);
    EXPECT_TRUE(temporaries(inputs.dir).empty());
  }
}

// Polls `dir` until one of our temporary files appears there (the child is mid-write) or
// the child has exited; true in the first case.
bool wait_for_temporary(const fs::path& dir, pid_t child) {
  for (int polls = 0; polls < 20000; ++polls) {
    if (!temporaries(dir).empty()) return true;
    siginfo_t info{};
    if (::waitid(P_PID, static_cast<id_t>(child), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == child) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return false;
}

// SIGINT, SIGTERM and SIGHUP at seeded random moments of a run that writes a large file,
// and at the moment its temporary file appears: the run either finished (exit 0, the whole
// output) or stopped with 128 + the signal, with no temporary file left and the
// destination either as it was (absent) or, for a signal after the rename, whole. A signal before main() installs its
// handlers kills the process before it has written anything: allowed, and the same checks hold.
TEST(FaultInjection, SignalsMidWriteLeaveNothingPartial) {
  const fs::path dir = scratch("fault_signals");
  write_text(dir / "rig.json", kRig);
  write_points_ply(dir / "big.ply", 600000);
  const auto start = std::chrono::steady_clock::now();
  const std::string clean = clean_output(dir, (dir / "big.ply").string(), "clean.ply");
  const double run_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  SeededRandom random(20261224);
  std::uniform_real_distribution<double> moment(0.0, 1.1 * run_ms);
  const int signals[] = {SIGINT, SIGTERM, SIGHUP};
  int mid_write = 0;
  for (int trial = 0; trial < 12; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const int signal = signals[trial % 3];
    const fs::path output = dir / "out.ply";
    fs::remove(output);
    const pid_t child = spawn_quiet({PROBEDEFORM_EXE, "deform", (dir / "rig.json").string(), (dir / "big.ply").string(),
                                     "-o", output.string(), "--backend", "cpu", "--quiet"});
    ASSERT_GT(child, 0);  // never kill(-1, ...): that signals every process of the user
    if (trial % 2 == 0) {
      std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(moment(random)));
    } else if (wait_for_temporary(dir, child)) {
      ++mid_write;
    }
    ::kill(child, signal);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
      EXPECT_EQ(WEXITSTATUS(status), 128 + signal);
    }
    // A signal after the rename finds the output already whole: it is kept, and stopping
    // then must not remove it. Before the rename, nothing is there.
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      EXPECT_EQ(read_file(output), clean);
    } else if (fs::exists(output)) {
      EXPECT_EQ(read_file(output), clean);
    }
    EXPECT_TRUE(temporaries(dir).empty());
  }
  // Half the trials wait for the temporary file: those land mid-write, or the test is of nothing.
  EXPECT_GE(mid_write, 5);
}

// A run killed outright mid-write (SIGKILL: no handler runs) leaves its temporary file;
// the next run writing the same output removes it.
TEST(FaultInjection, AKilledRunsTemporaryIsRemovedByTheNextRun) {
  const fs::path dir = scratch("fault_killed");
  write_text(dir / "rig.json", kRig);
  write_points_ply(dir / "big.ply", 600000);
  const fs::path output = dir / "out.ply";
  const pid_t child = spawn_quiet({PROBEDEFORM_EXE, "deform", (dir / "rig.json").string(), (dir / "big.ply").string(),
                                   "-o", output.string(), "--backend", "cpu", "--quiet"});
  ASSERT_GT(child, 0);  // never kill(-1, ...): that signals every process of the user
  const bool mid_write = wait_for_temporary(dir, child);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  ASSERT_TRUE(mid_write) << "the run ended before its temporary file appeared";
  ASSERT_EQ(temporaries(dir).size(), 1u);
  EXPECT_FALSE(fs::exists(output));
  const std::string clean = clean_output(dir, (dir / "big.ply").string(), "out.ply");
  EXPECT_FALSE(clean.empty());
  EXPECT_TRUE(temporaries(dir).empty());
}

// Standard output that refuses its bytes: exit 3 and one line, not a silent success.
TEST(FaultInjection, AFullStandardOutputIsAnEnvironmentFault) {
  const Inputs inputs = make_inputs("fault_stdout");
  const fs::path err = inputs.dir / "err.txt";
  const int status = std::system(
      (std::string(PROBEDEFORM_EXE) + " info --json " + inputs.files[0] + " >/dev/full 2>" + err.string()).c_str());
  RunResult r;
  r.status = WEXITSTATUS(status);
  r.err = read_file(err);
  expect_one_line(r, 3, "standard output", "No space left on device");
}

}  // namespace
}  // namespace probedeform::testing
