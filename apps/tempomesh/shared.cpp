// Pieces the verbs share: the input and tracking options, chunks, and the checks of a run's outputs.
#include "commands.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/pipeline/chunks.h"
#include "tempomesh/video/video.h"

#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <optional>

namespace tempomesh::cli {

void add_track_options(CLI::App* cmd, TrackOptions& o) {
  cmd->add_option("--key-interval", o.key_interval, "New key frame after this many frames")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option_function<double>(
         "--key-distance", [&o](double v) { o.key_distance = v; },
         "The paper's rule, off by default: new key frame when the six extreme points moved this far in "
         "sum (0: 20 cm in the sequence's units)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option_function<std::size_t>(
         "--key-face-delta", [&o](std::size_t v) { o.key_face_delta = v; },
         "The paper's rule, off by default: new key frame when the face count changed by more (the paper: "
         "1000)")
      ->check(CLI::NonNegativeNumber);  // "-5" would read as a face count near 2^64
  cmd->add_option_function<std::string>(
         "--key-placement",
         [&o](const std::string& v) {
           o.key_placement = v == "first" ? KeyPlacement::first : KeyPlacement::centre;
         },
         "Which frame of a group is remeshed: centre (default; deformed both ways, a group held at a "
         "time) or first (the paper's)")
      ->check(CLI::IsMember({"centre", "first"}));
  cmd->add_flag_function(
      "--no-key-topology", [&o](std::int64_t) { o.key_topology = false; },
      "No new key frame when the topology (parts, genus, boundary loops) changed");
  cmd->add_option("--max-error", o.max_error,
                  "New key frame when the deformed key's mean distance to the frame exceeds this, or too "
                  "many of its vertices are farther (0: 0.2 % of the diagonal or 0.2 mean edges)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-error-share", o.max_error_share,
                  "... too many: more than this share of the vertices (1: only the mean counts)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--target-ratio", o.remesh.target_ratio,
                  "Key frames are remeshed to this fraction of their vertices")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 100.0));
}

void print_json(const nlohmann::json& report) {
  const std::string text = report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
  std::printf("%s\n", text.c_str());
}

void print_text(const std::string& text) { std::fputs(text.c_str(), stdout); }

void add_coding_options(CLI::App* cmd, PipelineOptions& options, CodingArgs& coding) {
  cmd->add_option("--uv-bits", options.uv_bits, "UV quantization bits")->capture_default_str();
  add_track_options(cmd, options.track);
  cmd->add_flag("--no-texture-track", coding.no_texture,
                "Geometry only: no texture track even when the frames have textures (the key frames then "
                "name their own texture files)");
  cmd->add_option("--texture-codec", coding.texture_codec,
                  "Texture track codec: av1 (libaom/dav1d) or vp9 (libvpx)")
      ->capture_default_str();
  cmd->add_option("--texture-speed", options.texture.speed,
                  "Video encoder speed (AV1 5..10, VP9 5..9; -1: 8 and 7)")
      ->capture_default_str();
}

void add_sound_options(CLI::App* cmd, SoundTrackOptions& sound) {
  cmd->add_option("--audio", sound.file,
                  "A sound track: this file (WAV, FLAC, Ogg Vorbis/Opus, MP3, ...), resampled to 48 kHz and "
                  "coded as Opus, mono or stereo as the file; each key-frame group carries its own span");
  cmd->add_option("--audio-offset", sound.offset,
                  "Where frame 0 lies in the sound, seconds (negative: the sound starts later)")
      ->capture_default_str();
  cmd->add_option("--audio-bitrate", sound.bitrate_kbps,
                  "Sound track bit rate, kbit/s (6..510; 0: 48 mono, 80 stereo)")
      ->capture_default_str();
}

std::vector<std::filesystem::path> sound_inputs(const SoundTrackOptions& sound) {
  if (sound.file.empty()) return {};
  return {sound.file};
}

void finish_coding_options(PipelineOptions& options, const CodingArgs& coding, const InputArgs& input,
                           const Sequence& seq) {
  const auto codec = parse_video_codec(coding.texture_codec);
  if (!codec) throw UsageError(fmt::format("--texture-codec {}: expected av1 or vp9", coding.texture_codec));
  options.texture.codec = *codec;
  // A texture track whenever the frames have textures (unless --no-texture-track).
  options.texture.enabled = !coding.no_texture && seq.size() > 0 && seq.load(0).has_texture();
  // The output's rate: the input's, over the frames --every keeps.
  options.fps = input.fps / static_cast<double>(input.every);
  check_options(options);
}

FrameFormat parse_format_option(const std::string& value) {
  try {
    return parse_frame_format(value);
  } catch (const Error&) {
    throw UsageError(fmt::format("--format {}: expected obj or ply", value));
  }
}

void add_sequence_options(CLI::App* cmd, SequenceOptions& options) {
  cmd->add_option(
      "--textures", options.textures,
      "Each frame's texture: a folder of .png/.jpg images (sorted by number) or a pattern such as "
      "tex/%05d.png, one per frame (default: what each mesh file names)");
  cmd->add_flag(
      "--uv-from-top", options.read.uv_from_top,
      "The files' UVs count v from the top of the image (glTF's convention, kept by Draco files made "
      "for the web, as Liam's); glTF files are always read right");
}

void add_frame_selection(CLI::App* cmd, std::string& frames, std::size_t& every) {
  cmd->add_option("--frames", frames,
                  "Only frames A-B of the input (A-: to the end; A: one frame), counted from 0 in the "
                  "sequence's order (as `info --per-frame` lists them)");
  cmd->add_option("--every", every, "Only every N-th of those frames, from the first")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
}

void add_gltf_options(CLI::App* cmd, SequenceOptions& options, double& fps, const char* fps_help) {
  cmd->add_option("--fps", fps, fps_help)->capture_default_str()->check(CLI::Range(0.001, 1000.0));
  cmd->add_option("--clip", options.gltf.clip,
                  "The animated glTF's clip (name or index; default: the first)");
}

void add_input(CLI::App* cmd, InputArgs& input, const char* fps_help, const char* input_help) {
  cmd->add_option("input", input.names, input_help)->required();
  add_frame_selection(cmd, input.frames, input.every);
  add_gltf_options(cmd, input.sequence, input.fps, fps_help);
  add_sequence_options(cmd, input.sequence);
}

FrameRange frame_range_option(const std::string& text, const char* option) {
  try {
    return text.empty() ? FrameRange{} : FrameRange::parse(text, option);
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

Sequence open_sequence(const std::vector<std::string>& names, const SequenceOptions& options,
                       const std::string& frames, std::size_t every, const char* frames_option) {
  if (names.empty()) throw Error("no input sequence named");
  FrameRange range = frame_range_option(frames, frames_option);  // before the input is read
  range.every = every;
  Sequence seq = names.size() == 1 ? Sequence::open(names[0], options)
                                   : Sequence::from_files({names.begin(), names.end()}, options);
  if (range.all()) return seq;
  if (range.first >= seq.size())
    throw Error(
        fmt::format("{} {}: {} has frames 0 to {}", frames_option, frames, seq.source(), seq.size() - 1));
  return seq.select(range);
}

Sequence open_input(const InputArgs& input) {
  SequenceOptions options = input.sequence;
  options.gltf.fps = input.fps;
  return open_sequence(input.names, options, input.frames, input.every);
}

std::string unit_suffix(const std::string& units) {
  return units.empty() || units == "unknown" ? std::string() : " " + units;
}

std::string input_name(const std::vector<std::string>& names) {
  return names.size() == 1 ? names[0] : fmt::format("{} files", names.size());
}

void add_overwrite_flags(CLI::App* cmd, OverwritePolicy& policy) {
  CLI::Option* yes = cmd->add_flag("-y,--overwrite", policy.yes, "Replace outputs that exist without asking");
  cmd->add_flag("-n,--no-overwrite", policy.no,
                "Never replace an output that exists: refuse the run (the default when not on a terminal)")
      ->excludes(yes);
}

void add_chunk_options(CLI::App* cmd, ChunkArgs& args, const char* what, const char* output) {
  CLI::Option* chunks =
      cmd->add_option(
             "--chunks", args.chunks,
             fmt::format("{} one of N chunks of the frames (for a cluster: one task each; join them "
                         "with `tempomesh concat`). -o's %d ({}), or else _NNNNN before its "
                         "extension, takes the chunk's number; a chunk finished before is left as it is",
                         what, output))
          ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->add_option("--chunk", args.chunk,
                  "Which chunk (0 .. N-1); default: $SLURM_ARRAY_TASK_ID, else $JOB_COMPLETION_INDEX (a "
                  "Kubernetes Indexed Job)")
      ->check(CLI::NonNegativeNumber)
      ->needs(chunks);
}

std::size_t select_chunk(const ChunkArgs& args, Sequence& seq, std::string& output) {
  if (args.chunks == 0) return 0;
  // --chunk, else the cluster's task index.
  const std::optional<std::size_t> task =
      args.chunk >= 0 ? static_cast<std::size_t>(args.chunk) : cluster_task_index();
  if (!task)
    throw UsageError(
        "--chunks: which chunk? Give --chunk I, or run as a Slurm array task ($SLURM_ARRAY_TASK_ID) or a "
        "Kubernetes Indexed Job ($JOB_COMPLETION_INDEX)");
  seq = chunk_of(seq, *task, args.chunks);
  output = chunk_output(output, *task, args.chunks);
  return *task;
}

void print_finished_chunk(const ChunkArgs& args, std::size_t chunk, const Sequence& seq,
                          const std::vector<std::string>& input_names, const std::string& output, bool json,
                          const char* done) {
  const std::size_t last = seq.source_frame(seq.size() - 1);
  if (json)
    print_json({{"input", input_name(input_names)},
                {"output", output},
                {"chunk", {{"index", chunk}, {"chunks", args.chunks}}},
                {"first_input_frame", seq.source_frame(0)},
                {"last_input_frame", last},
                {"frames", seq.size()},
                {"skipped", true}});
  else
    std::printf("%s", fmt::format("{}: chunk {} of {} (input frames {}-{}) is {} already; nothing to do\n",
                                  output, chunk, args.chunks, seq.source_frame(0), last, done)
                          .c_str());
}

void add_chunk_json(nlohmann::json& report, const ChunkArgs& args, std::size_t chunk) {
  if (args.chunks == 0) return;
  report["chunk"] = {{"index", chunk}, {"chunks", args.chunks}};
  report["skipped"] = false;
}

namespace {

bool ask_on_terminal(const std::string& question) {
  if (!isatty(STDIN_FILENO) || !isatty(STDERR_FILENO)) return false;
  std::fprintf(stderr, "%s [y/N] ", question.c_str());
  std::fflush(stderr);
  char line[16] = {};
  if (!std::fgets(line, sizeof line, stdin)) return false;
  return line[0] == 'y' || line[0] == 'Y';
}

}  // namespace

void check_outputs(const std::vector<std::filesystem::path>& outputs, const RunInputs& inputs,
                   const OverwritePolicy& policy) {
  std::vector<std::filesystem::path> existing;
  for (const auto& out : outputs) {
    for (const Sequence* in : inputs.sequences)
      if (in->reads(out))
        throw Error(fmt::format("{}: is an input of this run (part of {}); choose another output",
                                out.string(), in->source()));
    for (const auto& in : inputs.files)
      if (same_file(out, in))
        throw Error(fmt::format("{}: is the input of this run; choose another output", out.string()));
    std::error_code ec;
    const auto status = std::filesystem::status(out, ec);
    if (std::filesystem::is_directory(status))
      throw Error(fmt::format("{}: is a folder; expected a file name", out.string()));
    if (std::filesystem::exists(status)) existing.push_back(out);
  }
  if (existing.empty() || policy.yes) return;
  const std::string what = existing.size() == 1 ? existing[0].string()
                                                : fmt::format("{} (and {} more outputs)",
                                                              existing[0].string(), existing.size() - 1);
  if (!policy.no && ask_on_terminal(fmt::format("tempomesh: {} exists. Overwrite?", what))) return;
  throw Error(fmt::format("{}: exists; -y replaces it{}", what, policy.no ? " (-n keeps it)" : ""));
}

void check_output_folder(const std::filesystem::path& folder, const RunInputs& inputs) {
  for (const Sequence* in : inputs.sequences)
    if (!in->folder().empty() && same_file(folder, in->folder()))
      throw Error(fmt::format("{}: is the folder of the input sequence {}; choose another output folder",
                              folder.string(), in->source()));
}

void check_output_parent(const std::filesystem::path& output) {
  if (output.has_parent_path() && !std::filesystem::is_directory(output.parent_path()))
    throw Error(
        fmt::format("{}: the folder {} does not exist", output.string(), output.parent_path().string()));
}

}  // namespace tempomesh::cli
