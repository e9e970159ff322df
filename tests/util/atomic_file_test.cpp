#include "util/atomic_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "support/small_file_system.hpp"
#include "util/error.hpp"
#include "util/fd_streambuf.hpp"
#include "util/signal_cleanup.hpp"

namespace probedeform {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(PROBEDEFORM_TEST_TMP) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string contents(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void put(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::size_t entries(const fs::path& dir) {
  std::size_t count = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++count;
  return count;
}

void write_text(const fs::path& path, const std::string& text) {
  write_file_atomically(path, [&](std::ostream& out) { out << text; });
}

using testing::SmallFileSystem;

TEST(AtomicFile, WritesTheBytesAndLeavesNothingElse) {
  const fs::path dir = scratch("atomic_plain");
  write_text(dir / "out.txt", "hello\n");
  EXPECT_EQ(contents(dir / "out.txt"), "hello\n");
  EXPECT_EQ(entries(dir), 1u);
}

// A writer that throws half-way: the old file stays as it was, and no temporary is left.
TEST(AtomicFile, AFailedWriteLeavesTheDestinationUntouched) {
  const fs::path dir = scratch("atomic_throw");
  put(dir / "out.txt", "old");
  EXPECT_THROW(write_file_atomically(dir / "out.txt",
                                     [](std::ostream& out) {
                                       out << "half of the new";
                                       throw InputError("stop");
                                     }),
               InputError);
  EXPECT_EQ(contents(dir / "out.txt"), "old");
  EXPECT_EQ(entries(dir), 1u);
}

// The longest valid name (NAME_MAX bytes) still gets a temporary name that fits, and two
// such names that differ only at the end get different prefixes (the hash of the whole).
TEST(AtomicFile, ALongestNameCanBeWritten) {
  const fs::path dir = scratch("atomic_long");
  const std::string a(NAME_MAX - 4, 'a'), b = a.substr(0, a.size() - 1) + "b";
  EXPECT_LE(AtomicFile::temporary_prefix(dir / (a + ".ply")).size() + 6, std::size_t{NAME_MAX});
  EXPECT_NE(AtomicFile::temporary_prefix(dir / (a + ".ply")), AtomicFile::temporary_prefix(dir / (b + ".ply")));
  write_text(dir / (a + ".ply"), "long");
  EXPECT_EQ(contents(dir / (a + ".ply")), "long");
  EXPECT_EQ(entries(dir), 1u);
}

// Multi-byte characters are never cut in two when a long name is shortened.
TEST(AtomicFile, AShortenedNameKeepsWholeCharacters) {
  std::string name;
  while (name.size() < NAME_MAX - 8) name += "\xc3\xa9";  // é, two bytes each
  const std::string prefix = AtomicFile::temporary_prefix(fs::path("/tmp") / name);
  const std::size_t first_dot = 0, stem_end = prefix.find('.', 1);
  ASSERT_NE(stem_end, std::string::npos);
  EXPECT_EQ((stem_end - first_dot - 1) % 2, 0u) << prefix;
}

// A temporary file that no writer holds was left by a killed run: the next write of the
// same destination removes it. One that a live writer holds (flock) stays.
TEST(AtomicFile, StaleTemporariesOfTheDestinationAreRemoved) {
  const fs::path dir = scratch("atomic_stale");
  const std::string prefix = AtomicFile::temporary_prefix(dir / "out.vdb");
  put(dir / (prefix + "abc123"), "left by a killed run");
  put(dir / (prefix + "live00"), "being written");
  const int live = ::open((dir / (prefix + "live00")).c_str(), O_RDONLY);
  ASSERT_GE(live, 0);
  ASSERT_EQ(::flock(live, LOCK_EX), 0);
  put(dir / "other.vdb", "another file");
  write_text(dir / "out.vdb", "new");
  EXPECT_FALSE(fs::exists(dir / (prefix + "abc123")));
  EXPECT_TRUE(fs::exists(dir / (prefix + "live00")));
  EXPECT_EQ(contents(dir / "other.vdb"), "another file");
  ::close(live);
}

// Planted links are never followed: one at a name the old writer would have chosen, one
// with the temporary prefix (which the stale sweep must not open through), and the
// destination itself a link (replaced as a link, its target untouched).
TEST(AtomicFile, PlantedSymbolicLinksAreNeverFollowed) {
  const fs::path dir = scratch("atomic_links");
  put(dir / "victim", "precious");
  const std::string prefix = AtomicFile::temporary_prefix(dir / "out.vdb");
  fs::create_symlink(dir / "victim", dir / (".out.vdb.tmp" + std::to_string(::getpid())));
  fs::create_symlink(dir / "victim", dir / (prefix + "zzzzzz"));
  fs::create_symlink(dir / "victim", dir / "out.vdb");
  write_text(dir / "out.vdb", "new");
  EXPECT_EQ(contents(dir / "victim"), "precious");
  EXPECT_FALSE(fs::is_symlink(dir / "out.vdb"));
  EXPECT_EQ(contents(dir / "out.vdb"), "new");
}

TEST(AtomicFile, AMissingFolderIsAnInputErrorNamingThePath) {
  const fs::path path = scratch("atomic_missing") / "no" / "out.ply";
  try {
    write_text(path, "x");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
  }
}

// A full file system: EnvironmentError with the system's reason, the old file untouched,
// no temporary left behind (the bytes that did fit are gone with it).
TEST(AtomicFile, AFullDiskIsAnEnvironmentErrorAndLosesNothing) {
  const fs::path dir = scratch("atomic_full");
  const SmallFileSystem disk(dir, "64k");
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  put(dir / "out.bin", "old");
  try {
    write_text(dir / "out.bin", std::string(1 << 20, 'x'));
    FAIL() << "expected EnvironmentError";
  } catch (const EnvironmentError& error) {
    EXPECT_NE(std::string(error.what()).find("No space left on device"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("out.bin"), std::string::npos) << error.what();
  }
  EXPECT_EQ(contents(dir / "out.bin"), "old");
  EXPECT_EQ(entries(dir), 1u);
}

TEST(AtomicFile, AReadOnlyFileSystemIsAnEnvironmentError) {
  const fs::path dir = scratch("atomic_read_only");
  SmallFileSystem disk(dir, "64k");
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  put(dir / "out.txt", "old");
  ASSERT_TRUE(disk.make_read_only()) << std::strerror(errno);
  EXPECT_THROW(write_text(dir / "out.txt", "new"), EnvironmentError);
  EXPECT_EQ(contents(dir / "out.txt"), "old");
}

// The writer's errors are the system's: /dev/full refuses every byte with ENOSPC.
TEST(FdStreambuf, KeepsTheSystemsError) {
  const int fd = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
  if (fd < 0) GTEST_SKIP() << "no /dev/full here";
  FdStreambuf buffer(fd);
  std::ostream stream(&buffer);
  stream << "refused";
  stream.flush();
  EXPECT_FALSE(stream);
  EXPECT_EQ(buffer.error(), ENOSPC);
  ::close(fd);
}

TEST(AtomicFile, TheStreamSeeksAndTheDescriptorReadsWhatWasWritten) {
  AtomicFile file(scratch("atomic_descriptor") / "out.txt");
  file.stream() << "abc";
  file.flush();
  char read_back[3] = {};
  EXPECT_EQ(::pread(file.descriptor(), read_back, 3, 0), 3);
  EXPECT_EQ(std::string(read_back, 3), "abc");
  // Seeking back and writing over: what OpenVDB does to fill in offsets.
  file.stream().seekp(1);
  file.stream() << "X";
  file.stream().seekp(0, std::ios::end);
  EXPECT_EQ(file.stream().tellp(), std::streampos(3));
  file.flush();
  EXPECT_EQ(::pread(file.descriptor(), read_back, 3, 0), 3);
  EXPECT_EQ(std::string(read_back, 3), "aXc");
}

// A child process with the signal handlers installed that runs `start`, then tells the
// parent it is ready and waits to be signalled; returns once the child is ready, -1 if it
// could not start.
pid_t start_child(const std::function<void()>& start) {
  int ready[2];
  if (::pipe(ready) != 0) return -1;
  const pid_t child = ::fork();
  if (child == 0) {
    install_signal_cleanup();
    start();
    const char byte = 1;
    (void)!::write(ready[1], &byte, 1);
    for (;;) ::pause();
  }
  char byte = 0;
  if (child > 0 && ::read(ready[0], &byte, 1) != 1) ::waitpid(child, nullptr, 0);
  ::close(ready[0]);
  ::close(ready[1]);
  return byte == 1 ? child : -1;
}

// SIGTERM while a temporary file is open: the handler removes it and exits 143.
TEST(SignalCleanup, ASignalRemovesTheTemporaryFilesAndExits128PlusTheSignal) {
  const fs::path dir = scratch("signal_cleanup");
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) {
    std::unique_ptr<AtomicFile> file;
    const pid_t child = start_child([&] {
      file = std::make_unique<AtomicFile>(dir / "out.bin");
      file->stream() << std::string(1000, 'x');
      file->flush();
    });
    ASSERT_GT(child, 0);
    EXPECT_EQ(entries(dir), 1u);  // the temporary file, mid-write
    ::kill(child, signal);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + signal);
    EXPECT_EQ(entries(dir), 0u);
  }
}

// Signals while threads keep creating and dropping temporary files: whatever moment the
// signal lands at (before a file appears, while it is created, between the handler's sweep
// and the end), the process exits 128 + the signal and leaves no file behind.
TEST(SignalCleanup, ASignalWhileThreadsCreateFilesLeavesNone) {
  const fs::path dir = scratch("signal_cleanup_threads");
  std::mt19937 random(20261225);
  std::uniform_int_distribution<int> delay_us(0, 3000);
  const int signals[] = {SIGINT, SIGTERM, SIGHUP};
  for (int trial = 0; trial < 150; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const int signal = signals[trial % 3];
    const auto churn = [&dir](int thread) {
      for (long i = 0;; ++i) {
        AtomicFile file(dir / ("out" + std::to_string(thread) + ".bin"));
        file.stream() << i;
        file.flush();
      }  // never committed: each one is removed by its destructor
    };
    // Never joined: the signal ends the process.
    const pid_t child = start_child([&] {
      std::thread(churn, 0).detach();
      std::thread(churn, 1).detach();
    });
    ASSERT_GT(child, 0);
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(random)));
    ::kill(child, signal);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + signal);
    ASSERT_EQ(entries(dir), 0u);
  }
}

}  // namespace
}  // namespace probedeform
