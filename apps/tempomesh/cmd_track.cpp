// tempomesh track: group a sequence behind key frames and deform each key onto
// the frames that follow it.
#include "commands.h"

#include "tempomesh/pipeline/track_files.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/texture/bake.h"
#include "tempomesh/track/track.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

namespace tempomesh::cli {
namespace {

struct TrackArgs {
  InputArgs input;
  std::string output, format = "obj", textures_out;
  TrackOptions options;
  bool json = false;
  OverwritePolicy overwrite;
};

nlohmann::json frame_json(const TrackFrameReport& f) {
  nlohmann::json j = {{"frame", f.frame},
                      {"input", f.input},
                      {"input_frame", f.input_frame},
                      {"output", f.output.filename().string()},
                      {"key", f.key},
                      {"rule", key_rule_name(f.rule)},
                      {"key_frame", f.key_frame},
                      {"remeshed", f.remeshed},
                      {"remeshed_frame", f.remeshed_frame},
                      {"input_faces", f.input_faces},
                      {"vertices", f.vertices},
                      {"extreme_distance", f.extreme_distance},
                      {"deform_error", f.deform_error},
                      {"error_mean", f.error},
                      {"error_max", f.error_max},
                      {"error_outliers", f.error_outliers},
                      {"uncovered", f.uncovered},
                      {"uncovered_patch", f.uncovered_patch},
                      {"iterations", f.deform.iterations},
                      {"converged", f.deform.converged},
                      {"pairs", f.deform.pairs},
                      {"fit_rms", f.deform.fit_rms},
                      {"seconds", f.seconds},
                      {"remesh_seconds", f.remesh_seconds}};
  if (!f.texture.empty()) {
    j["texture"] = {{"file", f.texture.string()}, {"source", f.texture_source}};
    if (!f.remeshed) {
      j["texture"]["transferred"] = f.bake.transferred;
      j["texture"]["kept"] = f.bake.kept;
      j["texture"]["seconds"] = f.bake.seconds;
      j["texture"]["searched"] = f.bake.searched;
    }
  }
  return j;
}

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
  std::vector<std::filesystem::path> planned;
  for (std::size_t i = 0; i < seq.size(); ++i)
    for (auto& p : frame_outputs(o.folder, seq.source_frame(i), o.format)) planned.push_back(std::move(p));
  if (o.run.texture.enabled) {
    check_output_folder(o.texture_folder, inputs);
    for (std::size_t i = 0; i < seq.size(); ++i)
      planned.push_back(o.texture_folder / texture_file_name(seq.source_frame(i)));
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
  double deform_seconds = 0.0, error_sum = 0.0, bake_seconds = 0.0;
  std::size_t deformed = 0, baked = 0;
  std::vector<KeyRule> rules;
  nlohmann::json frames = nlohmann::json::array();
  for (const TrackFrameReport& f : report.frames) {
    rules.push_back(f.rule);
    if (!f.remeshed) {
      deform_seconds += f.seconds;
      error_sum += f.error;
      ++deformed;
      if (!f.texture.empty()) {
        bake_seconds += f.bake.seconds;
        ++baked;
      }
    }
    frames.push_back(frame_json(f));
  }
  const std::string units = report.units.empty() ? "unknown" : report.units;
  const double mean_error = deformed ? error_sum / static_cast<double>(deformed) : 0.0;
  const double deform_each = deformed ? deform_seconds / static_cast<double>(deformed) : 0.0;
  if (args.json) {
    print_json({{"input", input_name(args.input.names)},
                {"output", args.output},
                {"units", units},
                {"frames", seq.size()},
                {"key_frames", report.key_frames},
                {"key_rules", key_rule_totals(rules)},
                {"mean_error_deformed", mean_error},
                {"deform_seconds_per_frame", deform_each},
                {"seconds", report.seconds},
                {"bake_seconds_per_frame", baked ? bake_seconds / static_cast<double>(baked) : 0.0},
                {"per_frame", frames}});
    return;
  }
  std::printf("%s", fmt::format("{} -> {}: {} frames, {} key frames; deformed frames: mean distance to input "
                                "{:.4g}{}, {:.3f} s each; {:.1f} s in all\n",
                                input_name(args.input.names), args.output, seq.size(), report.key_frames,
                                mean_error, unit_suffix(units), deform_each, report.seconds)
                        .c_str());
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
