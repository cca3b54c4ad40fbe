// Pieces the verbs share: the tracking options, and the files a run wrote.
#include "commands.h"

#include "tempomesh/core/error.h"

#include <fmt/format.h>

namespace tempomesh::cli {

void add_track_options(CLI::App* cmd, TrackOptions& o) {
  cmd->add_option("--key-interval", o.key_interval, "New key frame after this many frames")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option(
         "--key-distance", o.key_distance,
         "New key frame when the six extreme points moved this far in sum (0: 20 cm in the sequence's units)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--key-face-delta", o.key_face_delta, "New key frame when the face count changed by more")
      ->capture_default_str();
  cmd->add_option("--max-error", o.max_error,
                  "New key frame when the deformed key's mean distance to the frame exceeds this, or too "
                  "many of its vertices are farther (0: 0.2 % of the diagonal or 0.2 mean edges)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-error-share", o.max_error_share,
                  "... too many: more than this share of the vertices (1: only the mean counts)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--target-ratio", o.remesh.target_ratio,
                  "Key frames are remeshed to this fraction of their vertices")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 100.0));
}

FrameFormat parse_format_option(const std::string& value) {
  try {
    return parse_frame_format(value);
  } catch (const Error&) {
    throw Error(fmt::format("--format {}: expected obj or ply", value));
  }
}

Written::Written(std::filesystem::path folder) : folder_(std::move(folder)) {
  std::error_code ec;
  created_ = !std::filesystem::exists(folder_, ec);
  std::filesystem::create_directories(folder_, ec);
  if (ec) throw Error(fmt::format("{}: cannot create the output folder: {}", folder_.string(), ec.message()));
}

Written::~Written() {
  if (kept_) return;
  std::error_code ec;
  for (const auto& f : files_) std::filesystem::remove(f, ec);
  if (created_) std::filesystem::remove(folder_, ec);
}

}  // namespace tempomesh::cli
