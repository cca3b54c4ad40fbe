#include "tempomesh/pipeline/evaluate.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/eval/colour.h"
#include "tempomesh/eval/error_map.h"
#include "tempomesh/eval/plot.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/image.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

namespace tempomesh {
namespace {

/// The per-frame series of the plot, the histogram's distances and the files, as frames come.
struct Figures {
  std::vector<double> all_c2m;
  PlotSeries mean{"C2M mean |d|", {}}, std{"C2M std", {}}, rms{"surface RMS", {}},
      corr{"correspondence mean", {}};
  OutputSet files;  // the maps and the picture, moved into place when the evaluation succeeded
};

void add_frame(const Sequence& ref, const EvaluateOptions& o, Figures& out, const FrameEvaluation& f,
               const Comparison& c, const Mesh& tested, const Image* texture) {
  if (!o.error_map.empty()) {
    const std::filesystem::path path = numbered_path(o.error_map, ref.source_frame(f.frame), ref.size());
    std::vector<FileContent> map;
    if (o.error_map_by == ErrorMapBy::colour) {  // CIEDE2000 per test vertex, green 0 to red at the scale
      const Mesh reference = ref.load(f.frame);
      if (!reference.has_texture() || !(texture || tested.has_texture()))
        throw Error(fmt::format("frame {} ({} vs {}): --error-map-by colour needs a texture on both", f.frame,
                                f.reference, f.test));
      const std::vector<double> de =
          vertex_colour_error(reference, load_texture(reference, f.reference), tested,
                              texture ? *texture : load_texture(tested, f.test));
      map = format_error_map(path, tested, de, o.map_scale > 0 ? o.map_scale : 10.0, "ciede2000");
    } else {
      map = format_error_map(path, tested, c.c2m.distances,
                             o.map_scale > 0 ? o.map_scale : 0.005 * f.ref_diagonal);
    }
    for (const FileContent& file : map) out.files.write(file.path, file.bytes);
  }
  if (!o.histogram.empty())
    out.all_c2m.insert(out.all_c2m.end(), c.c2m.distances.begin(), c.c2m.distances.end());
  out.mean.values.push_back(f.c2m.mean_abs);
  out.std.values.push_back(f.c2m.stddev);
  out.rms.values.push_back(f.surface ? f.surface->rms() : std::numeric_limits<double>::quiet_NaN());
  if (f.correspondence) out.corr.values.push_back(f.correspondence->mean_abs);
}

/// Reference and test frame `i` side by side from one camera, framed by the reference's box.
Image picture(const Sequence& ref, const TestFrames& test, const EvaluateOptions& o) {
  const Mesh r = ref.load(o.picture_frame);
  Mesh t;
  Image test_texture;
  if (test.sequence) {
    t = test.sequence->load(o.picture_frame);
    if (t.has_texture()) test_texture = load_texture(t, "the picture's frame");
  } else {
    DecodedFrame d = test.source->frame_at(test.frame(o.picture_frame));
    t = std::move(d.mesh);
    test_texture = std::move(d.picture);
  }
  RenderOptions ro;
  ro.view = o.picture_view;
  ro.height = o.picture_height;
  const BoundingBox box = bounding_box(r);
  ro.box_min = box.min;
  ro.box_max = box.max;
  const Image ref_texture = r.has_texture() ? load_texture(r, "the picture's frame") : Image{};
  return side_by_side(render_textured(r, ref_texture, ro), render_textured(t, test_texture, ro));
}

void write_figures(const Sequence& ref, const TestFrames& test, const EvaluateOptions& o, Figures& out,
                   const std::string& unit_label) {
  if (!o.histogram.empty()) {
    HistogramOptions ho;
    ho.title = ref.size() == 1 ? "Signed C2M distance, test vertices to reference"
                               : fmt::format("Signed C2M distance over {} frames", ref.size());
    ho.x_label = fmt::format("signed distance ({}; + outside the reference)", unit_label);
    write_histogram(o.histogram, out.all_c2m, ho);
  }
  if (!o.plot.empty()) {
    PlotOptions po;
    po.title = "Error per frame";
    po.y_label = fmt::format("distance ({})", unit_label);
    po.key_frames = o.key_frames;
    std::vector<PlotSeries> series = {out.mean, out.std};
    if (o.compare.surface) series.push_back(out.rms);
    if (!out.corr.values.empty()) series.push_back(out.corr);
    write_plot(o.plot, series, po);
  }
  if (!o.picture.empty()) out.files.write(o.picture, encode_png(picture(ref, test, o)));
}

std::string show(double v, const char* format) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("-");
}

}  // namespace

std::vector<std::filesystem::path> evaluate_outputs(const Sequence& ref, const EvaluateOptions& o) {
  std::vector<std::filesystem::path> planned;
  if (!o.error_map.empty())
    for (std::size_t f = 0; f < ref.size(); ++f)
      planned.push_back(numbered_path(o.error_map, ref.source_frame(f), ref.size()));
  if (!o.histogram.empty()) planned.push_back(o.histogram);
  if (!o.plot.empty()) planned.push_back(o.plot);
  if (!o.picture.empty()) {
    if (o.picture.extension() != ".png")
      throw Error(fmt::format("{}: the picture is written as .png", o.picture.string()));
    if (o.picture_frame >= ref.size())
      throw Error(
          fmt::format("--picture-frame {}: the sequences have {} frames", o.picture_frame, ref.size()));
    planned.push_back(o.picture);
  }
  return planned;
}

EvaluateReport evaluate(const Sequence& ref, const TestFrames& test, const Sequence* ground_truth,
                        const EvaluateOptions& o,
                        const std::function<void(const FrameEvaluation&)>& on_frame) {
  Figures figures;
  const FrameEvaluationSink sink = [&](const FrameEvaluation& f, const Comparison& c, const Mesh& t,
                                       const Image* tex) {
    add_frame(ref, o, figures, f, c, t, tex);
    if (on_frame) on_frame(f);
  };
  EvaluateReport r;
  r.evaluation = test.sequence
                     ? evaluate_sequence(ref, *test.sequence, ground_truth, o.compare, sink)
                     : evaluate_source(ref, *test.source, test.first, ground_truth, o.compare, sink);
  const SequenceEvaluation& e = r.evaluation;
  r.units = o.units.empty() ? guess_units(e.ref_diagonal_frame0) : o.units;
  write_figures(ref, test, o, figures, r.units == "unknown" ? "mesh units" : r.units);
  r.files = figures.files.commit();
  // A D1 within 1 dB of its sampling floor measures the sampling more than the meshes.
  for (const FrameEvaluation& f : e.frames)
    if (f.d1 && std::isfinite(f.d1->psnr) && std::abs(f.d1->psnr - f.d1->floor) < 1.0)
      r.at_floor.push_back(f.frame);
  if (!r.at_floor.empty()) {
    const FrameEvaluation& f = e.frames[r.at_floor.front()];
    r.warnings.push_back(
        fmt::format("D1 PSNR is within 1 dB of its sampling floor in {} of {} frames (frame {}, REF's {}: "
                    "{:.2f} dB, floor "
                    "{:.2f} dB at {} samples): it measures the sampling, not the meshes; use more --samples "
                    "(4x: floor +6 dB) "
                    "or read the point-to-surface PSNR",
                    r.at_floor.size(), e.frames.size(), f.frame, ref.source_frame(f.frame), f.d1->psnr,
                    f.d1->floor, f.surface ? f.surface->ref_samples : o.compare.sampling.count));
  }
  return r;
}

std::vector<std::size_t> key_frames_of(const std::filesystem::path& path) {
  std::vector<std::size_t> keys;
  if (path.extension() == ".tmv") {
    const FrameSource stream = FrameSource::open(path.string());  // held: info() refers into it
    for (const FrameGroup& g : stream.info().groups) keys.push_back(g.first_frame);
    return keys;
  }
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(read_regular_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: --key-frames-from: not JSON ({})", path.string(), e.what()));
  }
  const auto frames = report.find("per_frame");
  if (!report.is_object() || frames == report.end() || !frames->is_array())
    throw Error(fmt::format(
        "{}: --key-frames-from: expected a .tmv or the --json report of track or encode (with per_frame)",
        path.string()));
  for (const nlohmann::json& f : *frames) {
    const auto key = f.find("key"), frame = f.find("frame");
    if (key == f.end() || !key->is_boolean() || frame == f.end() || !frame->is_number_unsigned())
      throw Error(fmt::format(
          "{}: --key-frames-from: a per_frame entry without a key flag and a frame number", path.string()));
    if (key->get<bool>()) keys.push_back(frame->get<std::size_t>());
  }
  return keys;
}

std::string evaluation_text(const EvaluateReport& report, const Sequence& ref, bool gt, double peak,
                            std::size_t samples) {
  const SequenceEvaluation& e = report.evaluation;
  const bool colour = e.colour_y_psnr.frames > 0;
  std::string t =
      fmt::format("{:>6} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>9} {:>9} {:>9}{}{}\n", "frame",
                  "c2m mean", "c2m std", "c2m |d|", "c2m max", "surf rms", "hausdorff", "P2S dB", "D1 dB",
                  "D2 dB", gt ? "   corr mean" : "", colour ? "   Y dB  Cb dB  Cr dB   dE00" : "");
  for (const FrameEvaluation& f : e.frames) {
    const bool s = f.surface.has_value();
    t += fmt::format("{:>6} {:>11.5g} {:>11.5g} {:>11.5g} {:>11.5g} {:>11} {:>11} {:>9} {:>9} {:>9}",
                     ref.source_frame(f.frame), f.c2m.mean, f.c2m.stddev, f.c2m.mean_abs, f.c2m.max_abs,
                     s ? show(f.surface->rms(), "{:.5g}") : "-",
                     s ? show(f.surface->hausdorff(), "{:.5g}") : "-",
                     s ? show(f.surface->psnr(f.peak), "{:.2f}") : "-",
                     f.d1 ? show(f.d1->psnr, "{:.2f}") : "-", f.d2 ? show(f.d2->psnr, "{:.2f}") : "-");
    if (f.correspondence) t += fmt::format(" {:>11.5g}", f.correspondence->mean_abs);
    if (f.colour) {
      const Vec3 p = f.colour->psnr();
      t += fmt::format(" {:>6.2f} {:>6.2f} {:>6.2f} {:>6.2f}", p[0], p[1], p[2], f.colour->delta_e());
    }
    t += "\n";
  }
  if (e.d1_psnr.frames)
    t += fmt::format(
        "PSNR (peak {}, worse direction): point-to-surface {} dB mean, D1 {:.2f} dB mean (sampling floor "
        "{:.2f} dB "
        "at {} samples per mesh), D2 {} dB mean\n",
        peak > 0 ? fmt::format("{:.6g}", peak) : "REF's diagonal",
        e.surface_psnr.frames ? show(e.surface_psnr.mean, "{:.2f}") : "inf", e.d1_psnr.mean, e.d1_floor.mean,
        e.frames.front().surface ? e.frames.front().surface->ref_samples : samples,
        e.d2_psnr.frames ? show(e.d2_psnr.mean, "{:.2f}") : "inf");
  if (colour)
    t += fmt::format(
        "colour (BT.709, 8-bit peak, worse direction): Y {:.2f} dB mean (lowest {:.2f}, frame {}), Cb "
        "{:.2f}, Cr "
        "{:.2f}, CIEDE2000 {:.2f}\n",
        e.colour_y_psnr.mean, e.colour_y_psnr.worst, ref.source_frame(e.colour_y_psnr.worst_frame),
        e.colour_cb_psnr.mean, e.colour_cr_psnr.mean, e.colour_delta_e.mean);
  if (!e.frames.empty())
    t += fmt::format(
        "lag (test vertices beyond {:.4g} of the reference surface): {} of {} frames have more than 0.1 %; "
        "worst frame {} ({:.2f} %); 99.9th percentile of |c2m| {:.4g} mean, {:.4g} worst (frame {})\n",
        e.frames.front().lag_bound, e.lagging_frames, e.frames.size(),
        ref.source_frame(e.lagging.worst_frame), 100.0 * e.lagging.worst, e.c2m_p999_abs.mean,
        e.c2m_p999_abs.worst, ref.source_frame(e.c2m_p999_abs.worst_frame));
  t += fmt::format(
      "units: {}; reference bbox diagonal {:.6g}; distances signed + outside the reference; {:.1f} s\n",
      report.units == "unknown" ? "mesh units" : report.units, e.ref_diagonal_frame0, e.seconds);
  return t;
}

}  // namespace tempomesh
