// tempomesh info: what a mesh file, a sequence, a stream or a package holds.
#include "commands.h"

#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/io/summary.h"
#include "tempomesh/pipeline/report.h"
#include "tempomesh/pipeline/source.h"

#include <fmt/format.h>

#include <cmath>
#include <memory>

namespace tempomesh::cli {
namespace {

using nlohmann::json;

struct InfoArgs {
  InputArgs input;
  bool json = false;
  bool per_frame = false;
};

void run_info(const InfoArgs& args) {
  const std::vector<std::string>& names = args.input.names;
  if (names.size() == 1 && (std::filesystem::path(names[0]).extension() == ".tmv" || is_package(names[0]))) {
    if (!args.input.frames.empty() || args.input.every != 1)
      throw Error(
          fmt::format("{}: --frames and --every choose frames of a mesh sequence; `tempomesh decode "
                      "--frames` reads a stream's",
                      names[0]));
    const FrameSource source = FrameSource::open(names[0]);
    json j = source_json(source);
    j["input"] = names[0];
    if (args.json) return print_json(j);
    return print_text(source_text(j));
  }
  const Sequence seq = open_input(args.input);
  json clips = json::array();
  for (const GltfClip& c : seq.clips())
    clips.push_back(
        {{"name", c.name},
         {"seconds", c.duration},
         {"frames", static_cast<std::size_t>(std::floor(c.duration * args.input.fps + 1e-9)) + 1}});
  if (seq.size() == 1 && seq.kind() == "file" && !seq.selected()) {
    json j = mesh_json(summarize_mesh(seq.load(0)));
    j["file"] = seq.frame_name(0);
    if (!clips.empty()) j["clips"] = clips;
    if (args.json) return print_json(j);
    return print_text(seq.frame_name(0) + "\n" + mesh_text(j));
  }
  // A sequence: every frame read, one at a time.
  ProgressBar bar("info", seq.size());
  json frames = json::array();
  json j = sequence_json(summarize_sequence(seq, [&](std::size_t i, const MeshSummary& m) {
    json f = mesh_json(m);
    f.update({{"frame", i}, {"input_frame", seq.source_frame(i)}, {"file", seq.frame_name(i)}});
    frames.push_back(std::move(f));
    note(fmt::format("info: frame {} ({}): {} vertices, {} faces", seq.source_frame(i), seq.frame_name(i),
                     m.topology.vertices, m.topology.faces));
    bar.update(i + 1);
  }));
  bar.finish();
  j.update({{"input", input_name(names)},
            {"kind", seq.kind()},
            {"fps", seq.fps() > 0 ? json(seq.fps()) : json(nullptr)}});
  if (!clips.empty()) j["clips"] = clips;
  if (seq.selected()) j["frames_in_input"] = seq.source_size();
  j["per_frame"] = frames;
  if (args.json) return print_json(j);
  print_text(sequence_text(j, args.per_frame));
}

}  // namespace

void add_info(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Describe a mesh (.obj .ply .off .gltf .glb .drc), a sequence (a folder, a printf pattern such as\n"
      "frames/%05d.obj, several files, an animated glTF baked at --fps), a .tmv stream or a package.");
  add_input(
      cmd, args->input, "The input's frame rate (a glTF clip is baked at it)",
      "A mesh file, a sequence (a folder, a printf pattern, mesh files in order, an animated glTF), a .tmv "
      "stream or a package (its folder, manifest or URL)");
  cmd->add_flag("--per-frame", args->per_frame, "List every frame of a sequence");
  cmd->add_flag("--json", args->json, "Print a JSON report on stdout (per frame for sequences)");
  cmd->callback([args] { run_info(*args); });
}

}  // namespace tempomesh::cli
