// VdbPointFile in a build without OpenVDB (PROBEDEFORM_WITH_OPENVDB=OFF; this file replaces
// the folder's others there): every way to open or make a .vdb file is one UnsupportedError
// naming the file, so no VdbPointFile ever exists and its other members cannot be reached.
#include "util/error.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform::vdb {

namespace {

[[noreturn]] void unavailable(std::string_view subject) {
  throw UnsupportedError(std::string(subject) + ": this build has no OpenVDB support (PROBEDEFORM_WITH_OPENVDB=OFF)");
}

[[noreturn]] void unreachable() { unavailable("vdb"); }

}  // namespace

struct VdbPointFile::Content {};

std::unique_ptr<VdbPointFile> VdbPointFile::load(const std::filesystem::path& path) { unavailable(path.string()); }
void VdbPointFile::check_header(const std::filesystem::path& path) { unavailable(path.string()); }
std::unique_ptr<VdbPointFile> VdbPointFile::load_compressed(const std::filesystem::path& path) {
  unavailable(path.string());
}
std::unique_ptr<VdbPointFile> VdbPointFile::from_points(const io::PointFile&, std::string_view source_name,
                                                        std::optional<double>, PositionCodec) {
  unavailable(source_name);
}

VdbPointFile::VdbPointFile(std::unique_ptr<Content> content) : content_(std::move(content)) {}
VdbPointFile::VdbPointFile(const VdbPointFile& other) : io::PointFile(other) { unreachable(); }
VdbPointFile::~VdbPointFile() = default;

void VdbPointFile::decompress() { unreachable(); }
io::FileFormat VdbPointFile::format() const { return io::FileFormat::Vdb; }
std::size_t VdbPointFile::point_count() const { unreachable(); }
std::vector<io::AttributeInfo> VdbPointFile::attributes() const { unreachable(); }
std::vector<double> VdbPointFile::read_scalar(std::string_view) const { unreachable(); }
void VdbPointFile::write_scalar(std::string_view, std::span<const double>) { unreachable(); }
std::vector<double> VdbPointFile::read_vec3(const std::array<std::string, 3>&) const { unreachable(); }
void VdbPointFile::write_vec3(const std::array<std::string, 3>&, std::span<const double>) { unreachable(); }
void VdbPointFile::write_positions(HugePageVector<double>&&) { unreachable(); }
void VdbPointFile::read_scalar_range(std::string_view, std::size_t, std::span<double>) const { unreachable(); }
void VdbPointFile::write_scalar_range(std::string_view, std::size_t, std::span<const double>) { unreachable(); }
void VdbPointFile::read_vec3_range(const std::array<std::string, 3>&, std::size_t, std::span<double>) const {
  unreachable();
}
void VdbPointFile::write_vec3_range(const std::array<std::string, 3>&, std::size_t, std::span<const double>) {
  unreachable();
}
void VdbPointFile::save(const std::filesystem::path& path) const { unavailable(path.string()); }
std::vector<std::string> VdbPointFile::add_float_attribute(const std::string&, std::size_t) { unreachable(); }
std::string VdbPointFile::describe() const { unreachable(); }
std::vector<std::string> VdbPointFile::extra_content() const { unreachable(); }
std::unique_ptr<io::PointFile> VdbPointFile::clone() const { unreachable(); }
std::vector<GridSummary> VdbPointFile::grids() const { unreachable(); }
void VdbPointFile::set_position_codec(PositionCodec) { unreachable(); }
std::vector<std::string> VdbPointFile::unconvertible_attributes() const { unreachable(); }
void VdbPointFile::move_points(std::span<const double>, const std::function<void()>&) { unreachable(); }

}  // namespace probedeform::vdb
