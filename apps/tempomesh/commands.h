// The verbs of the tempomesh command line; each registers its subcommand.
#pragma once

#include <CLI/CLI.hpp>

namespace tempomesh::cli {

void add_eval(CLI::App& app);
void add_info(CLI::App& app);
void add_remesh(CLI::App& app);
void add_sample(CLI::App& app);
void add_track(CLI::App& app);

}  // namespace tempomesh::cli
