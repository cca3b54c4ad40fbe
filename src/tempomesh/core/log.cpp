#include "tempomesh/core/log.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <set>

namespace tempomesh {
namespace {

std::atomic<Verbosity> g_verbosity{Verbosity::normal};
std::mutex g_once;
std::set<std::string> g_warned;  // warn_once's keys

void line(const char* prefix, const std::string& text) {
  const std::lock_guard<std::mutex> lock(stderr_mutex());
  // On a terminal a progress bar may hold the line: erase it (the bar redraws itself).
  if (isatty(STDERR_FILENO) == 1) std::fputs("\r\033[K", stderr);
  std::fprintf(stderr, "%s%s\n", prefix, text.c_str());
  std::fflush(stderr);
}

}  // namespace

std::mutex& stderr_mutex() {
  static std::mutex m;
  return m;
}

void set_verbosity(Verbosity v) { g_verbosity.store(v); }

Verbosity verbosity() { return g_verbosity.load(); }

void warn(const std::string& text) {
  if (verbosity() != Verbosity::quiet) line("tempomesh: warning: ", text);
}

void warn_once(const std::string& key, const std::string& text) {
  {
    const std::lock_guard<std::mutex> lock(g_once);
    // Bounded: past 4096 kinds of warning, the rest are taken as said.
    if (g_warned.size() >= 4096 || !g_warned.insert(key).second) return;
  }
  warn(text);
}

void note(const std::string& text) {
  if (verbosity() == Verbosity::verbose) line("tempomesh: ", text);
}

}  // namespace tempomesh
