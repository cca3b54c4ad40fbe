// tempomesh encode: remesh -> track -> code a sequence into a .tmv stream, and
// report the paper's Table 2 (raw, remeshed, residual) per frame.
#include "commands.h"

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>

namespace tempomesh::cli {
namespace {

struct EncodeArgs {
  InputArgs input;
  std::string output;
  EncodeOptions options;
  bool json = false;
  OverwritePolicy overwrite;
  std::string texture_codec = "av1";
  bool no_texture = false;
  ChunkArgs chunk;  ///< --chunks N: encode one of N chunks of the frames
};

double ratio(double part, double whole) { return whole > 0 ? part / whole : 0.0; }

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

void run_encode(EncodeArgs& args) {
  Sequence seq = open_input(args.input);
  const std::size_t chunk = select_chunk(args.chunk, seq, args.output);
  if (args.chunk.chunks > 0 && finished_chunk(args.output, seq, args.options.tolerance)) {
    // A retried task: its chunk was finished before (streams are renamed into place whole).
    print_finished_chunk(args.chunk, chunk, seq, args.input.names, args.output, args.json, "encoded");
    return;
  }
  // The stream's rate: the input's, over the frames --every keeps.
  args.options.fps = args.input.fps / static_cast<double>(args.input.every);
  const std::filesystem::path out(args.output);
  if (out.has_parent_path() && !std::filesystem::is_directory(out.parent_path()))
    throw Error(fmt::format("{}: the folder {} does not exist", args.output, out.parent_path().string()));
  check_outputs({out}, {{&seq}, {}}, args.overwrite);
  // A texture track whenever the frames have textures (unless --no-texture-track).
  const auto codec = parse_video_codec(args.texture_codec);
  if (!codec) throw Error(fmt::format("--texture-codec {}: expected av1 or vp9", args.texture_codec));
  args.options.texture.codec = *codec;
  args.options.texture.enabled = !args.no_texture && seq.size() > 0 && seq.load(0).has_texture();
  ProgressBar bar("encode", seq.size());
  // The stream is written beside `out` and moved onto it only when complete
  // (StreamWriter): a failed or interrupted encode leaves `out` as it was.
  // The bar counts frames tracked (each frame as it is read and deformed; a group's frames are
  // written together at its end). -v notes each frame as it is written.
  const EncodeReport report = encode_sequence(
      seq, out, args.options,
      [&](const FrameReport& f) {
        note(fmt::format(
            "encode: frame {} ({}): {}{} bytes, {} of {} vertices corrected, decoded vs input "
            "mean {:.4g} max {:.4g}{}",
            f.frame, f.input, f.key ? fmt::format("key ({}), ", key_rule_name(f.rule)) : "", f.bytes,
            f.residual_vertices, f.remeshed_vertices, f.input_distance.mean_abs, f.input_distance.max_abs,
            f.texture_bytes ? fmt::format(", texture {} bytes", f.texture_bytes) : ""));
      },
      [&](std::size_t n) { bar.update(n); });
  bar.finish();
  const double frame_count = static_cast<double>(report.frames.size());
  const std::uint64_t stream = report.stream_bytes;
  if (args.json) {
    nlohmann::json frames = nlohmann::json::array();
    for (const FrameReport& f : report.frames)
      frames.push_back(
          {{"frame", f.frame},
           {"input", f.input},
           {"input_frame", seq.source_frame(f.frame)},
           {"key", f.key},
           {"rule", key_rule_name(f.rule)},
           {"raw",
            {{"file_bytes", f.raw_file_bytes},
             {"bytes", f.raw_bytes},
             {"vertices", f.raw_vertices},
             {"faces", f.raw_faces}}},
           {"remeshed",
            {{"bytes", f.remeshed_bytes}, {"vertices", f.remeshed_vertices}, {"faces", f.remeshed_faces}}},
           {"residual", {{"bytes", f.bytes}, {"vertices", f.residual_vertices}, {"faces", f.residual_faces}}},
           {"ratio",
            {{"bytes_vs_raw_file",
              ratio(static_cast<double>(f.bytes), static_cast<double>(f.raw_file_bytes))},
             {"bytes_vs_raw", ratio(static_cast<double>(f.bytes), static_cast<double>(f.raw_bytes))},
             {"vertices",
              ratio(static_cast<double>(f.residual_vertices), static_cast<double>(f.raw_vertices))},
             {"faces", ratio(static_cast<double>(f.residual_faces), static_cast<double>(f.raw_faces))}}},
           {"bits_per_input_face",
            ratio(8.0 * static_cast<double>(f.bytes), static_cast<double>(f.raw_faces))},
           {"predictor", f.predictor},
           {"track_error", f.track_error},
           {"input_distance", f.input_distance.count == 0
                                  ? nlohmann::json(nullptr)
                                  : nlohmann::json{{"mean", f.input_distance.mean_abs},
                                                   {"rms", f.input_distance.rms},
                                                   {"max", f.input_distance.max_abs}}},
           {"seconds", f.seconds}});
    if (report.texture)
      for (std::size_t k = 0; k < report.frames.size(); ++k) {
        const FrameReport& f = report.frames[k];
        frames[k]["texture"] = {{"bytes", f.texture_bytes},
                                {"quantizer", f.texture_quantizer},
                                {"texels_kept", f.texels_kept},
                                {"bake_seconds", f.bake_seconds},
                                {"video_seconds", f.video_seconds}};
      }
    const double fps = report.fps;
    const double duration = fps > 0 ? frame_count / fps : 0.0;
    const nlohmann::json j = {
        {"input", input_name(args.input.names)},
        {"output", args.output},
        {"frames", report.frames.size()},
        {"key_frames", report.key_frames},
        {"key_rules",
         [&] {
           std::vector<KeyRule> rules;
           for (const FrameReport& f : report.frames) rules.push_back(f.rule);
           return key_rule_totals(rules);
         }()},
        {"tolerance", report.tolerance},
        {"grid_step", report.step},
        {"input_distance",
         {{"mean", report.input_distance_mean},
          {"rms", report.input_distance_rms},
          {"max", report.input_distance_max},
          {"max_frame", report.input_distance_max_frame},
          {"max_input_frame", seq.source_frame(report.input_distance_max_frame)}}},
        {"units", report.units.empty() ? "unknown" : report.units},
        {"totals",
         {{"raw",
           {{"file_bytes", report.raw_file_bytes},
            {"bytes", report.raw_bytes},
            {"vertices", report.raw_vertices},
            {"faces", report.raw_faces}}},
          {"remeshed",
           {{"bytes", report.remeshed_bytes},
            {"vertices", report.remeshed_vertices},
            {"faces", report.remeshed_faces}}},
          {"residual",
           {{"bytes", stream}, {"vertices", report.residual_vertices}, {"faces", report.residual_faces}}},
          {"ratio",
           {{"bytes_vs_raw_file",
             ratio(static_cast<double>(stream), static_cast<double>(report.raw_file_bytes))},
            {"bytes_vs_raw", ratio(static_cast<double>(stream), static_cast<double>(report.raw_bytes))},
            {"vertices",
             ratio(static_cast<double>(report.residual_vertices), static_cast<double>(report.raw_vertices))},
            {"faces",
             ratio(static_cast<double>(report.residual_faces), static_cast<double>(report.raw_faces))}}},
          {"bytes_per_frame", ratio(static_cast<double>(stream), frame_count)},
          {"bits_per_input_face",
           ratio(8.0 * static_cast<double>(stream), static_cast<double>(report.raw_faces))}}},
        {"seconds", report.seconds},
        {"per_frame", frames}};
    nlohmann::json out_json = j;
    out_json["fps"] = fps;
    if (args.chunk.chunks > 0) {
      out_json["chunk"] = {{"index", chunk}, {"chunks", args.chunk.chunks}};
      out_json["skipped"] = false;
    }
    out_json["geometry_kbit_per_s"] =
        duration > 0 ? 8.0 * static_cast<double>(stream - report.texture_bytes) / duration / 1000.0 : 0.0;
    if (report.texture)
      out_json["texture"] = {
          {"codec", std::string(video_codec_name(report.texture_codec))},
          {"webcodecs_codec",
           webcodecs_codec_string(report.texture_codec, report.texture_width, report.texture_height)},
          {"width", report.texture_width},
          {"height", report.texture_height},
          {"bytes", report.texture_bytes},
          {"kbit_per_s",
           duration > 0 ? 8.0 * static_cast<double>(report.texture_bytes) / duration / 1000.0 : 0.0},
          {"target_kbit_per_s", args.options.texture.quantizer >= 0 ? 0 : args.options.texture.bitrate_kbps}};
    print_json(out_json);
    return;
  }
  std::printf(
      "%s",
      fmt::format("{} -> {}: {} frames, {} key frames, tolerance {:.4g}{}\n"
                  "  stream {} bytes ({:.1f} KB per frame, {:.3f} bits per input face); "
                  "{:.2f} % of the input files, {:.2f} % uncompressed\n"
                  "  decoded vs input frames (vertices to the input surface): mean {:.4g}, RMS {:.4g}, "
                  "max {:.4g}{} (input frame {})\n  {:.1f} s\n",
                  input_name(args.input.names), args.output, report.frames.size(), report.key_frames,
                  report.tolerance, report.units.empty() ? "" : " " + report.units, stream,
                  ratio(static_cast<double>(stream), frame_count) / 1000.0,
                  ratio(8.0 * static_cast<double>(stream), static_cast<double>(report.raw_faces)),
                  100.0 * ratio(static_cast<double>(stream), static_cast<double>(report.raw_file_bytes)),
                  100.0 * ratio(static_cast<double>(stream), static_cast<double>(report.raw_bytes)),
                  report.input_distance_mean, report.input_distance_rms, report.input_distance_max,
                  report.units.empty() ? "" : " " + report.units,
                  seq.source_frame(report.input_distance_max_frame), report.seconds)
          .c_str());
  if (report.texture) {
    const double duration = report.fps > 0 ? frame_count / report.fps : 0.0;
    std::printf(
        "%s",
        fmt::format(
            "  texture track: {} {}x{}, {} bytes ({:.0f} kbit/s; geometry {:.0f} kbit/s)\n",
            video_codec_name(report.texture_codec), report.texture_width, report.texture_height,
            report.texture_bytes,
            duration > 0 ? 8.0 * static_cast<double>(report.texture_bytes) / duration / 1000.0 : 0.0,
            duration > 0 ? 8.0 * static_cast<double>(stream - report.texture_bytes) / duration / 1000.0 : 0.0)
            .c_str());
  }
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
                  "Largest distance of a decoded vertex from the tracked one (0: 0.025 % of the bounding-box "
                  "diagonal)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--uv-bits", args->options.uv_bits, "UV quantization bits")
      ->capture_default_str()
      ->check(CLI::Range(1, 20));
  add_track_options(cmd, args->options.track);
  cmd->add_flag("--no-texture-track", args->no_texture,
                "Geometry only: no texture track even when the frames have textures (the key frames then "
                "name their own texture files)");
  cmd->add_option("--texture-codec", args->texture_codec,
                  "Texture track codec: av1 (libaom/dav1d) or vp9 (libvpx)")
      ->capture_default_str();
  cmd->add_option("--texture-bitrate", args->options.texture.bitrate_kbps,
                  "Texture track bit rate, kbit/s (on average over the stream)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--texture-quantizer", args->options.texture.quantizer,
                  "Constant quality instead of a bit rate: this quantizer for every group (0 best .. 63)")
      ->check(CLI::Range(0, kMaxQuantizer));
  cmd->add_option("--texture-size", args->options.texture.size,
                  "Texture atlas's longest side, texels (even; 0: the input's, at most 2048)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxVideoSide));
  cmd->add_option("--texture-speed", args->options.texture.speed,
                  "Video encoder speed (AV1 5..10, VP9 5..9; -1: 8 and 7)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 10));
  cmd->add_flag("--json", args->json,
                "Print the paper's Table 2 per frame and in total (raw, remeshed, residual) as JSON");
  add_chunk_options(cmd, args->chunk, "Encode", "work/chunk_%05d.tmv");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_encode(*args); });
}

}  // namespace tempomesh::cli
