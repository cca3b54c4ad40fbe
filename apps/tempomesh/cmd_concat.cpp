// tempomesh concat: join streams encoded apart (chunks of one input) into one,
// without decoding or coding anything again (codec/concat.h).
#include "commands.h"

#include "tempomesh/codec/concat.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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

void run_concat(const ConcatArgs& args) {
  const std::filesystem::path out(args.output);
  if (out.has_parent_path() && !std::filesystem::is_directory(out.parent_path()))
    throw Error(fmt::format("{}: the folder {} does not exist", args.output, out.parent_path().string()));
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
    nlohmann::json parts = nlohmann::json::array();
    for (const ConcatPart& p : result.parts)
      parts.push_back({{"input", p.name},
                       {"first_frame", p.first_frame},
                       {"frames", p.frames},
                       {"segments", p.segments},
                       {"first_input_frame", p.chunk.first}});
    print_json(
        {{"output", args.output},
         {"frames", info.frames},
         {"segments", info.segments},
         {"bytes", result.bytes},
         {"fps", info.fps},
         {"tolerance", info.tolerance},
         {"units", info.units},
         {"chunk",
          {{"first_input_frame", chunk.first}, {"step", chunk.step}, {"input_frames", chunk.input_frames}}},
         {"parts", parts}});
    return;
  }
  std::printf("%s",
              fmt::format("{} streams -> {}: {} frames (input frames {}-{}{} of {}), {} segments, {} bytes\n",
                          result.parts.size(), args.output, info.frames, chunk.first, last,
                          chunk.step > 1 ? fmt::format(" every {}", chunk.step) : "", chunk.input_frames,
                          info.segments, result.bytes)
                  .c_str());
  if (chunk.first >= chunk.step || last + chunk.step < chunk.input_frames)
    warn(fmt::format("concat: the input has {} frames: the joined chunks do not cover all of them",
                     chunk.input_frames));
}

}  // namespace

void add_concat(CLI::App& app) {
  auto args = std::make_shared<ConcatArgs>();
  CLI::App* cmd = app.add_subcommand(
      "concat",
      "Join streams encoded apart from one input (tempomesh encode --frames A-B, one chunk per task)\n"
      "into one stream, in the order given: segments are copied byte for byte, only their headers\n"
      "are renumbered. Chunks must follow each other in the input (no gap, no overlap) and agree\n"
      "on fps, tolerance, units and texture track.");
  cmd->add_option("inputs", args->inputs, "The chunks (.tmv), in input order")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args->output, "The joined stream (.tmv)")->required();
  cmd->add_flag("--json", args->json, "Print the joined stream's frames, segments and parts as JSON");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_concat(*args); });
}

}  // namespace tempomesh::cli
