#include "tempomesh/io/frame_files.h"

#include "tempomesh/core/error.h"

#include <fmt/format.h>
#include <fmt/printf.h>

namespace tempomesh {

FrameFormat parse_frame_format(std::string_view name) {
  if (name == "obj") return FrameFormat::obj;
  if (name == "ply") return FrameFormat::ply;
  throw Error(fmt::format("unknown frame format '{}' (expected obj or ply)", name));
}

const char* extension_of(FrameFormat format) { return format == FrameFormat::obj ? "obj" : "ply"; }

std::string frame_file_name(std::size_t index, FrameFormat format) {
  return fmt::format("{:05d}.{}", index, extension_of(format));
}

std::filesystem::path numbered_path(const std::string& path, std::size_t index, std::size_t frames) {
  if (path.find('%') != std::string::npos) {
    try {
      return fmt::sprintf(path, static_cast<int>(index));
    } catch (const fmt::format_error& e) {
      throw Error(fmt::format("{}: not a pattern for one frame number ({})", path, e.what()));
    }
  }
  if (frames == 1) return path;
  const std::filesystem::path p(path);
  return p.parent_path() / fmt::format("{}_{:05d}{}", p.stem().string(), index, p.extension().string());
}

}  // namespace tempomesh
