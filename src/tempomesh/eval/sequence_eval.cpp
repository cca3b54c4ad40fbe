#include "tempomesh/eval/sequence_eval.h"

#include "tempomesh/core/error.h"
#include "tempomesh/io/image.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>

namespace tempomesh {
namespace {

/// Mean and worst of value(frame) over the frames where it exists; `lowest`:
/// the worst is the smallest (PSNR), else the largest (distances).
template <typename Value>
OverFrames over_frames(const std::vector<FrameEvaluation>& frames, Value&& value, bool lowest = false) {
  OverFrames o;
  double sum = 0.0;
  o.worst = lowest ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
  for (const FrameEvaluation& f : frames) {
    const std::optional<double> v = value(f);
    if (!v) continue;
    sum += *v;
    ++o.frames;
    if (lowest ? *v < o.worst : *v > o.worst) {
      o.worst = *v;
      o.worst_frame = f.frame;
    }
  }
  if (o.frames > 0) o.mean = sum / static_cast<double>(o.frames);
  return o;
}

}  // namespace

SequenceEvaluator::SequenceEvaluator(const Sequence& reference, const Sequence* ground_truth,
                                     const CompareOptions& options, FrameEvaluationSink on_frame)
    : reference_(reference),
      ground_truth_(ground_truth),
      options_(options),
      on_frame_(std::move(on_frame)),
      start_(std::chrono::steady_clock::now()) {}

void SequenceEvaluator::add(const Mesh& tst, const std::string& name, const Image* texture) {
  const std::size_t i = result_.frames.size();
  if (i >= reference_.size())
    throw Error(fmt::format("{} has {} frames, fewer than the frames under test", reference_.source(),
                            reference_.size()));
  const Mesh ref = reference_.load(i);
  Mesh truth;
  if (ground_truth_) truth = ground_truth_->load(i);
  Comparison c;
  try {
    c = compare(ref, tst, options_, ground_truth_ ? &truth : nullptr);
  } catch (const MeshError& e) {
    throw Error(fmt::format("frame {} ({} vs {}): {}", i, reference_.frame_name(i), name, e.what()));
  }
  FrameEvaluation f;
  f.frame = i;
  f.reference = reference_.frame_name(i);
  f.test = name;
  f.ref_diagonal = c.ref_diagonal;
  f.peak = c.peak;
  f.c2m = c.c2m.stats;
  f.lag_bound = options_.lag_bound > 0 ? options_.lag_bound : 1e-3 * c.ref_diagonal;
  f.lagging = share_beyond(c.c2m.distances, f.lag_bound);
  f.surface = c.surface;
  f.d1 = c.d1;
  f.d2 = c.d2;
  f.correspondence = c.correspondence;
  if (options_.colour && ref.has_texture() && (texture || tst.has_texture())) {
    try {
      ColourOptions co;
      co.sampling = options_.sampling;
      f.colour = compare_colour(ref, load_texture(ref, reference_.frame_name(i)), tst,
                                texture ? *texture : load_texture(tst, name), co);
    } catch (const Error& e) {
      throw Error(
          fmt::format("frame {} ({} vs {}): colour: {}", i, reference_.frame_name(i), name, e.what()));
    }
  }
  if (i == 0) result_.ref_diagonal_frame0 = c.ref_diagonal;
  result_.frames.push_back(f);
  if (on_frame_) on_frame_(result_.frames.back(), c, tst, texture);
}

SequenceEvaluation evaluate_sequence(const Sequence& reference, const Sequence& test,
                                     const Sequence* ground_truth, const CompareOptions& options,
                                     const FrameEvaluationSink& on_frame) {
  if (reference.size() != test.size())
    throw Error(fmt::format("{} has {} frames but {} has {}: sequences are paired frame by frame",
                            reference.source(), reference.size(), test.source(), test.size()));
  if (ground_truth && ground_truth->size() != test.size())
    throw Error(fmt::format("{} has {} frames but {} has {}", ground_truth->source(), ground_truth->size(),
                            test.source(), test.size()));
  SequenceEvaluator evaluator(reference, ground_truth, options, on_frame);
  for (std::size_t i = 0; i < test.size(); ++i) evaluator.add(test.load(i), test.frame_name(i));
  return evaluator.finish();
}

SequenceEvaluation SequenceEvaluator::finish() {
  if (result_.frames.size() != reference_.size())
    throw Error(fmt::format("{} has {} frames but {} were under test: sequences are paired frame by frame",
                            reference_.source(), reference_.size(), result_.frames.size()));
  SequenceEvaluation& r = result_;
  using F = const FrameEvaluation&;
  using Opt = std::optional<double>;
  r.c2m_mean_abs = over_frames(r.frames, [](F f) -> Opt { return f.c2m.mean_abs; });
  r.c2m_std = over_frames(r.frames, [](F f) -> Opt { return f.c2m.stddev; });
  r.c2m_max_abs = over_frames(r.frames, [](F f) -> Opt { return f.c2m.max_abs; });
  r.c2m_p999_abs = over_frames(r.frames, [](F f) -> Opt { return f.c2m.p999_abs; });
  r.lagging = over_frames(r.frames, [](F f) -> Opt { return f.lagging; });
  r.lagging_frames = 0;
  for (const FrameEvaluation& f : r.frames) r.lagging_frames += f.lagging > kLaggingShare;
  r.surface_rms = over_frames(r.frames, [](F f) -> Opt { return f.surface ? Opt(f.surface->rms()) : Opt(); });
  r.hausdorff =
      over_frames(r.frames, [](F f) -> Opt { return f.surface ? Opt(f.surface->hausdorff()) : Opt(); });
  r.d1_psnr = over_frames(
      r.frames, [](F f) -> Opt { return f.d1 && std::isfinite(f.d1->psnr) ? Opt(f.d1->psnr) : Opt(); }, true);
  r.d1_floor = over_frames(
      r.frames,
      [](F f) -> Opt {
        return f.d1 && std::isfinite(f.d1->psnr) && std::isfinite(f.d1->floor) ? Opt(f.d1->floor) : Opt();
      },
      true);
  r.d2_psnr = over_frames(
      r.frames, [](F f) -> Opt { return f.d2 && std::isfinite(f.d2->psnr) ? Opt(f.d2->psnr) : Opt(); }, true);
  r.surface_psnr = over_frames(
      r.frames,
      [](F f) -> Opt {
        if (!f.surface) return Opt();
        const double p = f.surface->psnr(f.peak);
        return std::isfinite(p) ? Opt(p) : Opt();
      },
      true);
  r.correspondence_mean = over_frames(
      r.frames, [](F f) -> Opt { return f.correspondence ? Opt(f.correspondence->mean_abs) : Opt(); });
  auto colour = [&](int k) {
    return over_frames(
        r.frames, [k](F f) -> Opt { return f.colour ? Opt(f.colour->psnr()[k]) : Opt(); }, true);
  };
  r.colour_y_psnr = colour(0);
  r.colour_cb_psnr = colour(1);
  r.colour_cr_psnr = colour(2);
  r.colour_delta_e =
      over_frames(r.frames, [](F f) -> Opt { return f.colour ? Opt(f.colour->delta_e()) : Opt(); });
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return r;
}

}  // namespace tempomesh
