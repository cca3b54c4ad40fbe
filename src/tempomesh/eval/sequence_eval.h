// A test sequence measured against a reference sequence, frame by frame (what
// `tempomesh eval` reports): per frame what `compare` measures, over the
// sequence the mean and the worst frame of each headline figure.
#pragma once

#include "tempomesh/core/image.h"
#include "tempomesh/eval/colour.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/spatial/distance.h"

#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// One frame of a sequence evaluation: `compare`'s figures without the
/// per-vertex distances.
struct FrameEvaluation {
  std::size_t frame = 0;
  std::string reference, test;  ///< The frames' names.
  double ref_diagonal = 0.0;    ///< The reference frame's bounding-box diagonal.
  double peak = 0.0;            ///< PSNR peak used.
  DistanceStats c2m;            ///< Test vertices to the reference surface (signed).
  /// The lag check: the share (0..1) of the test's vertices farther than `lag_bound` from the
  /// reference surface (CompareOptions::lag_bound): parts that lag, seen without a ground truth.
  double lag_bound = 0.0, lagging = 0.0;
  std::optional<SurfaceDistance> surface;
  std::optional<Psnr> d1, d2;
  std::optional<DistanceStats> correspondence;  ///< With ground truth.
  std::optional<ColourComparison> colour;       ///< When both frames have textures (CompareOptions::colour).
};

/// One figure over the frames that have it: its mean and its worst frame.
struct OverFrames {
  std::size_t frames = 0;  ///< Frames with the figure (0: none; the rest is then meaningless).
  double mean = 0.0;
  double worst = 0.0;  ///< The largest distance, or the lowest PSNR.
  std::size_t worst_frame = 0;
};

/// What `evaluate_sequence` measured.
struct SequenceEvaluation {
  std::vector<FrameEvaluation> frames;
  double ref_diagonal_frame0 = 0.0;
  OverFrames c2m_mean_abs, c2m_std, c2m_max_abs;  ///< Of the per-frame C2M statistics.
  OverFrames c2m_p999_abs;                        ///< The 99.9th percentile of |C2M|.
  OverFrames lagging;                             ///< FrameEvaluation::lagging; worst = largest.
  /// Frames with more than one in a thousand of their vertices beyond the lag bound.
  std::size_t lagging_frames = 0;
  OverFrames surface_rms, hausdorff;  ///< With `CompareOptions::surface`.
  OverFrames d1_psnr;                 ///< Frames with a finite D1 PSNR; worst = lowest.
  OverFrames d1_floor;                ///< D1's sampling floor (Psnr::floor) of those frames; worst = lowest.
  OverFrames d2_psnr;                 ///< Frames with a finite D2 PSNR; worst = lowest.
  OverFrames surface_psnr;         ///< Point-to-surface PSNR (SurfaceDistance::psnr), finite; worst = lowest.
  OverFrames correspondence_mean;  ///< With ground truth.
  OverFrames colour_y_psnr, colour_cb_psnr, colour_cr_psnr;  ///< Frames with colour; worst = lowest.
  OverFrames colour_delta_e;                                 ///< Mean CIEDE2000; worst = largest.
  double seconds = 0.0;
};

/// Called after each frame with its evaluation, the full comparison (per-vertex
/// distances, for error maps and histograms), the test frame and its texture (null: the
/// file the mesh names, or none).
using FrameEvaluationSink =
    std::function<void(const FrameEvaluation&, const Comparison&, const Mesh& test, const Image* texture)>;

/// Measures test frames against a reference sequence one at a time, frame i of the test
/// against frame i of the reference (and of the ground truth): `evaluate_sequence`'s work for
/// test frames that come from anywhere (a decoded stream: pipeline/source.h).
class SequenceEvaluator {
 public:
  SequenceEvaluator(const Sequence& reference, const Sequence* ground_truth, const CompareOptions& options,
                    FrameEvaluationSink on_frame = {});
  /// The next test frame (0, 1, ...), named `name` in messages and reports; its texture
  /// `texture`, or (null) the file the mesh names. Throws Error naming the frame and both
  /// names when it cannot be compared, or when the reference has no more frames.
  void add(const Mesh& test, const std::string& name, const Image* texture = nullptr);
  /// The figures over the frames added (which must be all the reference's).
  SequenceEvaluation finish();

 private:
  const Sequence& reference_;
  const Sequence* ground_truth_;
  CompareOptions options_;
  FrameEvaluationSink on_frame_;
  SequenceEvaluation result_;
  std::chrono::steady_clock::time_point start_;
};

/// Compares `test` against `reference` frame by frame (frame i with frame i);
/// with `ground_truth` (frames whose vertex v is where test vertex v should
/// be) also the correspondence error. Throws Error when the sequences differ in
/// length, or naming the frame and both files when a frame cannot be compared.
SequenceEvaluation evaluate_sequence(const Sequence& reference, const Sequence& test,
                                     const Sequence* ground_truth = nullptr,
                                     const CompareOptions& options = {},
                                     const FrameEvaluationSink& on_frame = {});

}  // namespace tempomesh
