// tempomesh serve: a packaged stream (and the player's files) over HTTP.
#include "commands.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/log.h"
#include "tempomesh/serve/serve.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <csignal>
#include <cstdlib>
#include <ctime>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace tempomesh::cli {
namespace {

struct ServeArgs {
  std::string dir, player;
  ServeOptions options;
  bool json = false, quiet = false, no_player = false;
};

/// The web player's folder (index.html and dist/): TEMPOMESH_WEB_DIR, else the installed one
/// beside this program (PREFIX/bin/.. /share/tempomesh/web), else the source tree's; empty when
/// none has a built player.
std::filesystem::path find_player() {
  std::vector<std::filesystem::path> candidates;
  if (const char* env = std::getenv("TEMPOMESH_WEB_DIR"); env && *env) candidates.emplace_back(env);
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / TEMPOMESH_INSTALLED_WEB_DIR);
  candidates.emplace_back(TEMPOMESH_SOURCE_WEB_DIR);
  for (const auto& c : candidates)
    if (std::filesystem::is_regular_file(c / "index.html", ec) &&
        std::filesystem::is_regular_file(c / "dist/main.js", ec))
      return c;
  return {};
}

void run_serve(ServeArgs& args) {
  if (!std::filesystem::is_directory(args.dir)) throw Error(fmt::format("{}: not a folder", args.dir));
  if (args.quiet) set_verbosity(Verbosity::quiet);
  std::atomic<std::uint64_t> requests{0};
  std::mutex log_mutex;
  args.options.log = [&](const std::string& line) {
    ++requests;
    if (args.quiet) return;
    const std::lock_guard<std::mutex> lock(log_mutex);
    std::fprintf(stderr, "%s\n", line.c_str());
  };
  // SIGINT and SIGTERM stop the server (a watcher thread waits for them; every
  // other thread, the server's too, has them blocked).
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  if (!args.no_player) {
    args.options.fallback = args.player.empty() ? find_player() : std::filesystem::path(args.player);
    if (args.options.fallback.empty() &&
        !std::filesystem::exists(std::filesystem::path(args.dir) / "index.html"))
      warn(
          fmt::format("serve: no web player found (scripts/build_web.sh builds it; --player DIR names one): "
                      "only the files of {}",
                      args.dir));
  }
  note(fmt::format("serve: {} workers, player {}, CORS {}, cross-origin isolation {}", args.options.threads,
                   args.options.fallback.empty() ? "none" : args.options.fallback.string(),
                   args.options.cors ? "on" : "off", args.options.cross_origin_isolation ? "on" : "off"));
  PackageServer server(args.dir, args.options);
  server.bind();
  const std::string url = fmt::format("http://{}:{}/", args.options.host, server.port());
  std::fprintf(stderr, "serve: %s on %s%s (Ctrl-C stops)\n", args.dir.c_str(), url.c_str(),
               args.options.fallback.empty() ? "" : " (open it in a browser to watch)");
  std::atomic<bool> done{false};
  int signal_number = 0;
  std::thread watcher([&] {
    const timespec tick{0, 200'000'000};
    while (!done) {
      const int s = sigtimedwait(&stop_signals, nullptr, &tick);
      if (s > 0) {
        signal_number = s;
        server.stop();
        return;
      }
    }
  });
  const auto start = std::chrono::steady_clock::now();
  try {
    server.run();
  } catch (...) {
    done = true;
    watcher.join();
    throw;
  }
  done = true;
  watcher.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "serve: stopped%s after %llu requests\n",
               signal_number ? fmt::format(" by signal {}", signal_number).c_str() : "",
               static_cast<unsigned long long>(requests.load()));
  if (args.json)
    print_json({{"root", args.dir},
                {"url", url},
                {"port", server.port()},
                {"requests", requests.load()},
                {"seconds", seconds},
                {"signal", signal_number}});
}

}  // namespace

void add_serve(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "serve",
      "Serve DIR (a packaged stream, `tempomesh package`, and the player's files) over HTTP: byte\n"
      "ranges from disk, ETag/Last-Modified, nothing outside DIR; an access-log line per request on\n"
      "stderr; SIGINT or SIGTERM stops it.");
  cmd->add_option("dir", args->dir, "Folder to serve")->required();
  cmd->add_option("--host", args->options.host, "Address to listen on")->capture_default_str();
  cmd->add_option("--port", args->options.port, "Port (0: any free one, printed on stderr)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--workers", args->options.threads, "Requests served at once (the server's threads)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_flag("--cors", args->options.cors, "Access-Control-Allow-Origin: * (a player on another origin)");
  cmd->add_flag("--cross-origin-isolation", args->options.cross_origin_isolation,
                "COOP same-origin and COEP require-corp (a player's threads need them)");
  cmd->add_option("--player", args->player,
                  "The web player's folder, served behind DIR (default: TEMPOMESH_WEB_DIR, the installed "
                  "share/tempomesh/web, or the source tree's web/ once scripts/build_web.sh built it)");
  cmd->add_flag("--no-player", args->no_player, "Serve DIR alone");
  cmd->add_flag("-q,--quiet", args->quiet, "No access log and no warnings (errors and the address only)");
  cmd->add_flag("--json", args->json, "Print a JSON report on stdout when stopped (URL, requests)");
  cmd->callback([args] { run_serve(*args); });
}

}  // namespace tempomesh::cli
