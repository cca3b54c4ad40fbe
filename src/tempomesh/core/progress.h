// A progress bar on stderr, drawn only when stderr is a terminal.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace tempomesh {

/// Draws `label [#####.....] done/total  eta` on stderr while work runs.
/// Silent when stderr is not a terminal (pipes, CI logs), when disabled, or
/// when the verbosity is quiet (core/log.h).
class ProgressBar {
 public:
  ProgressBar(std::string label, std::size_t total, bool enabled = true);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Marks `done` of `total` steps finished; redraws at most 10 times a second.
  void update(std::size_t done);
  /// Erases the bar.
  void finish();

 private:
  std::string label_;
  std::size_t total_;
  bool active_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace tempomesh
