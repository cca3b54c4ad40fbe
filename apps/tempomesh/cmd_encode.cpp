// tempomesh encode: remesh -> track -> code a sequence into a .tmv stream (pipeline/encode.h),
// and report the paper's Table 2 (raw, remeshed, residual) per frame.
#include "commands.h"

#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/pipeline/report.h"

#include <fmt/format.h>

#include <memory>

namespace tempomesh::cli {
namespace {

struct EncodeArgs {
  InputArgs input;
  std::string output;
  EncodeOptions options;
  CodingArgs coding;
  bool json = false;
  OverwritePolicy overwrite;
  ChunkArgs chunk;  ///< --chunks N: encode one of N chunks of the frames
};

/// Whether `path` is a whole stream of exactly this chunk (a retried task's finished work).
bool finished_chunk(const std::filesystem::path& path, const Sequence& chunk, double tolerance) {
  try {
    const StreamReader r = StreamReader::open(path);
    const StreamInfo& info = r.info();
    return info.indexed && info.chunk.has_value() && info.chunk == chunk_info(chunk) &&
           info.frames == chunk.size() && (tolerance <= 0 || info.tolerance == tolerance);
  } catch (const Error&) {
    return false;
  }
}

double ratio(double part, double whole) { return whole > 0 ? part / whole : 0.0; }

std::string summary(const EncodeArgs& args, const EncodeReport& r) {
  const double frames = static_cast<double>(r.frames.size()), bytes = static_cast<double>(r.stream_bytes);
  const double duration = r.fps > 0 ? frames / r.fps : 0.0;
  const auto kbps = [&](double b) { return duration > 0 ? 8.0 * b / duration / 1000.0 : 0.0; };
  const std::string u = unit_suffix(r.units);
  std::string text = fmt::format(
      "{} -> {}: {} frames, {} key frames, tolerance {:.4g}{}\n  stream {} bytes ({:.1f} KB per frame, "
      "{:.3f} bits "
      "per input face); {:.2f} % of the input files, {:.2f} % uncompressed\n  decoded vs input frames "
      "(vertices to "
      "the input surface): mean {:.4g}, RMS {:.4g}, max {:.4g}{} (input frame {})\n  {:.1f} s\n",
      input_name(args.input.names), args.output, r.frames.size(), r.key_frames, r.tolerance, u,
      r.stream_bytes, ratio(bytes, frames) / 1000.0, ratio(8.0 * bytes, static_cast<double>(r.raw_faces)),
      100.0 * ratio(bytes, static_cast<double>(r.raw_file_bytes)),
      100.0 * ratio(bytes, static_cast<double>(r.raw_bytes)), r.input_distance_mean, r.input_distance_rms,
      r.input_distance_max, u, r.frames.at(r.input_distance_max_frame).input_frame, r.seconds);
  if (r.lagging_frames > 0)
    text += fmt::format(
        "  lag: {} frames have more than 0.1 % of their vertices beyond {:.3g}{} ({} tolerances) of the "
        "input (frame {}: {:.2f} %; largest 99.9th percentile {:.3g}{}, frame {}): parts the tracking did "
        "not follow\n",
        r.lagging_frames, r.lag_bound, u, kLagTolerances, r.lagging_max_frame, 100.0 * r.lagging_max,
        r.input_distance_p999_max, u, r.input_distance_p999_max_frame);
  if (r.texture)
    text += fmt::format("  texture track: {} {}x{}, {} bytes ({:.0f} kbit/s; geometry {:.0f} kbit/s)\n",
                        video_codec_name(r.texture_codec), r.texture_width, r.texture_height, r.texture_bytes,
                        kbps(static_cast<double>(r.texture_bytes)),
                        kbps(bytes - static_cast<double>(r.texture_bytes)));
  return text;
}

void run_encode(EncodeArgs& args) {
  Sequence seq = open_input(args.input);
  const std::size_t chunk = select_chunk(args.chunk, seq, args.output);
  if (args.chunk.chunks > 0 && finished_chunk(args.output, seq, args.options.tolerance)) {
    // A retried task: its chunk was finished before (streams are renamed into place whole).
    print_finished_chunk(args.chunk, chunk, seq, args.input.names, args.output, args.json, "encoded");
    return;
  }
  finish_coding_options(args.options, args.coding, args.input, seq);
  const std::filesystem::path out(args.output);
  check_output_parent(out);
  check_outputs({out}, {{&seq}, sound_inputs(args.options.sound)}, args.overwrite);
  // The stream is written beside `out` and moved onto it only when complete: a failed or
  // interrupted encode leaves `out` as it was. The bar counts frames tracked; -v notes each
  // frame as it is written (a group's frames together at its end).
  ProgressBar bar("encode", seq.size());
  const EncodeReport report = encode_sequence(
      seq, out, args.options,
      [&](const FrameReport& f) {
        note(fmt::format(
            "encode: frame {} ({}): {}{} bytes, {} of {} vertices corrected, decoded vs input mean "
            "{:.4g} max {:.4g}{}",
            f.frame, f.input, f.key ? fmt::format("key ({}), ", key_rule_name(f.rule)) : "", f.bytes,
            f.residual_vertices, f.remeshed_vertices, f.input_distance.mean_abs, f.input_distance.max_abs,
            f.texture_bytes ? fmt::format(", texture {} bytes", f.texture_bytes) : ""));
      },
      [&](std::size_t n) { bar.update(n); });
  bar.finish();
  if (!args.json) return print_text(summary(args, report));
  nlohmann::json j = encode_json(report);
  j["input"] = input_name(args.input.names);
  j["output"] = args.output;
  add_chunk_json(j, args.chunk, chunk);
  print_json(j);
}

}  // namespace

void add_encode(CLI::App& app) {
  auto args = std::make_shared<EncodeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "encode",
      "Encode INPUT into a .tmv stream: remesh the key frames, track (deform each key onto the\n"
      "frames that follow) and code each key frame and, per other frame, its residual.");
  add_input(cmd, args->input,
            "The input's frame rate (a glTF clip is baked at it); the stream's is it over --every");
  cmd->add_option("-o,--output", args->output, "Output stream (.tmv)")->required();
  cmd->add_option("--tolerance", args->options.tolerance,
                  "Largest distance of a decoded vertex from the tracked one (0: --tolerance-share of the "
                  "bounding-box diagonal)")
      ->capture_default_str();
  cmd->add_option("--tolerance-share", args->options.tolerance_share,
                  "With --tolerance 0: the tolerance as a share of the bounding-box diagonal")
      ->capture_default_str();
  add_coding_options(cmd, args->options, args->coding);
  add_sound_options(cmd, args->options.sound);
  cmd->add_option("--texture-bitrate", args->options.texture.bitrate_kbps,
                  "Texture track bit rate, kbit/s (on average over the stream)")
      ->capture_default_str();
  cmd->add_option("--texture-quantizer", args->options.texture.quantizer,
                  "Constant quality instead of a bit rate: this quantizer for every group (0 best .. 63)");
  cmd->add_option(
         "--texture-size", args->options.texture.size,
         "Texture atlas's longest side, texels (even; at most the input texture's; 0: the input's, at "
         "most 2048)")
      ->capture_default_str();
  cmd->add_flag("--json", args->json,
                "Print the paper's Table 2 per frame and in total (raw, remeshed, residual) as JSON");
  add_chunk_options(cmd, args->chunk, "Encode", "work/chunk_%05d.tmv");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_encode(*args); });
}

}  // namespace tempomesh::cli
