// tempomesh track: group a sequence behind key frames and deform each key onto the frames that
// follow it; write the tracked frames (pipeline/track_files.h).
#include "commands.h"

#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/io/frame_writer.h"
#include "tempomesh/pipeline/report.h"
#include "tempomesh/pipeline/track_files.h"

#include <fmt/format.h>

#include <memory>

namespace tempomesh::cli {
namespace {

struct TrackArgs {
  InputArgs input;
  std::string output, format = "obj", textures_out;
  TrackOptions options;
  bool json = false;
  OverwritePolicy overwrite;
};

void run_track(TrackArgs& args) {
  TrackFilesOptions o;
  o.format = parse_format_option(args.format);
  const Sequence seq = open_input(args.input);
  o.folder = args.output;
  o.texture_folder = args.textures_out;
  o.run.track = args.options;
  o.run.texture.enabled = !args.textures_out.empty();
  // Output frames are numbered by the input frame they track (as decode numbers by the stream's).
  const RunInputs inputs{{&seq}, {}};
  check_output_folder(o.folder, inputs);
  if (o.run.texture.enabled) check_output_folder(o.texture_folder, inputs);
  std::vector<std::filesystem::path> planned;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    for (auto& p : mesh_frame_files(o.folder, seq.source_frame(i), o.format, false))
      planned.push_back(std::move(p));
    if (o.run.texture.enabled) planned.push_back(o.texture_folder / texture_file_name(seq.source_frame(i)));
  }
  check_outputs(planned, inputs, args.overwrite);
  ProgressBar bar("track", seq.size());
  const TrackReport report = track_sequence(
      seq, o,
      [&](const TrackFrameReport& t) {
        note(fmt::format(
            "track: frame {} ({}) -> {}: {}{} vertices, mean distance to the input {:.4g}, {:.2f} s", t.frame,
            t.input, t.output.filename().string(),
            t.key        ? fmt::format("key ({}), ", key_rule_name(t.rule))
            : t.remeshed ? "remeshed, "
                         : "",
            t.vertices, t.error, t.seconds));
      },
      [&](std::size_t n) { bar.update(n); });
  bar.finish();
  nlohmann::json j = track_json(report);
  j["input"] = input_name(args.input.names);
  j["output"] = args.output;
  if (args.json) return print_json(j);
  print_text(
      fmt::format("{} -> {}: {} frames, {} key frames; deformed frames: mean distance to input {:.4g}{}, "
                  "{:.3f} s each; {:.1f} s in all\n",
                  j["input"].get<std::string>(), args.output, seq.size(), report.key_frames,
                  j["mean_error_deformed"].get<double>(), unit_suffix(report.units),
                  j["deform_seconds_per_frame"].get<double>(), report.seconds));
}

}  // namespace

void add_track(CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* cmd = app.add_subcommand(
      "track",
      "Group the frames of INPUT behind key frames: remesh each key frame and deform it onto\n"
      "the frames that follow (warm-started), so that a group shares one connectivity and UVs;\n"
      "write OUTDIR/%05d.obj (or .ply), numbered by the input frame each one tracks.");
  add_input(cmd, args->input, "The input's frame rate (a glTF clip is baked at it)");
  cmd->add_option("-o,--output", args->output, "Output folder")->required();
  add_track_options(cmd, args->options);
  cmd->add_option("--format", args->format, "Output format: obj or ply")->capture_default_str();
  cmd->add_flag("--json", args->json,
                "Print a JSON report (per frame: key or not, rule, error, iterations, seconds)");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->add_option(
      "--textures-out", args->textures_out,
      "Also write each frame's own texture re-baked onto its key frame's UV atlas, as DIR/%05d.png "
      "(a key frame's is its own texture); the tracked frames' materials name them");
  cmd->callback([args] { run_track(*args); });
}

}  // namespace tempomesh::cli
