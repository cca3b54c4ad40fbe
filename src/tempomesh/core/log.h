// What a run says on stderr besides its errors: warnings and, with -v, notes.
// The command line sets the verbosity once (`-q`, `-v`); the library's stages
// report through these so that `-q` silences them all.
#pragma once

#include <mutex>
#include <string>

namespace tempomesh {

enum class Verbosity {
  quiet,    ///< Errors only: no progress bar, no warnings (reports keep them).
  normal,   ///< Progress bars (on a terminal) and warnings.
  verbose,  ///< Also a note per step (per frame) of long work.
};

/// Sets the process's verbosity (default normal). Not thread-safe: set it before work starts.
void set_verbosity(Verbosity v);
[[nodiscard]] Verbosity verbosity();

/// "tempomesh: warning: TEXT" on stderr unless quiet.
void warn(const std::string& text);
/// `warn(text)` the first time it is called with `key` in this process, nothing
/// after (a reader's warning about one frame of a sequence would repeat for every frame).
void warn_once(const std::string& key, const std::string& text);
/// The lock every line on stderr is written under (a progress bar's redraw too), so that lines
/// from several threads do not interleave.
std::mutex& stderr_mutex();
/// "tempomesh: TEXT" on stderr when verbose. Safe to call from several threads
/// (lines are written whole); erases a progress bar's line first on a terminal.
void note(const std::string& text);

}  // namespace tempomesh
