#include "gpu/pipeline_cache.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <system_error>

#include "gpu/vulkan_error.hpp"
#include "util/atomic_file.hpp"

namespace probedeform::gpu {

namespace {

// Our header: magic, format, the identity, then the payload's size and checksum.
constexpr std::array<char, 8> kMagic = {'P', 'D', 'P', 'I', 'P', 'E', 'C', 'A'};
constexpr std::uint32_t kFormat = 1;
constexpr std::size_t kHeaderBytes = 8 + 4 + 3 * 4 + VK_UUID_SIZE + 3 * 8;
// The driver's own header (VkPipelineCacheHeaderVersionOne): size, version, vendor,
// device, UUID.
constexpr std::size_t kDriverHeaderBytes = 4 * 4 + VK_UUID_SIZE;
// A file larger than this is not ours (drivers' caches of one shader are kilobytes to a
// few megabytes).
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{256} << 20;

std::uint64_t fnv1a(std::span<const std::byte> bytes) {
  std::uint64_t hash = 0xcbf29ce484222325ull;
  for (const std::byte b : bytes) {
    hash ^= static_cast<std::uint8_t>(b);
    hash *= 0x100000001b3ull;
  }
  return hash;
}

// Little-endian fields, whatever the host's order, so that a file means one thing.
class Writer {
 public:
  explicit Writer(std::vector<std::byte>& out) : out_(out) {}
  void bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const std::byte*>(data);
    out_.insert(out_.end(), p, p + size);
  }
  void u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) out_.push_back(static_cast<std::byte>(v >> (8 * k)));
  }
  void u64(std::uint64_t v) {
    for (int k = 0; k < 8; ++k) out_.push_back(static_cast<std::byte>(v >> (8 * k)));
  }

 private:
  std::vector<std::byte>& out_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::byte> in) : in_(in) {}
  std::span<const std::byte> bytes(std::size_t size) {
    const std::span<const std::byte> part = in_.subspan(at_, size);
    at_ += size;
    return part;
  }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }

 private:
  std::uint64_t le(int size) {
    std::uint64_t v = 0;
    for (int k = 0; k < size; ++k) v |= std::uint64_t{static_cast<std::uint8_t>(in_[at_ + k])} << (8 * k);
    at_ += size;
    return v;
  }
  std::span<const std::byte> in_;
  std::size_t at_ = 0;
};

bool same_uuid(std::span<const std::byte> bytes, const std::array<std::uint8_t, VK_UUID_SIZE>& uuid) {
  return std::memcmp(bytes.data(), uuid.data(), VK_UUID_SIZE) == 0;
}

// The driver's header against the device: what vkCreatePipelineCache is given must be a
// version-one cache of this very device, or nothing.
std::string check_driver_header(std::span<const std::byte> data, const PipelineCacheIdentity& identity) {
  if (data.size() < kDriverHeaderBytes) return "the driver's data is shorter than its header";
  Reader read(data);
  const std::uint32_t header_size = read.u32();
  const std::uint32_t version = read.u32();
  const std::uint32_t vendor = read.u32();
  const std::uint32_t device = read.u32();
  if (header_size < kDriverHeaderBytes || header_size > data.size()) return "the driver's header has a wrong size";
  if (version != VK_PIPELINE_CACHE_HEADER_VERSION_ONE) return "the driver's header is not version one";
  if (vendor != identity.vendor_id || device != identity.device_id) return "the driver's data is of another device";
  if (!same_uuid(read.bytes(VK_UUID_SIZE), identity.cache_uuid)) return "the driver's data has another cache UUID";
  return {};
}

std::string hex(std::uint64_t value, int digits) {
  std::string text(static_cast<std::size_t>(digits), '0');
  for (int k = digits - 1; k >= 0; --k, value >>= 4) text[static_cast<std::size_t>(k)] = "0123456789abcdef"[value & 15];
  return text;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The whole file, or none where it is missing, unreadable or too large to be ours.
std::optional<std::vector<std::byte>> read_whole(const std::filesystem::path& file) {
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(file, error);
  if (error || size > kMaxFileBytes) return std::nullopt;
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<std::byte> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (static_cast<std::size_t>(in.gcount()) != bytes.size()) return std::nullopt;
  return bytes;
}

// The one note a process prints about a cache it cannot write.
std::atomic<bool> noted{false};

}  // namespace

PipelineCacheIdentity pipeline_cache_identity(const VkPhysicalDeviceProperties& properties,
                                              std::span<const std::uint32_t> shader) {
  PipelineCacheIdentity identity;
  identity.vendor_id = properties.vendorID;
  identity.device_id = properties.deviceID;
  identity.driver_version = properties.driverVersion;
  std::copy_n(properties.pipelineCacheUUID, VK_UUID_SIZE, identity.cache_uuid.begin());
  identity.shader_hash = fnv1a(std::as_bytes(shader));
  return identity;
}

std::optional<std::filesystem::path> pipeline_cache_folder() {
  const auto set = [](const char* name) -> const char* {
    const char* value = std::getenv(name);
    return value != nullptr && *value != '\0' ? value : nullptr;
  };
  if (const char* folder = set("PROBEDEFORM_CACHE_DIR")) return std::filesystem::path(folder);
  if (const char* xdg = set("XDG_CACHE_HOME")) return std::filesystem::path(xdg) / "probedeform";
  if (const char* home = set("HOME")) return std::filesystem::path(home) / ".cache" / "probedeform";
  return std::nullopt;
}

std::filesystem::path pipeline_cache_file(const std::filesystem::path& folder, const PipelineCacheIdentity& identity) {
  std::string uuid;
  for (const std::uint8_t b : identity.cache_uuid) uuid += hex(b, 2);
  return folder / ("pipelines-" + hex(identity.vendor_id, 4) + "-" + hex(identity.device_id, 4) + "-" +
                   hex(identity.driver_version, 8) + "-" + uuid + "-" + hex(identity.shader_hash, 16) + ".bin");
}

CachePayload check_pipeline_cache_file(std::span<const std::byte> file_bytes, const PipelineCacheIdentity& identity) {
  const auto rejected = [](std::string why) { return CachePayload{{}, std::move(why)}; };
  if (file_bytes.size() < kHeaderBytes) return rejected("shorter than its header");
  Reader read(file_bytes);
  if (std::memcmp(read.bytes(kMagic.size()).data(), kMagic.data(), kMagic.size()) != 0) {
    return rejected("not a probedeform pipeline cache");
  }
  if (read.u32() != kFormat) return rejected("another format version");
  const std::uint32_t vendor = read.u32();
  const std::uint32_t device = read.u32();
  const std::uint32_t driver = read.u32();
  if (vendor != identity.vendor_id || device != identity.device_id) return rejected("of another device");
  if (driver != identity.driver_version) return rejected("of another driver version");
  if (!same_uuid(read.bytes(VK_UUID_SIZE), identity.cache_uuid)) return rejected("of another cache UUID");
  if (read.u64() != identity.shader_hash) return rejected("of another shader");
  const std::uint64_t size = read.u64();
  const std::uint64_t checksum = read.u64();
  if (size != file_bytes.size() - kHeaderBytes) return rejected("truncated or padded");
  const std::span<const std::byte> data = file_bytes.subspan(kHeaderBytes);
  if (fnv1a(data) != checksum) return rejected("its checksum does not match");
  if (std::string why = check_driver_header(data, identity); !why.empty()) return rejected(why);
  return {data, {}};
}

std::vector<std::byte> pipeline_cache_file_bytes(std::span<const std::byte> driver_data,
                                                 const PipelineCacheIdentity& identity) {
  std::vector<std::byte> out;
  out.reserve(kHeaderBytes + driver_data.size());
  Writer write(out);
  write.bytes(kMagic.data(), kMagic.size());
  write.u32(kFormat);
  write.u32(identity.vendor_id);
  write.u32(identity.device_id);
  write.u32(identity.driver_version);
  write.bytes(identity.cache_uuid.data(), VK_UUID_SIZE);
  write.u64(identity.shader_hash);
  write.u64(driver_data.size());
  write.u64(fnv1a(driver_data));
  write.bytes(driver_data.data(), driver_data.size());
  return out;
}

PipelineCache::PipelineCache(VkDevice device, const PipelineCacheIdentity& identity,
                             const std::optional<std::filesystem::path>& folder)
    : device_(device), identity_(identity) {
  const auto start = std::chrono::steady_clock::now();
  std::optional<std::vector<std::byte>> bytes;
  CachePayload payload;
  if (folder) {
    status_.file = pipeline_cache_file(*folder, identity);
    bytes = read_whole(*status_.file);
    if (bytes) payload = check_pipeline_cache_file(*bytes, identity);
  }
  VkPipelineCacheCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO;
  info.initialDataSize = payload.data.size();
  info.pInitialData = payload.data.empty() ? nullptr : payload.data.data();
  VkResult result = vkCreatePipelineCache(device_, &info, nullptr, &cache_);
  if (result != VK_SUCCESS && !payload.data.empty()) {
    payload = {{}, "the driver refused it"};
    info.initialDataSize = 0;
    info.pInitialData = nullptr;
    result = vkCreatePipelineCache(device_, &info, nullptr, &cache_);
  }
  check(result, "vkCreatePipelineCache");
  status_.loaded = !payload.data.empty();
  status_.loaded_bytes = payload.data.size();
  status_.rejected = bytes ? payload.rejected : std::string();
  status_.load_seconds = seconds_since(start);
}

PipelineCache::~PipelineCache() {
  if (cache_ != VK_NULL_HANDLE) vkDestroyPipelineCache(device_, cache_, nullptr);
}

void PipelineCache::save() {
  if (!status_.file || !status_.note.empty()) return;
  std::vector<std::byte> data;
  for (;;) {
    std::size_t size = 0;
    check(vkGetPipelineCacheData(device_, cache_, &size, nullptr), "vkGetPipelineCacheData");
    data.resize(size);
    const VkResult result = vkGetPipelineCacheData(device_, cache_, &size, data.data());
    if (result == VK_INCOMPLETE) continue;  // grew between the calls
    check(result, "vkGetPipelineCacheData");
    data.resize(size);
    break;
  }
  const std::vector<std::byte> file = pipeline_cache_file_bytes(data, identity_);
  try {
    // What the run loaded, unchanged, needs no write (lavapipe: the header alone, every run).
    if (std::optional<std::vector<std::byte>> on_disk = read_whole(*status_.file); on_disk && *on_disk == file) return;
    std::error_code error;
    std::filesystem::create_directories(status_.file->parent_path(), error);
    write_file_atomically(*status_.file, [&](std::ostream& out) {
      out.write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
    });
    ++status_.saves;
  } catch (const std::exception& error) {
    status_.note = error.what();
    if (!noted.exchange(true)) {
      std::cerr << "probedeform: note: pipeline cache not written (" << status_.note
                << "); Vulkan pipelines compile again each run\n";
    }
  }
}

}  // namespace probedeform::gpu
