// The position codecs' names, which a build without OpenVDB still parses (--position-codec).
#include "vdb/vdb_point_file.hpp"

namespace probedeform::vdb {

std::optional<PositionCodec> parse_position_codec(std::string_view name) {
  if (name == "null") return PositionCodec::Null;
  if (name == "fxpt16") return PositionCodec::Fixed16;
  if (name == "fxpt8") return PositionCodec::Fixed8;
  if (name == "trnc") return PositionCodec::Truncate;
  return std::nullopt;
}

std::string_view position_codec_name(PositionCodec codec) {
  switch (codec) {
    case PositionCodec::Null:
      return "null";
    case PositionCodec::Fixed16:
      return "fxpt16";
    case PositionCodec::Fixed8:
      return "fxpt8";
    case PositionCodec::Truncate:
      break;
  }
  return "trnc";
}

}  // namespace probedeform::vdb
