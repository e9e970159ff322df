// The Vulkan device list (src/gpu/device_list.hpp) and how GpuDeformer::create chooses
// from it (GpuOptions::device). These need no GPU: "no loader", "no device" and "no usable
// device" are answers to check too (after vk-bootstrap).
#include "gpu/device_list.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <iterator>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>

#include <gtest/gtest.h>

#include "gpu/gpu_deformer.hpp"

namespace probedeform {
namespace {

bool validation_requested() {
  const char* value = std::getenv("PROBEDEFORM_TEST_VALIDATION");
  return value != nullptr && std::string_view(value) == "1";
}

// GpuOptions choosing `device` (none: the preferred one), with validation if requested.
gpu::GpuOptions options_for(std::optional<std::string> device) {
  gpu::GpuOptions options;
  options.device = std::move(device);
  options.validation = validation_requested();
  return options;
}

// The device list's preference: discrete, integrated, virtual, CPU, other.
int preference_rank(const std::string& type) {
  static const std::string_view kOrder[] = {"discrete GPU", "integrated GPU", "virtual GPU", "CPU", "other"};
  const auto* found = std::find(std::begin(kOrder), std::end(kOrder), type);
  return static_cast<int>(found - std::begin(kOrder));
}

const gpu::DeviceReport* first_usable(const gpu::DeviceList& list) {
  for (const gpu::DeviceReport& d : list.devices) {
    if (d.usable) return &d;
  }
  return nullptr;
}

std::string upper_case(std::string text) {
  for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}

// No loader or no instance is an answer with a reason, never an exception, and then there
// are no devices to report.
TEST(DeviceList, NeverThrows) {
  gpu::DeviceList list;
  EXPECT_NO_THROW(list = gpu::list_devices());
  if (!list.error.empty()) {
    EXPECT_TRUE(list.devices.empty()) << list.error;
  }
}

// The list is in preference order: every usable device before every unusable one, and the
// usable ones discrete first, CPU devices (lavapipe) last.
TEST(DeviceList, UsableDevicesComeFirstInPreferenceOrder) {
  const gpu::DeviceList list = gpu::list_devices();
  bool seen_unusable = false;
  int last_rank = 0;
  for (const gpu::DeviceReport& d : list.devices) {
    if (!d.usable) {
      seen_unusable = true;
      continue;
    }
    EXPECT_FALSE(seen_unusable) << d.name << " is usable but listed after an unusable device";
    EXPECT_GE(preference_rank(d.type), last_rank) << d.name << " (" << d.type << ")";
    last_rank = preference_rank(d.type);
  }
}

// Each device says what it is, and a passed-over one why; --device INDEX on a passed-over
// device fails with a reason too.
TEST(DeviceList, EveryDeviceIsDescribedAndEveryPassedOverOneSaysWhy) {
  const gpu::DeviceList list = gpu::list_devices();
  for (const gpu::DeviceReport& d : list.devices) {
    EXPECT_FALSE(d.name.empty()) << "device " << d.index;
    EXPECT_LT(preference_rank(d.type), 5) << d.name << ": type '" << d.type << "'";
    if (d.usable) {
      EXPECT_TRUE(d.reason.empty()) << d.name << ": " << d.reason;
    } else {
      EXPECT_FALSE(d.reason.empty()) << d.name << " is passed over without a reason";
      auto created = gpu::GpuDeformer::create(options_for(std::to_string(d.index)));
      EXPECT_FALSE(created) << d.name << " was passed over, yet --device " << d.index << " made it";
      if (!created) {
        EXPECT_FALSE(created.reason().empty()) << d.name;
      }
    }
  }
}

// Indices are the loader's enumeration indices: one device each.
TEST(DeviceList, IndicesAreUnique) {
  const gpu::DeviceList list = gpu::list_devices();
  std::set<std::uint32_t> indices;
  for (const gpu::DeviceReport& d : list.devices) {
    EXPECT_TRUE(indices.insert(d.index).second) << "index " << d.index << " twice";
  }
}

// The default is the list's first usable device; with none usable, creation fails and says
// why.
TEST(GpuDeformerCreate, DefaultIsTheFirstUsableDevice) {
  const gpu::DeviceList list = gpu::list_devices();
  const gpu::DeviceReport* usable = first_usable(list);
  auto created = gpu::GpuDeformer::create(options_for(std::nullopt));
  if (usable == nullptr) {
    ASSERT_FALSE(created) << "created with no usable device listed";
    EXPECT_FALSE(created.reason().empty());
  } else {
    ASSERT_TRUE(created) << created.reason();
    EXPECT_EQ(created.value().device_name(), usable->name);
    EXPECT_GT(created.value().chunk_points(), 0u);
  }
}

// A name no device has matches nothing, and the reason names what was asked for (where
// there is a Vulkan instance to ask; without one, that is the reason).
TEST(GpuDeformerCreate, UnknownDeviceNameFailsNamingIt) {
  const gpu::DeviceList list = gpu::list_devices();
  auto created = gpu::GpuDeformer::create(options_for("no-such-device"));
  ASSERT_FALSE(created) << "made " << created.value().device_name();
  EXPECT_FALSE(created.reason().empty());
  if (list.error.empty()) {
    EXPECT_NE(created.reason().find("no-such-device"), std::string::npos)
        << "the reason does not name the device: " << created.reason();
  }
}

// Index 999 is past the end of any machine's list.
TEST(GpuDeformerCreate, IndexOutOfRangeFails) {
  ASSERT_LT(gpu::list_devices().devices.size(), 999u);
  auto created = gpu::GpuDeformer::create(options_for("999"));
  ASSERT_FALSE(created) << "made " << created.value().device_name();
  EXPECT_FALSE(created.reason().empty());
}

// --device INDEX takes the loader's index of a usable device, and that device is used;
// --device NAME matches its name case-insensitively.
TEST(GpuDeformerCreate, IndexOrNameOfTheFirstUsableDeviceSelectsIt) {
  const gpu::DeviceList list = gpu::list_devices();
  const gpu::DeviceReport* usable = first_usable(list);
  if (usable == nullptr) {
    GTEST_SKIP() << "no Vulkan device: " << (list.error.empty() ? "none usable" : list.error);
  }
  auto by_index = gpu::GpuDeformer::create(options_for(std::to_string(usable->index)));
  ASSERT_TRUE(by_index) << "--device " << usable->index << ": " << by_index.reason();
  EXPECT_EQ(by_index.value().device_name(), usable->name);
  auto by_name = gpu::GpuDeformer::create(options_for(upper_case(usable->name)));
  ASSERT_TRUE(by_name) << "--device '" << upper_case(usable->name) << "': " << by_name.reason();
  EXPECT_EQ(by_name.value().device_name(), usable->name);
}

}  // namespace
}  // namespace probedeform
