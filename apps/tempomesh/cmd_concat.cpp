// tempomesh concat: join streams encoded apart (chunks of one input) into one,
// or packages made apart into one, without decoding or coding anything again
// (codec/concat.h, package/package_concat.h).
#include "commands.h"

#include "tempomesh/codec/concat.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/package/package_concat.h"
#include "tempomesh/pipeline/report.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

namespace tempomesh::cli {
namespace {

struct ConcatArgs {
  std::vector<std::string> inputs;
  std::string output;
  bool json = false;
  OverwritePolicy overwrite;
};

/// Warns when joined chunks do not cover their whole input.
void warn_uncovered(const ChunkInfo& chunk, std::uint64_t last) {
  if (chunk.first >= chunk.step || last + chunk.step < chunk.input_frames)
    warn(fmt::format("concat: the input has {} frames: the joined chunks do not cover all of them",
                     chunk.input_frames));
}

std::string input_frames_text(const ChunkInfo& chunk, std::uint64_t last) {
  return fmt::format("input frames {}-{}{} of {}", chunk.first, last,
                     chunk.step > 1 ? fmt::format(" every {}", chunk.step) : "", chunk.input_frames);
}

/// Whether `input` names a package (its folder or its manifest) rather than a stream.
bool is_package(const std::string& input) {
  const std::filesystem::path p(input);
  return std::filesystem::is_directory(p) || p.extension() == ".json";
}

void run_package_concat(const ConcatArgs& args) {
  const std::filesystem::path out(args.output);
  if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw Error(
        fmt::format("{}: not a folder (the inputs are packages: the output is one too)", args.output));
  RunInputs inputs;
  for (const std::string& in : args.inputs) inputs.files.push_back(manifest_path(in));
  // The files the join may replace: as a package of the first input's renditions.
  const PackageManifest first = read_manifest(inputs.files.front());
  check_outputs(package_files(out, first.renditions.size()), inputs, args.overwrite);
  std::optional<ProgressBar> bar;  // made once the files are counted
  PackageConcatOptions options;
  options.on_file = [&](std::size_t done, std::size_t total) {
    if (!bar) bar.emplace("concat", total);
    bar->update(done);
  };
  const PackageConcatResult result = concat_packages(inputs.files, out, options);
  if (bar) bar->finish();
  const PackageManifest& m = result.manifest;
  const ChunkInfo& chunk = *m.chunk;
  const std::uint64_t last = chunk.last_input_frame(static_cast<std::uint32_t>(m.frames));
  if (args.json) {
    nlohmann::json j = concat_json(result);
    j.update({{"output", args.output}, {"manifest", (out / kManifestName).string()}});
    return print_json(j);
  }
  std::printf("%s",
              fmt::format("{} packages -> {}: {} frames ({}), {} groups, {} renditions, {} files, {} bytes\n",
                          result.parts.size(), args.output, m.frames, input_frames_text(chunk, last),
                          m.groups.size(), m.renditions.size(), result.files.size(), result.bytes)
                  .c_str());
  warn_uncovered(chunk, last);
}

void run_concat(const ConcatArgs& args) {
  const std::size_t packages =
      static_cast<std::size_t>(std::count_if(args.inputs.begin(), args.inputs.end(), is_package));
  if (packages == args.inputs.size()) return run_package_concat(args);
  if (packages > 0)
    throw Error(fmt::format("{}: a package among streams (join streams with streams, packages with packages)",
                            *std::find_if(args.inputs.begin(), args.inputs.end(), is_package)));
  const std::filesystem::path out(args.output);
  check_output_parent(out);
  RunInputs inputs;
  for (const std::string& in : args.inputs) inputs.files.emplace_back(in);
  check_outputs({out}, inputs, args.overwrite);
  std::optional<ProgressBar> bar;  // made once the segments are counted
  ConcatOptions options;
  options.on_segment = [&](std::size_t done, std::size_t total) {
    if (!bar) bar.emplace("concat", total);
    bar->update(done);
  };
  const ConcatResult result = concat_streams(inputs.files, out, options);
  if (bar) bar->finish();
  const StreamInfo& info = result.info;
  const ChunkInfo& chunk = *info.chunk;
  const std::uint64_t last = chunk.last_input_frame(info.frames);
  if (args.json) {
    nlohmann::json j = concat_json(result);
    j["output"] = args.output;
    return print_json(j);
  }
  std::printf(
      "%s", fmt::format("{} streams -> {}: {} frames ({}), {} segments, {} bytes\n", result.parts.size(),
                        args.output, info.frames, input_frames_text(chunk, last), info.segments, result.bytes)
                .c_str());
  warn_uncovered(chunk, last);
}

}  // namespace

void add_concat(CLI::App& app) {
  auto args = std::make_shared<ConcatArgs>();
  CLI::App* cmd = app.add_subcommand(
      "concat",
      "Join streams encoded apart from one input (tempomesh encode --frames A-B, one chunk per task)\n"
      "into one stream, in the order given: segments are copied byte for byte, only their headers\n"
      "are renumbered. Chunks must follow each other in the input (no gap, no overlap) and agree\n"
      "on fps, tolerance, units and texture track. Packages (tempomesh package --frames A-B: their\n"
      "folders or manifests) join the same way into a package: files copied, the manifest anew.");
  cmd->add_option("inputs", args->inputs, "The chunks (.tmv), or the packages (folders), in input order")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("-o,--output", args->output, "The joined stream (.tmv), or package (a folder)")->required();
  cmd->add_flag("--json", args->json,
                "Print the joined stream's (package's) frames, segments (groups) and parts as JSON");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_concat(*args); });
}

}  // namespace tempomesh::cli
