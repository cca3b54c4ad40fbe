// The verbs of the tempomesh command line; each registers its subcommand.
#pragma once

#include "tempomesh/io/frame_files.h"
#include "tempomesh/track/track.h"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <vector>

namespace tempomesh::cli {

void add_eval(CLI::App& app);
void add_info(CLI::App& app);
void add_remesh(CLI::App& app);
void add_sample(CLI::App& app);
void add_track(CLI::App& app);
void add_encode(CLI::App& app);
void add_decode(CLI::App& app);

/// The key-frame rules and the remeshing ratio (track and encode).
void add_track_options(CLI::App* cmd, TrackOptions& options);

/// The value of a --format option; a bad one is an error naming the option.
FrameFormat parse_format_option(const std::string& value);

/// Files a run wrote in a folder; removed again (with the folder, if the run
/// made it) unless `keep()` is called, so that a failed run leaves nothing behind.
class Written {
 public:
  explicit Written(std::filesystem::path folder);
  Written(const Written&) = delete;
  Written& operator=(const Written&) = delete;
  ~Written();
  void add(std::filesystem::path f) { files_.push_back(std::move(f)); }
  void keep() { kept_ = true; }

 private:
  std::filesystem::path folder_;
  std::vector<std::filesystem::path> files_;
  bool created_ = false, kept_ = false;
};

}  // namespace tempomesh::cli
