// tempomesh: 4D volumetric video toolkit, command-line front end.
#include "commands.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/version.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

namespace {

int run(int argc, char** argv) {
  // Interrupted runs remove their unfinished outputs and exit 128 + signal.
  tempomesh::install_signal_cleanup();
  CLI::App app{"tempomesh: temporally consistent, compressed 4D volumetric video"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("tempomesh ") + tempomesh::kVersion);
  tempomesh::cli::add_decode(app);
  tempomesh::cli::add_encode(app);
  tempomesh::cli::add_package(app);
  tempomesh::cli::add_serve(app);
  tempomesh::cli::add_eval(app);
  tempomesh::cli::add_info(app);
  tempomesh::cli::add_remesh(app);
  tempomesh::cli::add_sample(app);
  tempomesh::cli::add_track(app);
  // Every number option must be finite: NaN slips past range checks (NaN < 0
  // is false) and "1e999" reads as infinity.
  const CLI::Validator finite(
      [](std::string& value) {
        char* end = nullptr;
        const double x = std::strtod(value.c_str(), &end);
        const bool whole = end != value.c_str() && *end == '\0';
        return whole && !std::isfinite(x) ? std::string("must be a finite number") : std::string();
      },
      "FINITE", "finite");
  for (CLI::App* verb : app.get_subcommands([](CLI::App*) { return true; })) {
    for (CLI::Option* option : verb->get_options())
      if (option->get_type_name().starts_with("FLOAT")) option->check(finite);
    verb->add_option_function<std::size_t>(
            "--threads", [](const std::size_t& n) { tempomesh::set_thread_count(n); },
            "Threads to use (default: TEMPOMESH_THREADS, else the CPUs this process may run on)")
        ->check(CLI::Range(std::size_t{1}, std::size_t{1024}));
  }
  if (const char* env = std::getenv("TEMPOMESH_THREADS")) {
    char* end = nullptr;
    const unsigned long n = std::strtoul(env, &end, 10);
    if (end == env || *end != '\0' || n == 0 || n > 1024) {
      std::fprintf(stderr,
                   "tempomesh: error: TEMPOMESH_THREADS=%s: expected a number of threads, 1 to 1024\n", env);
      return 1;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error, and CLI11's own exit code.
    std::fprintf(stderr, "tempomesh: error: %s (see --help)\n", e.what());
    return e.get_exit_code() != 0 ? e.get_exit_code() : 1;
  } catch (const tempomesh::Error& e) {
    std::fprintf(stderr, "tempomesh: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tempomesh: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (...) {  // only if reporting an error failed in turn
    std::fputs("tempomesh: internal error\n", stderr);
    return 2;
  }
}
