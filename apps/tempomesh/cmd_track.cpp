// tempomesh track: group a sequence behind key frames and deform each key onto
// the frames that follow it.
#include "commands.h"

#include "tempomesh/pipeline/group_writer.h"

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

void run_track(TrackArgs& args) {
  const FrameFormat format = parse_format_option(args.format);
  const Sequence seq = open_input(args.input);
  // Output frames are numbered by the input frame they track (as decode numbers by the stream's).
  auto number = [&seq](std::size_t i) { return seq.source_frame(i); };
  const std::filesystem::path folder(args.output);
  const RunInputs inputs{{&seq}, {}};
  check_output_folder(folder, inputs);
  std::vector<std::filesystem::path> planned;
  for (std::size_t i = 0; i < seq.size(); ++i)
    for (auto& p : frame_outputs(folder, number(i), format)) planned.push_back(std::move(p));
  const std::filesystem::path texture_folder(args.textures_out);
  if (!args.textures_out.empty()) {
    check_output_folder(texture_folder, inputs);
    for (std::size_t i = 0; i < seq.size(); ++i)
      planned.push_back(texture_folder / texture_file_name(number(i)));
  }
  check_outputs(planned, inputs, args.overwrite);
  OutputSet outputs;  // staged; moved into place when every frame is tracked
  outputs.make_folder(folder);
  if (!args.textures_out.empty()) outputs.make_folder(texture_folder);
  GroupBaker baker;
  double bake_seconds = 0.0;
  std::size_t baked = 0;
  Tracker tracker(args.options);
  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("track", seq.size());
  nlohmann::json frames = nlohmann::json::array();
  std::size_t keys = 0;
  std::vector<KeyRule> rules;  // per frame
  double deform_seconds = 0.0, error_sum = 0.0;
  std::size_t deformed = 0;
  Image atlas;  // the current group's: its remeshed frame's own texture
  // One tracked frame out (the tracker hands them over a group at a time, `batch`).
  auto write = [&](std::vector<TrackedFrame>& batch, std::size_t at) {
    TrackedFrame& t = batch[at];
    const std::size_t i = t.frame;
    const Mesh& frame = *t.input;
    const std::string name = frame_file_name(number(i), format);
    nlohmann::json texture_report;
    if (!args.textures_out.empty()) {
      // This frame's own texture in the key's layout; the tracked frame's material names it.
      if (!frame.has_texture())
        throw Error(fmt::format("frame {} ({}): no texture to re-bake (name the textures with --textures)", i,
                                seq.frame_name(i)));
      if (t.key) {
        // The group's atlas first: its remeshed frame's own texture (in this batch, at or after
        // its key frame).
        std::size_t r = at;
        while (r < batch.size() && batch[r].key_index == t.key_index && !batch[r].remeshed) ++r;
        if (r == batch.size() || batch[r].key_index != t.key_index)
          throw Error(fmt::format("frame {}: its group's remeshed frame is missing", i));
        atlas = baker.key(batch[r].mesh, load_texture(*batch[r].input, seq.frame_name(batch[r].frame)));
      }
      const std::filesystem::path png = texture_folder / texture_file_name(number(i));
      BakeReport report;
      const Image& out = t.remeshed
                             ? atlas
                             : baker.frame(t.mesh.positions, frame, load_texture(frame, seq.frame_name(i)),
                                           &report, t.frame_bvh.get());
      outputs.write(png, encode_png(out));
      t.mesh.texture_path = png.string();
      texture_report = {{"file", png.string()},
                        {"source", frame.texture_path.empty() ? "embedded" : frame.texture_path}};
      if (!t.remeshed) {
        texture_report["transferred"] = report.transferred;
        texture_report["kept"] = report.kept;
        texture_report["seconds"] = report.seconds;
        texture_report["searched"] = report.searched;
        bake_seconds += report.seconds;
        ++baked;
      }
    }
    for (const FileContent& f : format_mesh(folder / name, t.mesh)) outputs.write(f.path, f.bytes);
    keys += t.key;
    rules.push_back(t.rule);
    if (!t.remeshed) {
      deform_seconds += t.seconds;
      error_sum += t.error;
      ++deformed;
    }
    frames.push_back({{"frame", i},
                      {"input", seq.frame_name(i)},
                      {"input_frame", number(i)},
                      {"output", name},
                      {"key", t.key},
                      {"rule", key_rule_name(t.rule)},
                      {"key_frame", t.key_index},
                      {"remeshed", t.remeshed},
                      {"remeshed_frame", t.remeshed_index},
                      {"input_faces", frame.faces.size()},
                      {"vertices", t.mesh.positions.size()},
                      {"extreme_distance", t.extreme_distance},
                      {"deform_error", t.deform_error},
                      {"error_mean", t.error},
                      {"error_max", t.error_max},
                      {"error_outliers", t.error_outliers},
                      {"uncovered", t.uncovered},
                      {"uncovered_patch", t.uncovered_patch},
                      {"iterations", t.deform.iterations},
                      {"converged", t.deform.converged},
                      {"pairs", t.deform.pairs},
                      {"fit_rms", t.deform.fit_rms},
                      {"seconds", t.seconds},
                      {"remesh_seconds", t.remesh_seconds}});
    if (!texture_report.is_null()) frames.back()["texture"] = texture_report;
    note(fmt::format("track: frame {} ({}) -> {}: {}{} vertices, mean distance to the input {:.4g}, {:.2f} s",
                     i, seq.frame_name(i), name,
                     t.key        ? fmt::format("key ({}), ", key_rule_name(t.rule))
                     : t.remeshed ? "remeshed, "
                                  : "",
                     t.mesh.positions.size(), t.error, t.seconds));
  };
  std::string units = "unknown";  // guessed from the first frame's size
  FrameReader reader(seq);        // the next frames read while the tracker works
  for (std::size_t i = 0; i < seq.size(); ++i) {
    std::shared_ptr<const Mesh> frame = reader.next();
    if (i == 0) units = guess_units(bounding_box(*frame).diagonal());
    std::vector<TrackedFrame> batch =
        track_frame(tracker, std::move(frame), i, seq.size(), seq.frame_name(i));
    for (std::size_t at = 0; at < batch.size(); ++at) write(batch, at);
    bar.update(i + 1);
  }
  bar.finish();
  outputs.commit();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (args.json) {
    const nlohmann::json j = {
        {"input", input_name(args.input.names)},
        {"output", args.output},
        {"units", units},
        {"frames", seq.size()},
        {"key_frames", keys},
        {"key_rules", key_rule_totals(rules)},
        {"mean_error_deformed", deformed ? error_sum / static_cast<double>(deformed) : 0.0},
        {"deform_seconds_per_frame", deformed ? deform_seconds / static_cast<double>(deformed) : 0.0},
        {"seconds", seconds},
        {"bake_seconds_per_frame", baked ? bake_seconds / static_cast<double>(baked) : 0.0},
        {"per_frame", frames}};
    print_json(j);
    return;
  }
  std::printf(
      "%s",
      fmt::format("{} -> {}: {} frames, {} key frames; deformed frames: mean distance to input {:.4g}{}, "
                  "{:.3f} s each; {:.1f} s in all\n",
                  input_name(args.input.names), args.output, seq.size(), keys,
                  deformed ? error_sum / static_cast<double>(deformed) : 0.0, unit_suffix(units),
                  deformed ? deform_seconds / static_cast<double>(deformed) : 0.0, seconds)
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
