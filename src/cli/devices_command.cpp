#include "cli/devices_command.hpp"

#include <nlohmann/json.hpp>

#include "gpu/device_list.hpp"

namespace probedeform {

int run_devices(bool json, std::ostream& out) {
  const gpu::DeviceList list = gpu::list_devices();
  // The deformer takes the first usable device unless --device says otherwise.
  const bool have_default = !list.devices.empty() && list.devices.front().usable;
  if (json) {
    nlohmann::json devices = nlohmann::json::array();
    for (std::size_t i = 0; i < list.devices.size(); ++i) {
      const gpu::DeviceReport& d = list.devices[i];
      devices.push_back({{"index", d.index},
                         {"name", d.name},
                         {"type", d.type},
                         {"api_version", d.api_version},
                         {"driver", d.driver},
                         {"usable", d.usable},
                         {"default", have_default && i == 0},
                         {"reason", d.reason}});
    }
    nlohmann::json report = {{"devices", devices}};
    if (!list.error.empty()) report["error"] = list.error;
    out << report.dump(2) << '\n';
    return 0;
  }
  if (!list.error.empty()) {
    out << "no Vulkan: " << list.error << '\n';
    return 0;
  }
  if (list.devices.empty()) out << "no Vulkan devices\n";
  for (std::size_t i = 0; i < list.devices.size(); ++i) {
    const gpu::DeviceReport& d = list.devices[i];
    out << d.index << ": " << d.name << " (" << d.type << ", Vulkan " << d.api_version;
    if (!d.driver.empty()) out << ", " << d.driver;
    out << ")";
    if (have_default && i == 0) out << " [default]";
    if (!d.usable) out << " passed over: " << d.reason;
    out << '\n';
  }
  return 0;
}

}  // namespace probedeform
