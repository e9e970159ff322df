// The pipeline cache on disk (src/gpu/pipeline_cache.cpp): the file's checks without a
// device, then with the default device (skipped without one): a second deformer loads what
// the first wrote; a corrupt, foreign or truncated file is ignored, the output is the same
// to the bit, and the file is written again; a folder that cannot be written is no error.
#include "gpu/pipeline_cache.hpp"

#include <unistd.h>

#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "deform/deform_frame.hpp"
#include "gpu/gpu_deformer.hpp"
#include "io/point_file.hpp"
#include "rig/rig.hpp"
#include "support/assets_folder.hpp"
#include "support/scoped_env.hpp"

namespace probedeform {
namespace {

namespace fs = std::filesystem;

gpu::PipelineCacheIdentity test_identity() {
  gpu::PipelineCacheIdentity identity;
  identity.vendor_id = 0x10de;
  identity.device_id = 0x2330;
  identity.driver_version = 0x12345678;
  for (std::size_t i = 0; i < identity.cache_uuid.size(); ++i)
    identity.cache_uuid[i] = static_cast<std::uint8_t>(i * 7 + 1);
  identity.shader_hash = 0x0123456789abcdefull;
  return identity;
}

void put_u32(std::vector<std::byte>& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<std::byte>(v >> (8 * k)));
}

// A driver's data as VkPipelineCacheHeaderVersionOne says, for `identity`, with `body` bytes after.
std::vector<std::byte> driver_data(const gpu::PipelineCacheIdentity& identity, std::size_t body,
                                   std::uint32_t version = VK_PIPELINE_CACHE_HEADER_VERSION_ONE) {
  std::vector<std::byte> data;
  put_u32(data, 32);
  put_u32(data, version);
  put_u32(data, identity.vendor_id);
  put_u32(data, identity.device_id);
  for (const std::uint8_t b : identity.cache_uuid) data.push_back(static_cast<std::byte>(b));
  for (std::size_t i = 0; i < body; ++i) data.push_back(static_cast<std::byte>(i * 31));
  return data;
}

bool accepted(const std::vector<std::byte>& file, const gpu::PipelineCacheIdentity& identity) {
  return gpu::check_pipeline_cache_file(file, identity).rejected.empty();
}

TEST(PipelineCacheFile, WhatIsWrittenIsReadBackWhole) {
  const gpu::PipelineCacheIdentity identity = test_identity();
  const std::vector<std::byte> data = driver_data(identity, 1000);
  const std::vector<std::byte> file = gpu::pipeline_cache_file_bytes(data, identity);
  const gpu::CachePayload payload = gpu::check_pipeline_cache_file(file, identity);
  ASSERT_EQ(payload.rejected, "");
  EXPECT_EQ(std::vector<std::byte>(payload.data.begin(), payload.data.end()), data);
}

TEST(PipelineCacheFile, AnotherDeviceDriverOrShaderIsRejected) {
  const gpu::PipelineCacheIdentity identity = test_identity();
  const std::vector<std::byte> file = gpu::pipeline_cache_file_bytes(driver_data(identity, 64), identity);
  for (int which = 0; which < 5; ++which) {
    gpu::PipelineCacheIdentity other = identity;
    if (which == 0) other.vendor_id ^= 1;
    if (which == 1) other.device_id ^= 1;
    if (which == 2) other.driver_version ^= 1;
    if (which == 3) other.cache_uuid[15] ^= 1;
    if (which == 4) other.shader_hash ^= 1;
    EXPECT_FALSE(accepted(file, other)) << "identity field " << which;
  }
}

// Our header can match while the driver's own does not (a file copied between machines and
// renamed, or a bug): the driver's header is checked against the device all the same.
TEST(PipelineCacheFile, ADriverHeaderOfAnotherDeviceIsRejected) {
  const gpu::PipelineCacheIdentity identity = test_identity();
  gpu::PipelineCacheIdentity other_uuid = identity;
  other_uuid.cache_uuid[0] ^= 0xff;
  gpu::PipelineCacheIdentity other_device = identity;
  other_device.device_id += 1;
  EXPECT_FALSE(accepted(gpu::pipeline_cache_file_bytes(driver_data(other_uuid, 64), identity), identity));
  EXPECT_FALSE(accepted(gpu::pipeline_cache_file_bytes(driver_data(other_device, 64), identity), identity));
  EXPECT_FALSE(accepted(gpu::pipeline_cache_file_bytes(driver_data(identity, 64, 2), identity), identity));
  std::vector<std::byte> short_header = driver_data(identity, 0);
  short_header.resize(20);
  EXPECT_FALSE(accepted(gpu::pipeline_cache_file_bytes(short_header, identity), identity));
  // A header size past the data's end.
  std::vector<std::byte> long_header = driver_data(identity, 4);
  long_header[0] = std::byte{200};
  EXPECT_FALSE(accepted(gpu::pipeline_cache_file_bytes(long_header, identity), identity));
}

TEST(PipelineCacheFile, TruncatedPaddedFlippedOrRandomFilesAreRejected) {
  const gpu::PipelineCacheIdentity identity = test_identity();
  const std::vector<std::byte> file = gpu::pipeline_cache_file_bytes(driver_data(identity, 500), identity);
  for (const std::size_t keep : {std::size_t{0}, std::size_t{10}, std::size_t{63}, std::size_t{64}, file.size() - 1}) {
    EXPECT_FALSE(
        accepted(std::vector<std::byte>(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(keep)), identity))
        << keep << " bytes";
  }
  std::vector<std::byte> padded = file;
  padded.push_back(std::byte{0});
  EXPECT_FALSE(accepted(padded, identity));
  // A flipped bit anywhere: in our header, the driver's header, or the driver's body.
  for (const std::size_t at : {std::size_t{3}, std::size_t{70}, file.size() - 5}) {
    std::vector<std::byte> flipped = file;
    flipped[at] ^= std::byte{0x10};
    EXPECT_FALSE(accepted(flipped, identity)) << "bit flipped at byte " << at;
  }
  std::mt19937 random(7);
  std::vector<std::byte> noise(file.size());
  for (std::byte& b : noise) b = static_cast<std::byte>(random());
  EXPECT_FALSE(accepted(noise, identity));
}

// One file per device, driver and shader, side by side in one folder.
TEST(PipelineCacheFile, TheFileIsNamedAfterTheIdentity) {
  const gpu::PipelineCacheIdentity identity = test_identity();
  gpu::PipelineCacheIdentity other = identity;
  other.shader_hash += 1;
  const fs::path name = gpu::pipeline_cache_file("/c", identity);
  EXPECT_EQ(name.parent_path(), fs::path("/c"));
  EXPECT_NE(name, gpu::pipeline_cache_file("/c", other));
  EXPECT_NE(name.filename().string().find("10de-2330-12345678"), std::string::npos) << name;
}

using testing::ScopedEnv;

TEST(PipelineCacheFolder, TheEnvironmentChoosesIt) {
  const ScopedEnv home("HOME", "/home/u");
  {
    const ScopedEnv ours("PROBEDEFORM_CACHE_DIR", nullptr);
    const ScopedEnv xdg("XDG_CACHE_HOME", nullptr);
    EXPECT_EQ(gpu::pipeline_cache_folder(), fs::path("/home/u/.cache/probedeform"));
  }
  {
    const ScopedEnv ours("PROBEDEFORM_CACHE_DIR", nullptr);
    const ScopedEnv xdg("XDG_CACHE_HOME", "/x");
    EXPECT_EQ(gpu::pipeline_cache_folder(), fs::path("/x/probedeform"));
  }
  {
    const ScopedEnv ours("PROBEDEFORM_CACHE_DIR", "/scratch/c");
    const ScopedEnv xdg("XDG_CACHE_HOME", "/x");
    EXPECT_EQ(gpu::pipeline_cache_folder(), fs::path("/scratch/c"));
  }
  {
    const ScopedEnv ours("PROBEDEFORM_CACHE_DIR", "");
    const ScopedEnv xdg("XDG_CACHE_HOME", "");
    const ScopedEnv no_home("HOME", nullptr);
    EXPECT_EQ(gpu::pipeline_cache_folder(), std::nullopt);
  }
}

// ---------------------------------------------------------------------------------------
// With the default device.

struct Scene {
  DeformFrame frame;
  std::vector<double> rest;
};

// The tentacle asset at frame 24: a small cloud and a two-probe rig.
const Scene& scene() {
  static const Scene s = [] {
    const fs::path assets = testing::assets_folder();
    Scene made;
    made.frame = make_deform_frame(load_rig(assets / "rigs" / "tentacle_swirl.json"), 24.0);
    made.rest = io::read_vec3(*io::load_point_file(assets / "tentacle.ply"), {"x", "y", "z"});
    return made;
  }();
  return s;
}

// An empty scratch folder of this test's own.
fs::path scratch_folder() {
  const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path folder =
      fs::temp_directory_path() / ("probedeform-pipeline-cache-" + std::to_string(getpid()) + "-" + test->name());
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

struct CacheRun {
  std::vector<double> deformed;
  gpu::GpuStartup startup;
};

// A fresh deformer with its cache in `folder`, deforming the scene; none without a device.
std::optional<CacheRun> run_with_cache(const fs::path& folder) {
  gpu::GpuOptions options;
  options.cache_folder = folder;
  gpu::Result<gpu::GpuDeformer> created = gpu::GpuDeformer::create(options);
  if (!created) return std::nullopt;
  CacheRun run;
  run.deformed.assign(scene().rest.size(), 0.0);
  created.value().deform_points(scene().frame, {scene().rest, run.deformed, {}, {}, {}});
  run.startup = created.value().startup();
  return run;
}

std::vector<std::byte> read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> bytes(chars.size());
  for (std::size_t i = 0; i < chars.size(); ++i) bytes[i] = static_cast<std::byte>(chars[i]);
  return bytes;
}

void write_file(const fs::path& file, const std::vector<std::byte>& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// The identity a cache file names in our header (the writer's layout: magic 8, format 4,
// vendor, device, driver 4 each, UUID 16, shader hash 8).
gpu::PipelineCacheIdentity identity_of(const std::vector<std::byte>& file) {
  const auto le = [&](std::size_t at, int size) {
    std::uint64_t v = 0;
    for (int k = 0; k < size; ++k) v |= std::uint64_t{static_cast<std::uint8_t>(file.at(at + k))} << (8 * k);
    return v;
  };
  gpu::PipelineCacheIdentity identity;
  identity.vendor_id = static_cast<std::uint32_t>(le(12, 4));
  identity.device_id = static_cast<std::uint32_t>(le(16, 4));
  identity.driver_version = static_cast<std::uint32_t>(le(20, 4));
  for (std::size_t i = 0; i < VK_UUID_SIZE; ++i) identity.cache_uuid[i] = static_cast<std::uint8_t>(file.at(24 + i));
  identity.shader_hash = le(40, 8);
  return identity;
}

// Each test's first run, in a fresh folder: it compiles and writes the file.
class PipelineCacheOnDevice : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = scratch_folder();
    std::optional<CacheRun> first = run_with_cache(folder_);
    if (!first) GTEST_SKIP() << "no Vulkan device";
    first_ = std::move(*first);
    ASSERT_TRUE(first_.startup.cache.file.has_value());
    file_ = *first_.startup.cache.file;
  }
  void TearDown() override {
    std::error_code error;
    fs::permissions(folder_, fs::perms::owner_all, error);
    fs::remove_all(folder_, error);
  }
  fs::path folder_, file_;
  CacheRun first_;
};

// The first run compiles and writes the file; the second loads it before it creates its
// pipeline, and where the device says so (creation feedback), takes the pipeline from it.
TEST_F(PipelineCacheOnDevice, TheSecondDeformerLoadsWhatTheFirstWrote) {
  EXPECT_FALSE(first_.startup.cache.loaded);
  EXPECT_EQ(first_.startup.cache.rejected, "");
  EXPECT_EQ(first_.startup.pipelines_created, 1u);
  EXPECT_EQ(first_.startup.cache.saves, 1u);
  ASSERT_TRUE(fs::is_regular_file(file_));
  EXPECT_EQ(file_.parent_path(), folder_);
  const std::vector<std::byte> written = read_file(file_);
  EXPECT_EQ(file_, gpu::pipeline_cache_file(folder_, identity_of(written)));
  ASSERT_TRUE(accepted(written, identity_of(written)));

  const std::optional<CacheRun> second = run_with_cache(folder_);
  ASSERT_TRUE(second);
  EXPECT_TRUE(second->startup.cache.loaded) << second->startup.cache.rejected;
  EXPECT_EQ(second->startup.cache.rejected, "");
  EXPECT_GE(second->startup.cache.loaded_bytes, 32u);  // at least the driver's header
  EXPECT_EQ(second->startup.cache.loaded_bytes + 64, written.size());
  EXPECT_EQ(second->deformed, first_.deformed);
  if (second->startup.cache.loaded_bytes == 32) {
    // The header alone (lavapipe): nothing new to keep, so the file is not written again.
    EXPECT_EQ(second->startup.cache.saves, 0u);
    EXPECT_EQ(read_file(file_), written);
  } else if (second->startup.feedback) {
    EXPECT_EQ(second->startup.pipeline_cache_hits, second->startup.pipelines_created);
  }
  EXPECT_NE(first_.deformed, scene().rest) << "nothing moved";
}

// A file that fails a check is never given to the driver: the run is as without it, to the
// bit, and leaves a good file behind.
TEST_F(PipelineCacheOnDevice, ACorruptForeignOrTruncatedFileIsIgnoredAndRewritten) {
  const std::vector<std::byte> good = read_file(file_);
  ASSERT_GE(good.size(), 64u + 32u);
  std::mt19937 random(11);
  std::vector<std::byte> noise(good.size());
  for (std::byte& b : noise) b = static_cast<std::byte>(random());
  // Our header intact, the driver's UUID another (at byte 64 + 16 of the file).
  std::vector<std::byte> foreign_driver(good.begin() + 64, good.end());
  foreign_driver[16] ^= std::byte{0xff};
  std::vector<std::byte> truncated(good.begin(), good.end() - 1);
  std::vector<std::byte> header_only(good.begin(), good.begin() + 40);
  struct Case {
    const char* what;
    std::vector<std::byte> bytes;
  };
  const gpu::PipelineCacheIdentity identity = identity_of(good);
  ASSERT_TRUE(accepted(good, identity));
  const std::vector<Case> cases = {
      {"random bytes", noise},
      {"truncated by a byte", truncated},
      {"cut in its header", header_only},
      // Our header valid, so that only the check of the driver's header can refuse it.
      {"a driver header with another UUID", gpu::pipeline_cache_file_bytes(foreign_driver, identity)},
  };
  for (const Case& c : cases) {
    write_file(file_, c.bytes);
    const std::optional<CacheRun> run = run_with_cache(folder_);
    ASSERT_TRUE(run);
    EXPECT_FALSE(run->startup.cache.loaded) << c.what;
    EXPECT_NE(run->startup.cache.rejected, "") << c.what;
    EXPECT_EQ(run->deformed, first_.deformed) << c.what;
    EXPECT_EQ(run->startup.cache.saves, 1u) << c.what;
    EXPECT_TRUE(accepted(read_file(file_), identity)) << c.what << ": not written again";
  }
}

// A cache folder that cannot be made or written: the run works, with one note and no file.
TEST_F(PipelineCacheOnDevice, AFolderThatCannotBeWrittenIsNoError) {
  // A file where the folder should be: create_directories and the write both fail, as
  // root too (a read-only mode would not stop root).
  const fs::path in_the_way = folder_ / "not_a_folder";
  write_file(in_the_way, {std::byte{1}});
  const std::optional<CacheRun> blocked = run_with_cache(in_the_way / "cache");
  ASSERT_TRUE(blocked);
  EXPECT_EQ(blocked->deformed, first_.deformed);
  EXPECT_NE(blocked->startup.cache.note, "");
  EXPECT_EQ(blocked->startup.cache.saves, 0u);

  // A read-only folder (for a user other than root, whose writes it does not stop).
  const fs::path read_only = folder_ / "read_only";
  fs::create_directories(read_only);
  fs::permissions(read_only, fs::perms::owner_read | fs::perms::owner_exec);
  const std::optional<CacheRun> run = run_with_cache(read_only);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->deformed, first_.deformed);
  if (geteuid() != 0) {
    EXPECT_NE(run->startup.cache.note, "");
    EXPECT_FALSE(fs::exists(read_only / file_.filename()));
  }
  fs::permissions(read_only, fs::perms::owner_all);
}

}  // namespace
}  // namespace probedeform
