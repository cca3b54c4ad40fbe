// The verbs of the tempomesh command line: each registers its subcommand, parses its options,
// calls the library and prints its report (pipeline/report.h's JSON, or a line of text).
#pragma once

#include "tempomesh/core/error.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/options.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace tempomesh::cli {

void add_eval(CLI::App& app);
void add_info(CLI::App& app);
void add_remesh(CLI::App& app);
void add_sample(CLI::App& app);
void add_track(CLI::App& app);
void add_encode(CLI::App& app);
void add_decode(CLI::App& app);
void add_export(CLI::App& app);
void add_concat(CLI::App& app);
void add_package(CLI::App& app);
void add_serve(CLI::App& app);

/// The key-frame rules and the remeshing ratio (track, encode, package).
void add_track_options(CLI::App* cmd, TrackOptions& options);

/// The input sequence of a verb, and which of its frames the run uses.
struct InputArgs {
  /// One folder, printf pattern or animated glTF, or mesh files in order.
  std::vector<std::string> names;
  SequenceOptions sequence;  ///< --textures, --uv-from-top, --clip (and the glTF baking rate)
  std::string frames;        ///< --frames A-B, A- or A
  std::size_t every = 1;     ///< --every N
  double fps = 30.0;         ///< --fps: the input's frame rate (a glTF clip is baked at it)
};

/// The help line of a sequence argument.
inline constexpr const char* sequence_help =
    "Sequence: a folder, a printf pattern (frames/%05d.obj), mesh files in order, or an animated glTF";

/// Adds the verb's positional INPUT (one or more names) and the options that choose and read its
/// frames: --frames, --every, --fps, --clip, --textures, --uv-from-top.
void add_input(CLI::App* cmd, InputArgs& input, const char* fps_help, const char* input_help = sequence_help);
/// Adds --frames and --every alone (for `eval`, whose sequences are options).
void add_frame_selection(CLI::App* cmd, std::string& frames, std::size_t& every);
/// How an input sequence is read: --textures DIR|PATTERN and --uv-from-top.
void add_sequence_options(CLI::App* cmd, SequenceOptions& options);

/// The value of a --frames option (A-B, A-, A; empty: every frame); a bad one is a UsageError.
FrameRange frame_range_option(const std::string& text, const char* option = "--frames");

/// Opens a sequence: one name with `Sequence::open`, several as a list of files; then the
/// frames `frames` and `every` choose. `frames_option` names the option in errors.
Sequence open_sequence(const std::vector<std::string>& names, const SequenceOptions& options,
                       const std::string& frames, std::size_t every, const char* frames_option = "--frames");
/// The verb's input sequence, with its frames chosen (`open_sequence`).
Sequence open_input(const InputArgs& input);

/// What encode and package code with besides the tracking: --uv-bits, --texture-codec,
/// --texture-speed, --no-texture-track (and encode's own rate options).
struct CodingArgs {
  std::string texture_codec = "av1";
  bool no_texture = false;
};
void add_coding_options(CLI::App* cmd, PipelineOptions& options, CodingArgs& coding);
/// --audio, --audio-offset, --audio-bitrate (encode, package).
void add_sound_options(CLI::App* cmd, SoundTrackOptions& sound);
/// The run's options for `seq` (its rate over --every, the texture track when its frames have
/// textures), checked (`check_options`).
void finish_coding_options(PipelineOptions& options, const CodingArgs& coding, const InputArgs& input,
                           const Sequence& seq);

/// " mm" (a space and the unit) for a length printed in `units`; "" when they are unknown.
std::string unit_suffix(const std::string& units);
/// How a report names the input: the name, or "N files".
std::string input_name(const std::vector<std::string>& names);
/// Prints a --json report on stdout (names that are not UTF-8 with U+FFFD, never refused).
void print_json(const nlohmann::json& report);
/// Prints a line (or lines) of text on stdout.
void print_text(const std::string& text);

/// The value of a --format option; a bad one is an error naming the option.
FrameFormat parse_format_option(const std::string& value);

/// What to do when an output exists already (ffmpeg's -y / -n): replace it, keep it (refuse
/// the run), or (neither flag) ask on a terminal and refuse otherwise.
struct OverwritePolicy {
  bool yes = false;  ///< -y, --overwrite
  bool no = false;   ///< -n, --no-overwrite
};
void add_overwrite_flags(CLI::App* cmd, OverwritePolicy& policy);

/// --chunks N and --chunk I (encode, package): one of N chunks of the input's frames, for one
/// task of a cluster's array job (docs/SCALING.md).
struct ChunkArgs {
  std::size_t chunks = 0;  ///< 0: all the frames
  long chunk = -1;         ///< -1: the cluster's task index
};
/// Adds --chunks and --chunk; `what` is the verb's work ("Encode", "Package") and `output`
/// names what -o is numbered as (work/chunk_%05d.tmv).
void add_chunk_options(CLI::App* cmd, ChunkArgs& args, const char* what, const char* output);
/// The task's chunk of `seq` with --chunks: its index (--chunk, else $SLURM_ARRAY_TASK_ID, else
/// $JOB_COMPLETION_INDEX), `seq` narrowed to its frames, `output` numbered with it (-o's %d,
/// else _NNNNN before the extension). Returns 0 and changes nothing without --chunks.
std::size_t select_chunk(const ChunkArgs& args, Sequence& seq, std::string& output);
/// Says that chunk `chunk` (of `seq`, written to `output`) was finished by an earlier run of
/// the task (`done`: "encoded", "packaged").
void print_finished_chunk(const ChunkArgs& args, std::size_t chunk, const Sequence& seq,
                          const std::vector<std::string>& input_names, const std::string& output, bool json,
                          const char* done);
/// The report's "chunk" and "skipped" entries of a run with --chunks.
void add_chunk_json(nlohmann::json& report, const ChunkArgs& args, std::size_t chunk);

/// The inputs of a run: sequences, and single files (a stream).
struct RunInputs {
  std::vector<const Sequence*> sequences;
  std::vector<std::filesystem::path> files;
};
/// Checks the run's planned outputs before any work: refuses one that is an input, then
/// applies `policy` to those that exist. Throws Error with one line naming the file.
void check_outputs(const std::vector<std::filesystem::path>& outputs, const RunInputs& inputs,
                   const OverwritePolicy& policy);
/// The sound file of a run, as an input that no output may be (none without a sound track).
std::vector<std::filesystem::path> sound_inputs(const SoundTrackOptions& sound);
/// Refuses an output folder that is the folder an input sequence is listed from.
void check_output_folder(const std::filesystem::path& folder, const RunInputs& inputs);
/// Refuses an output whose folder does not exist.
void check_output_parent(const std::filesystem::path& output);

/// glTF output's options (decode --format glb, export).
struct GlbArgs {
  std::string layout = "auto";  ///< auto, morph or frames
  bool meshopt = false, no_quantize = false;
  int jpeg_quality = 90, position_bits = 16;
  std::string units;  ///< Overrides the stream's.
};

/// decode's and export's arguments.
struct DecodeArgs {
  std::string input, output, frames, format = "obj", webm;
  bool skip_damaged = false, json = false, no_textures = false, no_audio = false;
  OverwritePolicy overwrite;
  int subdivide = 0;
  std::size_t rendition = 0, every = 1;
  GlbArgs glb;
  bool export_file = false;  ///< export: one .glb for every frame
};
/// The options decode and export share (INPUT, --rendition, --frames, --every, --subdivide,
/// --skip-damaged, --json, -y/-n), and the glTF ones.
void add_decode_options(CLI::App* cmd, DecodeArgs& args);
void add_glb_options(CLI::App* cmd, GlbArgs& glb);
/// Decodes (decode and export).
void run_decode(DecodeArgs& args);

}  // namespace tempomesh::cli
