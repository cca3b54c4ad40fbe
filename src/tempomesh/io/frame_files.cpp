#include "tempomesh/io/frame_files.h"

#include "tempomesh/core/error.h"

#include <fmt/format.h>

#include <cctype>
#include <string_view>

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

std::string texture_file_name(std::size_t index) { return fmt::format("{:05d}.png", index); }

std::filesystem::path numbered_path(const std::string& path, std::size_t index, std::size_t frames) {
  if (path.find('%') != std::string::npos) {
    // Exactly one integer conversion (%d, %05d, %i, %u with flags and width)
    // and %% for a percent sign; anything else (%s, %n, two numbers) is refused
    // before it reaches a formatter.
    std::string out;
    int conversions = 0;
    for (std::size_t i = 0; i < path.size(); ++i) {
      if (path[i] != '%') {
        out += path[i];
        continue;
      }
      if (i + 1 < path.size() && path[i + 1] == '%') {
        out += '%';
        ++i;
        continue;
      }
      std::size_t j = i + 1;
      bool zero = false, left = false;
      while (j < path.size() && std::string_view("0-+ #").find(path[j]) != std::string_view::npos) {
        zero |= path[j] == '0';
        left |= path[j++] == '-';
      }
      std::size_t width = 0;
      while (j < path.size() && std::isdigit(static_cast<unsigned char>(path[j])) && width < 100)
        width = width * 10 + static_cast<std::size_t>(path[j++] - '0');
      if (j >= path.size() || (path[j] != 'd' && path[j] != 'i' && path[j] != 'u') || width >= 100 ||
          ++conversions > 1)
        throw Error(fmt::format("{}: not a pattern for one frame number (expected one %d, %05d, ...)", path));
      std::string number = std::to_string(index);
      if (number.size() < width) {
        if (left)
          number.append(width - number.size(), ' ');
        else
          number.insert(0, width - number.size(), zero ? '0' : ' ');
      }
      out += number;
      i = j;
    }
    return out;
  }
  if (frames == 1) return path;
  const std::filesystem::path p(path);
  return p.parent_path() / fmt::format("{}_{:05d}{}", p.stem().string(), index, p.extension().string());
}

}  // namespace tempomesh
