// An evaluation run (`tempomesh eval`): frames under test, a sequence's files or a decoded
// stream's (pipeline/source.h), measured against a reference frame by frame (eval/), with the
// figures a user asks for written beside: per-frame error maps, a histogram, a plot, a picture.
#pragma once

#include "tempomesh/eval/metrics.h"
#include "tempomesh/eval/render.h"
#include "tempomesh/eval/sequence_eval.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/source.h"

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tempomesh {

/// What an error map shows.
enum class ErrorMapBy {
  distance,  ///< Signed C2M of each test vertex (blue - green - red).
  colour,    ///< CIEDE2000 of each test vertex's texture colour against the reference's nearest point.
};

/// Options for `evaluate`.
struct EvaluateOptions {
  CompareOptions compare;
  /// Per frame, the test coloured by its error (.ply; `%05d` or `_NNNNN` per frame); empty: none.
  std::string error_map;
  ErrorMapBy error_map_by = ErrorMapBy::distance;
  double map_scale = 0.0;  ///< Where the map saturates; 0: 0.5 % of the diagonal, or a CIEDE2000 of 10.
  std::filesystem::path histogram;      ///< The signed C2M histogram (.png or .svg); empty: none.
  std::filesystem::path plot;           ///< The error per frame (.png or .svg); empty: none.
  std::vector<std::size_t> key_frames;  ///< Marked on the plot.
  /// A picture of frame `picture_frame` of the reference (left) and the test (right), textured,
  /// from one camera framed by the reference's box (.png); empty: none.
  std::filesystem::path picture;
  std::size_t picture_frame = 0;
  RenderView picture_view = RenderView::front;
  int picture_height = 768;
  std::string units;  ///< The unit's name in the figures; empty: guessed from the size.
};

/// The frames under test: a sequence's, or a decoded stream's (its frames from `first`).
struct TestFrames {
  const Sequence* sequence = nullptr;
  FrameSource* source = nullptr;
  std::size_t first = 0;
  /// The input's number of test frame `i`.
  [[nodiscard]] std::size_t frame(std::size_t i) const {
    return sequence ? sequence->source_frame(i) : first + i;
  }
};

/// What `evaluate` measured and wrote.
struct EvaluateReport {
  SequenceEvaluation evaluation;
  std::string units;  ///< As the figures name them ("unknown" when not known).
  /// Frames whose D1 PSNR is within 1 dB of its sampling floor, and the warning that says so.
  std::vector<std::size_t> at_floor;
  std::vector<std::string> warnings;
  std::vector<std::filesystem::path> files;
};

/// The files `evaluate` writes, for a run's check of its outputs before any work. Throws Error
/// on a picture that is not a .png or a picture frame past the reference's.
std::vector<std::filesystem::path> evaluate_outputs(const Sequence& reference,
                                                    const EvaluateOptions& options);

/// Measures `test` against `reference` (and `ground_truth`) and writes the figures asked for
/// (staged; moved into place only when every frame is measured). `on_frame` after each frame.
EvaluateReport evaluate(const Sequence& reference, const TestFrames& test, const Sequence* ground_truth,
                        const EvaluateOptions& options,
                        const std::function<void(const FrameEvaluation&)>& on_frame = {});

/// The key frames of a run: a .tmv stream's (each segment's first frame) or those a `track
/// --json` or `encode --json` report marks (`per_frame[i].key`, at `per_frame[i].frame`).
/// Throws Error naming the file when it is neither.
std::vector<std::size_t> key_frames_of(const std::filesystem::path& path);

/// The evaluation as a text table, a frame per line (numbered by the reference's input
/// frames), and its summary lines; `peak` and `samples` as compared.
std::string evaluation_text(const EvaluateReport& report, const Sequence& reference, bool ground_truth,
                            double peak, std::size_t samples);

}  // namespace tempomesh
