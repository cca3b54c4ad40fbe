// tempomesh package: one tracking of a sequence coded at a ladder of renditions, written as
// per-group files and a manifest for streaming (pipeline/package.h, docs/STREAMING.md).
#include "commands.h"

#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/package/manifest.h"
#include "tempomesh/pipeline/package.h"
#include "tempomesh/pipeline/report.h"

#include <fmt/format.h>

#include <memory>

namespace tempomesh::cli {
namespace {

struct PackageArgs {
  InputArgs input;
  std::string output, ladder, front;
  PackageOptions options;
  CodingArgs coding;
  bool json = false;
  OverwritePolicy overwrite;
  ChunkArgs chunk;  ///< --chunks N: package one of N chunks of the frames
};

std::string summary(const PackageArgs& args, const PackageReport& report) {
  const double duration = report.fps > 0 ? static_cast<double>(report.frames) / report.fps : 0.0;
  const auto kbps = [&](std::uint64_t b) {
    return duration > 0 ? 8.0 * static_cast<double>(b) / duration / 1000.0 : 0.0;
  };
  std::string text = fmt::format("{} -> {}: {} frames in {} groups, {} renditions, {} files, {:.1f} s\n",
                                 input_name(args.input.names), args.output, report.frames, report.groups,
                                 report.renditions.size(), report.files.size(), report.seconds);
  for (std::size_t k = 0; k < report.renditions.size(); ++k) {
    const RenditionReport& r = report.renditions[k];
    text += fmt::format(
        "  {}: {:.0f} kbit/s (geometry {:.0f}, texture {:.0f}), {:.0f} key vertices, tolerance {:.3g}{}\n",
        rendition_id(k), kbps(r.geometry_bytes + r.texture_bytes), kbps(r.geometry_bytes),
        kbps(r.texture_bytes), r.key_vertices, r.tolerance,
        r.texture_width > 0 ? fmt::format(", texture {}x{}", r.texture_width, r.texture_height)
                            : std::string());
  }
  return text;
}

void run_package(PackageArgs& args) {
  Sequence seq = open_input(args.input);
  if (!args.ladder.empty()) args.options.ladder = parse_ladder(args.ladder);
  if (!args.front.empty() && args.front != "auto") args.options.front = parse_front(args.front);
  const std::size_t chunk = select_chunk(args.chunk, seq, args.output);
  finish_coding_options(args.options.run, args.coding, args.input, seq);
  if (args.chunk.chunks > 0 && finished_package(args.output, seq, args.options)) {
    // A retried task: its chunk was packaged before (the manifest is renamed into place last).
    print_finished_chunk(args.chunk, chunk, seq, args.input.names, args.output, args.json, "packaged");
    return;
  }
  const std::filesystem::path dir(args.output);
  if (std::filesystem::exists(dir) && !std::filesystem::is_directory(dir))
    throw Error(fmt::format("{}: not a folder", args.output));
  check_output_folder(dir, {{&seq}, {}});
  check_outputs(package_files(dir, args.options.ladder.size()),
                {{&seq}, sound_inputs(args.options.run.sound)}, args.overwrite);
  ProgressBar bar("package", seq.size());
  const PackageReport report = package_sequence(seq, dir, args.options, [&](std::size_t n) {
    note(fmt::format("package: frame {} ({}) tracked", n - 1, seq.frame_name(n - 1)));
    bar.update(n);
  });
  bar.finish();
  if (!args.json) return print_text(summary(args, report));
  nlohmann::json j = package_json(report);
  j["input"] = input_name(args.input.names);
  j["output"] = args.output;
  j["manifest"] = (dir / kManifestName).string();
  add_chunk_json(j, args.chunk, chunk);
  print_json(j);
}

}  // namespace

void add_package(CLI::App& app) {
  auto args = std::make_shared<PackageArgs>();
  CLI::App* cmd = app.add_subcommand(
      "package",
      "Package INPUT for streaming into OUTDIR: track it once, code it at a ladder of renditions that\n"
      "share its key frames, and write each group's geometry and texture as files of their own beside\n"
      "OUTDIR/manifest.json (docs/STREAMING.md), for `tempomesh serve` or any static web server.");
  add_input(cmd, args->input,
            "The input's frame rate (a glTF clip is baked at it); the stream's is it over --every");
  cmd->add_option("-o,--output", args->output, "Output folder")->required();
  cmd->add_option("--ladder", args->ladder,
                  "Renditions, comma-separated, each key_ratio:tolerance_share:texture_size:texture_kbps "
                  "(default 1:2.5e-4:1024:6000,1:5e-4:1024:2800,0.6:5e-4:1024:1300,0.4:7.5e-4:512:600)");
  add_coding_options(cmd, args->options.run, args->coding);
  add_sound_options(cmd, args->options.run.sound);
  cmd->add_option(
      "--front", args->front,
      "The direction the performer faces, which a player opens on: +z, -z, +x, -x or x,z "
      "(+Y up); default auto: found from the shoulders and feet of the first frames, recorded when found");
  cmd->add_flag("--json", args->json,
                "Print a JSON report (per rendition: rates, key vertices, texture size)");
  add_chunk_options(cmd, args->chunk, "Package", "work/chunk_%05d");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_package(*args); });
}

}  // namespace tempomesh::cli
