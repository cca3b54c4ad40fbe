// tempomesh concat: join streams encoded apart (chunks of one input) into one, or packages made
// apart into one, without decoding or coding anything again (codec/concat.h,
// package/package_concat.h).
#include "commands.h"

#include "tempomesh/codec/concat.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/package/package_concat.h"
#include "tempomesh/pipeline/report.h"

#include <fmt/format.h>

#include <algorithm>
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

/// "input frames 100-199 of 400" of joined chunks; warns when they do not cover their whole input.
std::string covered(const ChunkInfo& chunk, std::size_t frames) {
  const std::uint64_t last = chunk.last_input_frame(static_cast<std::uint32_t>(frames));
  if (chunk.first >= chunk.step || last + chunk.step < chunk.input_frames)
    warn(fmt::format("concat: the input has {} frames: the joined chunks do not cover all of them",
                     chunk.input_frames));
  return fmt::format("input frames {}-{}{} of {}", chunk.first, last,
                     chunk.step > 1 ? fmt::format(" every {}", chunk.step) : "", chunk.input_frames);
}

/// Whether `input` names a package (its folder or its manifest) rather than a stream.
bool is_package_input(const std::string& input) {
  const std::filesystem::path p(input);
  return std::filesystem::is_directory(p) || p.extension() == ".json";
}

void run_concat(const ConcatArgs& args) {
  const auto packages = std::count_if(args.inputs.begin(), args.inputs.end(), is_package_input);
  const bool join_packages = static_cast<std::size_t>(packages) == args.inputs.size();
  if (packages > 0 && !join_packages)
    throw Error(fmt::format("{}: a package among streams (join streams with streams, packages with packages)",
                            *std::find_if(args.inputs.begin(), args.inputs.end(), is_package_input)));
  const std::filesystem::path out(args.output);
  RunInputs inputs;
  for (const std::string& in : args.inputs)
    inputs.files.push_back(join_packages ? manifest_path(in) : std::filesystem::path(in));
  if (join_packages && std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw Error(
        fmt::format("{}: not a folder (the inputs are packages: the output is one too)", args.output));
  if (!join_packages) check_output_parent(out);
  // The files a package join may replace: as a package of the first input's renditions.
  check_outputs(join_packages ? package_files(out, read_manifest(inputs.files.front()).renditions.size())
                              : std::vector<std::filesystem::path>{out},
                inputs, args.overwrite);
  std::optional<ProgressBar> bar;  // made once the files or segments are counted
  const auto progress = [&](std::size_t done, std::size_t total) {
    if (!bar) bar.emplace("concat", total);
    bar->update(done);
  };
  nlohmann::json j;
  std::string text;
  if (join_packages) {
    const PackageConcatResult r = concat_packages(inputs.files, out, {progress});
    const PackageManifest& m = r.manifest;
    j = concat_json(r);
    j["manifest"] = (out / kManifestName).string();
    text = fmt::format("{} packages -> {}: {} frames ({}), {} groups, {} renditions, {} files, {} bytes\n",
                       r.parts.size(), args.output, m.frames, covered(*m.chunk, m.frames), m.groups.size(),
                       m.renditions.size(), r.files.size(), r.bytes);
  } else {
    const ConcatResult r = concat_streams(inputs.files, out, {progress});
    j = concat_json(r);
    text =
        fmt::format("{} streams -> {}: {} frames ({}), {} segments, {} bytes\n", r.parts.size(), args.output,
                    r.info.frames, covered(*r.info.chunk, r.info.frames), r.info.segments, r.bytes);
  }
  if (bar) bar->finish();
  j["output"] = args.output;
  if (args.json) return print_json(j);
  print_text(text);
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
