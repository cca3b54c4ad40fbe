// Runs the tempomesh command line from a test: exit code, stdout, stderr.
#pragma once

#include "support/shapes.h"

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

namespace tempomesh::test {

struct CliResult {
  int code = -1;    ///< exit status; -1 when killed by a signal (a crash, or the time limit)
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// Runs the shell command `cmd`: its stdout and exit status (-1 when killed by
/// a signal, or by `timeout -s KILL`, whose own status is 137).
inline CliResult run_shell(const std::string& cmd) {
  CliResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) && WEXITSTATUS(status) != 137 ? WEXITSTATUS(status) : -1;
  return r;
}

/// Runs `tempomesh ARGS` with stdin from /dev/null (not a terminal), killed
/// after `seconds`; stderr goes through a file in `dir`.
inline CliResult run_cli(const std::string& args, const TempDir& dir, int seconds = 300) {
  const auto err_path = dir / "stderr.txt";
  const std::string cmd = "timeout -s KILL " + std::to_string(seconds) + " " + std::string(TEMPOMESH_CLI) +
                          " " + args + " 2>" + err_path.string() + " </dev/null";
  CliResult r = run_shell(cmd);
  std::ifstream in(err_path);
  r.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return r;
}

}  // namespace tempomesh::test
