// The verbs of the tempomesh command line; each registers its subcommand.
#pragma once

#include "tempomesh/core/error.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/track/track.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <vector>

namespace tempomesh::cli {

/// A bad value of an option that the verb reads itself (a frame range, a format, a list): a
/// bad command line, exit 2 like CLI11's own checks (main.cpp).
class UsageError : public Error {
 public:
  using Error::Error;
};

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

/// The key-frame rules and the remeshing ratio (track and encode).
void add_track_options(CLI::App* cmd, TrackOptions& options);

/// How an input sequence is read: `--textures DIR|PATTERN` (one image per
/// frame) and `--uv-from-top` (the files' UVs count v from the image's top).
void add_sequence_options(CLI::App* cmd, SequenceOptions& options);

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

/// Adds the verb's positional INPUT (one or more names) and the options that
/// choose and read its frames: --frames, --every, --fps, --clip, --textures,
/// --uv-from-top. `fps_help` says what the frame rate is used for.
void add_input(CLI::App* cmd, InputArgs& input, const char* fps_help, const char* input_help = sequence_help);

/// Adds --fps (the glTF baking rate, into `options.gltf.fps`) and --clip.
void add_gltf_options(CLI::App* cmd, SequenceOptions& options, double& fps, const char* fps_help);

/// Adds --frames and --every alone (for `eval`, whose sequences are options).
void add_frame_selection(CLI::App* cmd, std::string& frames, std::size_t& every);

/// The value of a --frames option (A-B, A-, A; empty: every frame). A bad one is a
/// UsageError naming `option`.
FrameRange frame_range_option(const std::string& text, const char* option = "--frames");

/// Opens a sequence: one name with `Sequence::open`, several as a list of
/// files; then the frames `frames` (A-B, A-, A; empty: all) and `every` choose.
/// `frames_option` names the option in errors.
Sequence open_sequence(const std::vector<std::string>& names, const SequenceOptions& options,
                       const std::string& frames, std::size_t every, const char* frames_option = "--frames");

/// The verb's input sequence, with its frames chosen (`open_sequence`).
Sequence open_input(const InputArgs& input);

/// " mm" (a space and the unit) for a length printed in `units`; "" when they
/// are unknown (the README's convention: JSON names the unit once, in "units").
std::string unit_suffix(const std::string& units);

/// How a report names the input: the name, or "N files".
std::string input_name(const std::vector<std::string>& names);

/// How many key frames each rule made, by rule name (the --json reports' "key_rules").
nlohmann::json key_rule_totals(const std::vector<KeyRule>& rules);

/// Prints a --json report on stdout. Strings that are not UTF-8 (file names
/// are bytes) are printed with U+FFFD in place of the bad bytes, never refused.
void print_json(const nlohmann::json& report);

/// The value of a --format option; a bad one is an error naming the option.
FrameFormat parse_format_option(const std::string& value);

/// What to do when an output exists already (ffmpeg's -y / -n): replace it,
/// keep it (refuse the run), or (neither flag) ask on a terminal and refuse
/// otherwise.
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
/// Adds --chunks and --chunk to `cmd`; `what` is the verb's work ("Encode", "Package") and
/// `output` names what -o is numbered as (work/chunk_%05d.tmv).
void add_chunk_options(CLI::App* cmd, ChunkArgs& args, const char* what, const char* output);

/// The task's chunk of `seq` with --chunks: its index (--chunk, else $SLURM_ARRAY_TASK_ID,
/// else $JOB_COMPLETION_INDEX), `seq` narrowed to its frames, `output` numbered with it (-o's
/// %d, else _NNNNN before the extension). Returns 0 and changes nothing without --chunks.
/// Throws UsageError (no index, one out of range, more chunks than frames, an -o without a
/// number).
std::size_t select_chunk(const ChunkArgs& args, Sequence& seq, std::string& output);

/// Says that chunk `chunk` (of `seq`, written to `output`) was finished by an earlier run of
/// the task (`done`: "encoded", "packaged"), as JSON with `json`.
void print_finished_chunk(const ChunkArgs& args, std::size_t chunk, const Sequence& seq,
                          const std::vector<std::string>& input_names, const std::string& output, bool json,
                          const char* done);

/// The inputs of a run: sequences, and single files (a stream).
struct RunInputs {
  std::vector<const Sequence*> sequences;
  std::vector<std::filesystem::path> files;
};

/// Checks the run's planned outputs before any work: refuses one that is an
/// input (one of `inputs.files`, or a file an input sequence reads or would
/// list), then applies `policy` to those that exist. Throws Error with one
/// line naming the file.
void check_outputs(const std::vector<std::filesystem::path>& outputs, const RunInputs& inputs,
                   const OverwritePolicy& policy);

/// Refuses an output folder that is the folder an input sequence is listed from.
void check_output_folder(const std::filesystem::path& folder, const RunInputs& inputs);

/// The files `write_mesh(path, ...)` may write: `path`, and for an OBJ its `.mtl`.
std::vector<std::filesystem::path> mesh_outputs(const std::filesystem::path& path);

/// The files one numbered frame writes in `folder` (`NNNNN.obj` and its
/// `.mtl`, or `NNNNN.ply`), for the overwrite check.
std::vector<std::filesystem::path> frame_outputs(const std::filesystem::path& folder, std::size_t frame,
                                                 FrameFormat format);

}  // namespace tempomesh::cli
