// tempomesh: 4D volumetric video toolkit, command-line front end.
#include "commands.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/version.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

namespace {

// The exit codes the README documents (signals: 128 + the signal, core/files.h).
constexpr int kExitError = 1;     // bad input, a failed run: one line on stderr
constexpr int kExitUsage = 2;     // a bad command line: unknown option, bad value
constexpr int kExitInternal = 3;  // a bug

int run(int argc, char** argv) {
  // Interrupted runs remove their unfinished outputs and exit 128 + signal.
  tempomesh::install_signal_cleanup();
  CLI::App app{"tempomesh: temporally consistent, compressed 4D volumetric video"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("tempomesh ") + tempomesh::kVersion);
  tempomesh::cli::add_decode(app);
  tempomesh::cli::add_export(app);
  tempomesh::cli::add_encode(app);
  tempomesh::cli::add_concat(app);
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
    // -q and -v on every verb (serve's -q also stops its access log).
    CLI::Option* verbose = verb->add_flag_function(
        "-v,--verbose",
        [](std::int64_t n) {
          if (n > 0) tempomesh::set_verbosity(tempomesh::Verbosity::verbose);
        },
        "Also a line on stderr per step of the work (per frame)");
    if (verb->get_name() == "serve")
      verb->get_option("--quiet")->excludes(verbose);  // serve's own -q: no access log either
    else
      verb->add_flag_function(
              "-q,--quiet",
              [](std::int64_t n) {
                if (n > 0) tempomesh::set_verbosity(tempomesh::Verbosity::quiet);
              },
              "Nothing on stderr but errors: no progress bar, no warnings")
          ->excludes(verbose);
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
      return kExitUsage;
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
    // One line, like every other error; a bad command line is exit 2 whatever CLI11 calls it
    // (its own codes are 105-109), as argparse and click do.
    std::fprintf(stderr, "tempomesh: error: %s (see --help)\n", e.what());
    return kExitUsage;
  } catch (const tempomesh::UsageError& e) {
    std::fprintf(stderr, "tempomesh: error: %s (see --help)\n", e.what());
    return kExitUsage;
  } catch (const tempomesh::Error& e) {
    std::fprintf(stderr, "tempomesh: error: %s\n", e.what());
    return kExitError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tempomesh: internal error: %s\n", e.what());
    return kExitInternal;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (...) {  // only if reporting an error failed in turn
    std::fputs("tempomesh: internal error\n", stderr);
    return kExitInternal;
  }
}
