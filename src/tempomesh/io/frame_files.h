// Names of the files a verb writes per frame: the frames of an output folder
// (`00012.obj`) and per-frame outputs named by one option (`map_%05d.ply`).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace tempomesh {

/// The mesh formats frames are written in.
enum class FrameFormat { obj, ply };

/// "obj" or "ply" (as a command line gives it). Throws Error naming the value otherwise.
FrameFormat parse_frame_format(std::string_view name);
/// "obj" or "ply".
const char* extension_of(FrameFormat format);

/// The file of frame `index` in a folder of frames: five digits and more
/// when needed (`00012.obj`, `123456.obj`), so that names sort as frames do.
std::string frame_file_name(std::size_t index, FrameFormat format);
/// The texture image of frame `index` in a folder of frames: `00012.png`.
std::string texture_file_name(std::size_t index);

/// The path of frame `index` of `frames` for an output named by one option:
/// a printf pattern (`map_%05d.ply`) gets the index; otherwise a sequence of
/// several frames gets `_00012` before the extension and a single frame the
/// path itself. Throws Error on a pattern that does not take one integer.
std::filesystem::path numbered_path(const std::string& path, std::size_t index, std::size_t frames);

}  // namespace tempomesh
