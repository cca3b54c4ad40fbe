// tempomesh eval: how far a test mesh or sequence is from a reference.
#include "commands.h"

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/eval/colour.h"
#include "tempomesh/eval/error_map.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/eval/plot.h"
#include "tempomesh/eval/render.h"
#include "tempomesh/eval/sequence_eval.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"
#include "tempomesh/io/sequence.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <sstream>

namespace tempomesh::cli {
namespace {

using nlohmann::json;

struct EvalArgs {
  std::vector<std::string> ref, test, gt;
  std::string frames, ref_frames, test_frames;
  std::size_t every = 1, ref_every = 0, test_every = 0;  // 0: --every's
  double fps = 30.0;
  std::string clip;
  std::size_t samples = 1000000;
  double density = 0.0;
  std::uint64_t seed = 1;
  double peak = 0.0;
  bool no_surface = false, no_colour = false;
  bool pseudo_normal = false;
  std::string error_map, error_map_by = "distance", histogram, plot, units, key_frames, key_frames_from;
  double map_scale = 0.0;
  bool json = false;
  OverwritePolicy overwrite;
  SequenceOptions ref_options, test_options;
  std::string picture, picture_view = "front";
  std::size_t picture_frame = 0;
  int picture_height = 768;
};

/// JSON number, or null for infinities (a mesh against itself has infinite PSNR).
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json stats_json(const DistanceStats& s, double diag) {
  return {{"mean", s.mean},
          {"std", s.stddev},
          {"mean_abs", s.mean_abs},
          {"rms", s.rms},
          {"max_abs", s.max_abs},
          {"count", s.count},
          {"fraction_of_diagonal",
           {{"mean", s.mean / diag},
            {"std", s.stddev / diag},
            {"mean_abs", s.mean_abs / diag},
            {"rms", s.rms / diag},
            {"max_abs", s.max_abs / diag}}}};
}

json frame_json(const FrameEvaluation& f) {
  const double d = f.ref_diagonal;
  json j = {{"ref_diagonal", d}, {"peak", f.peak}, {"c2m", stats_json(f.c2m, d)}};
  if (f.surface) {
    const SurfaceDistance& s = *f.surface;
    j["surface"] = {{"mean", s.mean()},
                    {"rms", s.rms()},
                    {"hausdorff", s.hausdorff()},
                    {"mean_test_to_ref", s.mean_test_to_ref},
                    {"mean_ref_to_test", s.mean_ref_to_test},
                    {"max_test_to_ref", s.max_test_to_ref},
                    {"max_ref_to_test", s.max_ref_to_test},
                    {"samples_ref", s.ref_samples},
                    {"samples_test", s.test_samples},
                    {"psnr_db", num(s.psnr(f.peak))},
                    {"fraction_of_diagonal",
                     {{"mean", s.mean() / d}, {"rms", s.rms() / d}, {"hausdorff", s.hausdorff() / d}}}};
  }
  for (const auto& [name, p] : {std::pair{"d1", f.d1}, std::pair{"d2", f.d2}}) {
    if (!p) continue;
    j[name] = {{"psnr_db", num(p->psnr)},
               {"mse", p->mse},
               {"mse_test_to_ref", p->mse_test_to_ref},
               {"mse_ref_to_test", p->mse_ref_to_test}};
  }
  if (f.d1) j["d1"]["floor_db"] = num(f.d1->floor);
  if (f.correspondence) j["correspondence"] = stats_json(*f.correspondence, d);
  if (f.colour) {
    auto direction = [](const ColourDirection& c) {
      return json{{"samples", c.samples},
                  {"y_psnr_db", c.psnr[0]},
                  {"cb_psnr_db", c.psnr[1]},
                  {"cr_psnr_db", c.psnr[2]},
                  {"delta_e2000", c.delta_e}};
    };
    const Vec3 p = f.colour->psnr();
    j["colour"] = {{"y_psnr_db", p[0]},
                   {"cb_psnr_db", p[1]},
                   {"cr_psnr_db", p[2]},
                   {"delta_e2000", f.colour->delta_e()},
                   {"ref_to_test", direction(f.colour->ref_to_test)},
                   {"test_to_ref", direction(f.colour->test_to_ref)}};
  }
  j["frame"] = f.frame;
  j["ref"] = f.reference;
  j["test"] = f.test;
  return j;
}

/// Mean over frames and worst frame, or null when no frame has the figure.
json over_json(const OverFrames& o) {
  if (o.frames == 0) return nullptr;
  return {{"mean_over_frames", o.mean}, {"worst", o.worst}, {"worst_frame", o.worst_frame}};
}

/// The same for a PSNR, whose worst is its lowest.
json lowest_json(const OverFrames& o) {
  if (o.frames == 0) return nullptr;
  return {{"mean_over_frames", o.mean}, {"lowest", o.worst}, {"lowest_frame", o.worst_frame}};
}

std::vector<std::size_t> parse_list(const std::string& s) {
  std::vector<std::size_t> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    std::size_t value = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (ec != std::errc() || end != item.data() + item.size())  // "-1", "1x", too large
      throw UsageError(fmt::format("--key-frames: '{}' is not a frame number", item));
    out.push_back(value);
  }
  return out;
}

/// The key frames a run made: a .tmv stream's (each segment's first frame) or those a `track
/// --json` or `encode --json` report marks (`per_frame[i].key`, at `per_frame[i].frame`).
std::vector<std::size_t> key_frames_from(const std::string& path) {
  if (std::filesystem::path(path).extension() == ".tmv") {
    std::vector<std::size_t> keys;
    const StreamReader reader = StreamReader::open(path);  // held: segments() refers into it
    for (const SegmentInfo& s : reader.segments()) keys.push_back(s.first_frame);
    return keys;
  }
  json report;
  try {
    report = json::parse(read_regular_file(path));
  } catch (const json::exception& e) {
    throw Error(fmt::format("{}: --key-frames-from: not JSON ({})", path, e.what()));
  }
  const auto frames = report.find("per_frame");
  if (!report.is_object() || frames == report.end() || !frames->is_array())
    throw Error(
        fmt::format("{}: --key-frames-from: expected a .tmv or the --json report of track or encode "
                    "(with per_frame)",
                    path));
  std::vector<std::size_t> keys;
  for (const json& f : *frames) {
    const auto key = f.find("key"), frame = f.find("frame");
    if (key == f.end() || !key->is_boolean() || frame == f.end() || !frame->is_number_unsigned())
      throw Error(fmt::format(
          "{}: --key-frames-from: a per_frame entry without a key flag and a frame number", path));
    if (key->get<bool>()) keys.push_back(frame->get<std::size_t>());
  }
  return keys;
}

std::string show(double v, const char* format) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("-");
}

void run_eval(const EvalArgs& args) {
  // --frames and --every choose the same frames of each sequence; --ref-frames, --ref-every,
  // --test-frames and --test-every one side's instead (the ground truth's are the reference's).
  auto side = [&](SequenceOptions so) {
    so.gltf.fps = args.fps;
    so.gltf.clip = args.clip;
    return so;
  };
  const bool own_ref = !args.ref_frames.empty(), own_test = !args.test_frames.empty();
  const std::string& ref_frames = own_ref ? args.ref_frames : args.frames;
  const std::size_t ref_every = args.ref_every ? args.ref_every : args.every;
  const char* ref_option = own_ref ? "--ref-frames" : "--frames";
  const Sequence ref = open_sequence(args.ref, side(args.ref_options), ref_frames, ref_every, ref_option),
                 test = open_sequence(
                     args.test, side(args.test_options), own_test ? args.test_frames : args.frames,
                     args.test_every ? args.test_every : args.every, own_test ? "--test-frames" : "--frames");
  std::unique_ptr<Sequence> gt;
  if (!args.gt.empty())
    gt = std::make_unique<Sequence>(open_sequence(args.gt, side({}), ref_frames, ref_every, ref_option));
  CompareOptions options;
  options.sampling.count = args.samples;
  options.sampling.density = args.density;
  options.sampling.seed = args.seed;
  options.peak = args.peak;
  options.surface = !args.no_surface;
  options.sign = args.pseudo_normal ? SignRule::pseudo_normal : SignRule::nearest_face;
  options.colour = !args.no_colour && !args.no_surface;
  std::vector<std::filesystem::path> planned;
  if (!args.error_map.empty())
    for (std::size_t f = 0; f < ref.size(); ++f)
      planned.push_back(numbered_path(args.error_map, ref.source_frame(f), ref.size()));
  if (!args.histogram.empty()) planned.emplace_back(args.histogram);
  if (!args.plot.empty()) planned.emplace_back(args.plot);
  if (!args.picture.empty()) {
    if (std::filesystem::path(args.picture).extension() != ".png")
      throw Error(fmt::format("{}: the picture is written as .png", args.picture));
    if (args.picture_frame >= ref.size())
      throw Error(
          fmt::format("--picture-frame {}: the sequences have {} frames", args.picture_frame, ref.size()));
    planned.emplace_back(args.picture);
  }
  RenderView view = RenderView::front;
  try {
    view = parse_render_view(args.picture_view);
  } catch (const Error& e) {
    throw UsageError(fmt::format("--picture-view: {}", e.what()));
  }
  // The plot's key frames, read before the work (a bad file fails at once).
  std::vector<std::size_t> marked = parse_list(args.key_frames);
  if (!args.key_frames_from.empty()) {
    const std::vector<std::size_t> more = key_frames_from(args.key_frames_from);
    marked.insert(marked.end(), more.begin(), more.end());
  }
  RunInputs inputs{{&ref, &test}, {}};
  if (gt) inputs.sequences.push_back(gt.get());
  check_outputs(planned, inputs, args.overwrite);
  OutputSet maps;  // the error maps, moved into place when the evaluation succeeded

  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("eval", ref.size());
  std::vector<double> all_c2m;
  PlotSeries s_mean{"C2M mean |d|", {}}, s_std{"C2M std", {}}, s_rms{"surface RMS", {}},
      s_corr{"correspondence mean", {}};
  const SequenceEvaluation evaluation = evaluate_sequence(
      ref, test, gt.get(), options, [&](const FrameEvaluation& f, const Comparison& c, const Mesh& tested) {
        if (!args.error_map.empty()) {
          const std::filesystem::path path =
              numbered_path(args.error_map, ref.source_frame(f.frame), ref.size());
          std::vector<FileContent> map;
          if (args.error_map_by == "colour") {  // CIEDE2000 per test vertex, green 0 to red at the scale
            const Mesh reference = ref.load(f.frame);
            if (!reference.has_texture() || !tested.has_texture())
              throw Error(fmt::format("frame {} ({} vs {}): --error-map-by colour needs a texture on both",
                                      f.frame, f.reference, f.test));
            const std::vector<double> de = vertex_colour_error(
                reference, load_texture(reference, f.reference), tested, load_texture(tested, f.test));
            map = format_error_map(path, tested, de, args.map_scale > 0 ? args.map_scale : 10.0, "ciede2000");
          } else {
            map = format_error_map(path, tested, c.c2m.distances,
                                   args.map_scale > 0 ? args.map_scale : 0.005 * f.ref_diagonal);
          }
          for (const FileContent& file : map) maps.write(file.path, file.bytes);
        }
        if (!args.histogram.empty())
          all_c2m.insert(all_c2m.end(), c.c2m.distances.begin(), c.c2m.distances.end());
        s_mean.values.push_back(f.c2m.mean_abs);
        s_std.values.push_back(f.c2m.stddev);
        s_rms.values.push_back(f.surface ? f.surface->rms() : std::numeric_limits<double>::quiet_NaN());
        if (f.correspondence) s_corr.values.push_back(f.correspondence->mean_abs);
        note(fmt::format("eval: frame {} ({} vs {}): C2M mean |d| {:.4g}, max {:.4g}{}", f.frame, f.reference,
                         f.test, f.c2m.mean_abs, f.c2m.max_abs,
                         f.d1 ? fmt::format(", point-to-surface {:.2f} dB, D1 {:.2f} dB (floor {:.2f})",
                                            f.surface->psnr(f.peak), f.d1->psnr, f.d1->floor)
                              : ""));
        bar.update(f.frame + 1);
      });
  bar.finish();
  const std::string units = args.units.empty() ? guess_units(evaluation.ref_diagonal_frame0) : args.units;
  const std::string unit_label = units == "unknown" ? "mesh units" : units;
  if (!args.histogram.empty()) {
    HistogramOptions ho;
    ho.title = ref.size() == 1 ? "Signed C2M distance, test vertices to reference"
                               : fmt::format("Signed C2M distance over {} frames", ref.size());
    ho.x_label = fmt::format("signed distance ({}; + outside the reference)", unit_label);
    write_histogram(args.histogram, all_c2m, ho);
  }
  if (!args.plot.empty()) {
    PlotOptions po;
    po.title = "Error per frame";
    po.y_label = fmt::format("distance ({})", unit_label);
    po.key_frames = marked;
    std::vector<PlotSeries> series = {s_mean, s_std};
    if (!args.no_surface) series.push_back(s_rms);
    if (!s_corr.values.empty()) series.push_back(s_corr);
    write_plot(args.plot, series, po);
  }
  if (!args.picture.empty()) {
    // Input and decoded frame from one camera, framed by the input's box.
    const Mesh r = ref.load(args.picture_frame), t = test.load(args.picture_frame);
    auto texture_of = [](const Mesh& m) {
      return m.has_texture() ? load_texture(m, "the picture's frame") : Image{};
    };
    RenderOptions ro;
    ro.view = view;
    ro.height = args.picture_height;
    const BoundingBox box = bounding_box(r);
    ro.box_min = box.min;
    ro.box_max = box.max;
    const Image picture =
        side_by_side(render_textured(r, texture_of(r), ro), render_textured(t, texture_of(t), ro));
    maps.write(args.picture, encode_png(picture));
  }
  maps.commit();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // A D1 within 1 dB of its sampling floor measures the sampling more than the meshes.
  std::vector<std::size_t> at_floor;
  for (const FrameEvaluation& f : evaluation.frames)
    if (f.d1 && std::isfinite(f.d1->psnr) && std::abs(f.d1->psnr - f.d1->floor) < 1.0)
      at_floor.push_back(f.frame);
  std::vector<std::string> warnings;
  if (!at_floor.empty()) {
    const FrameEvaluation& f = evaluation.frames[at_floor.front()];
    warnings.push_back(fmt::format(
        "D1 PSNR is within 1 dB of its sampling floor in {} of {} frames (frame {}, REF's {}: {:.2f} dB, "
        "floor "
        "{:.2f} dB at {} samples): it measures the sampling, not the meshes; use more --samples (4x: floor "
        "+6 dB) or read the point-to-surface PSNR",
        at_floor.size(), evaluation.frames.size(), f.frame, ref.source_frame(f.frame), f.d1->psnr,
        f.d1->floor, f.surface ? f.surface->ref_samples : args.samples));
  }
  for (const std::string& w : warnings) warn(w);

  if (args.json) {
    json summary = {{"frames", ref.size()},
                    {"units", units},
                    {"ref_diagonal_frame0", evaluation.ref_diagonal_frame0},
                    {"seconds", seconds},
                    {"c2m_mean_abs", over_json(evaluation.c2m_mean_abs)},
                    {"c2m_std", over_json(evaluation.c2m_std)},
                    {"c2m_max_abs", over_json(evaluation.c2m_max_abs)}};
    if (!args.no_surface) {
      summary["surface_rms"] = over_json(evaluation.surface_rms);
      summary["hausdorff"] = over_json(evaluation.hausdorff);
      summary["d1_psnr_db"] = lowest_json(evaluation.d1_psnr);
      if (evaluation.d1_psnr.frames) summary["d1_psnr_db"]["floor"] = lowest_json(evaluation.d1_floor);
      summary["d2_psnr_db"] = lowest_json(evaluation.d2_psnr);
      summary["surface_psnr_db"] = lowest_json(evaluation.surface_psnr);
      summary["d1_frames_at_floor"] = at_floor.size();
    }
    summary["warnings"] = warnings;
    if (gt) summary["correspondence_mean"] = over_json(evaluation.correspondence_mean);
    if (evaluation.colour_y_psnr.frames > 0) {
      summary["colour"] = {{"frames", evaluation.colour_y_psnr.frames},
                           {"y_psnr_db", lowest_json(evaluation.colour_y_psnr)},
                           {"cb_psnr_db", lowest_json(evaluation.colour_cb_psnr)},
                           {"cr_psnr_db", lowest_json(evaluation.colour_cr_psnr)},
                           {"delta_e2000", over_json(evaluation.colour_delta_e)}};
    } else {
      summary["colour"] = nullptr;
    }
    json frames = json::array();
    for (const FrameEvaluation& f : evaluation.frames) {
      frames.push_back(frame_json(f));
      frames.back()["ref_frame"] = ref.source_frame(f.frame);
      frames.back()["test_frame"] = test.source_frame(f.frame);
    }
    print_json(json{{"summary", summary}, {"per_frame", frames}});
    return;
  }
  const bool colour = evaluation.colour_y_psnr.frames > 0;
  std::printf("%6s %11s %11s %11s %11s %11s %11s %9s %9s %9s%s%s\n", "frame", "c2m mean", "c2m std",
              "c2m |d|", "c2m max", "surf rms", "hausdorff", "P2S dB", "D1 dB", "D2 dB",
              gt ? "   corr mean" : "", colour ? "   Y dB  Cb dB  Cr dB   dE00" : "");
  for (const FrameEvaluation& f : evaluation.frames) {
    const bool s = f.surface.has_value();
    std::printf(
        "%6zu %11.5g %11.5g %11.5g %11.5g %11s %11s %9s %9s %9s", ref.source_frame(f.frame), f.c2m.mean,
        f.c2m.stddev, f.c2m.mean_abs, f.c2m.max_abs, s ? show(f.surface->rms(), "{:.5g}").c_str() : "-",
        s ? show(f.surface->hausdorff(), "{:.5g}").c_str() : "-",
        s ? show(f.surface->psnr(f.peak), "{:.2f}").c_str() : "-",
        f.d1 ? show(f.d1->psnr, "{:.2f}").c_str() : "-", f.d2 ? show(f.d2->psnr, "{:.2f}").c_str() : "-");
    if (f.correspondence) std::printf(" %11.5g", f.correspondence->mean_abs);
    if (f.colour) {
      const Vec3 p = f.colour->psnr();
      std::printf(" %6.2f %6.2f %6.2f %6.2f", p[0], p[1], p[2], f.colour->delta_e());
    }
    std::printf("\n");
  }
  if (evaluation.d1_psnr.frames)
    std::printf(
        "PSNR (peak %s, worse direction): point-to-surface %s dB mean, D1 %.2f dB mean (sampling floor "
        "%.2f dB at %zu samples per mesh), D2 %s dB mean\n",
        args.peak > 0 ? fmt::format("{:.6g}", args.peak).c_str() : "REF's diagonal",
        evaluation.surface_psnr.frames ? show(evaluation.surface_psnr.mean, "{:.2f}").c_str() : "inf",
        evaluation.d1_psnr.mean, evaluation.d1_floor.mean,
        evaluation.frames.front().surface ? evaluation.frames.front().surface->ref_samples : args.samples,
        evaluation.d2_psnr.frames ? show(evaluation.d2_psnr.mean, "{:.2f}").c_str() : "inf");
  if (colour)
    std::printf(
        "colour (BT.709, 8-bit peak, worse direction): Y %.2f dB mean (lowest %.2f, frame %zu), "
        "Cb %.2f, Cr %.2f, CIEDE2000 %.2f\n",
        evaluation.colour_y_psnr.mean, evaluation.colour_y_psnr.worst,
        ref.source_frame(evaluation.colour_y_psnr.worst_frame), evaluation.colour_cb_psnr.mean,
        evaluation.colour_cr_psnr.mean, evaluation.colour_delta_e.mean);
  std::printf("units: %s; reference bbox diagonal %.6g; distances signed + outside the reference; %.1f s\n",
              unit_label.c_str(), evaluation.ref_diagonal_frame0, seconds);
}

}  // namespace

void add_eval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Measure TEST against REF (meshes or sequences, paired frame by frame): cloud-to-mesh\n"
      "distance of TEST's vertices (as CloudCompare's C2M), symmetric surface distance and\n"
      "Hausdorff over dense samples, MPEG D1/D2 PSNR, and with --gt the correspondence error.");
  cmd->add_option(
         "--ref", args->ref,
         "Reference mesh or sequence (the original frames): a folder, a printf pattern, mesh files in "
         "order or an animated glTF")
      ->required();
  cmd->add_option("--test", args->test, "Test mesh or sequence (e.g. decoded frames), likewise")->required();
  cmd->add_option("--gt", args->gt,
                  "Ground truth: meshes whose vertex i is where TEST's vertex i should be (frames chosen as "
                  "REF's)");
  add_frame_selection(cmd, args->frames, args->every);
  cmd->add_option("--ref-frames", args->ref_frames, "REF's frames A-B instead of --frames' (and GT's)");
  cmd->add_option("--ref-every", args->ref_every, "Every N-th of REF's instead of --every's (and GT's)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->add_option("--test-frames", args->test_frames, "TEST's frames A-B instead of --frames'");
  cmd->add_option("--test-every", args->test_every, "Every N-th of TEST's instead of --every's")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->add_option("--fps", args->fps, "The rate an animated glTF is baked at")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1000.0));
  cmd->add_option("--clip", args->clip, "An animated glTF's clip (name or index; default: the first)");
  cmd->add_option("--samples", args->samples,
                  "Surface samples per mesh (D1's sampling floor rises 6 dB per 4x; the point-to-surface "
                  "PSNR and the distances hardly move)")
      ->capture_default_str()
      ->check(CLI::Range(1000, 200000000));
  cmd->add_option("--density", args->density, "Samples per unit area (overrides --samples)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "Sampling seed")->capture_default_str();
  cmd->add_option("--peak", args->peak, "PSNR peak (default: REF's bounding-box diagonal)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-surface", args->no_surface, "Only C2M (no sampling, no PSNR, no colour)");
  cmd->add_option(
      "--picture", args->picture,
      "Also write FILE.png: frame --picture-frame of REF (left) and TEST (right), textured, from one "
      "camera (orthographic, framed by REF's box)");
  cmd->add_option("--picture-frame", args->picture_frame,
                  "Frame of the picture, counted among the frames compared (0: the first pair)")
      ->capture_default_str();
  cmd->add_option("--picture-view", args->picture_view,
                  "Camera of the picture: front (looking along -Z), back, left, right")
      ->capture_default_str();
  cmd->add_option("--picture-height", args->picture_height, "Picture height, pixels")
      ->capture_default_str()
      ->check(CLI::Range(8, 8192));
  cmd->add_option(
      "--ref-textures", args->ref_options.textures,
      "The reference frames' textures (folder or pattern, one per frame; default: what the files name)");
  cmd->add_flag("--ref-uv-from-top", args->ref_options.read.uv_from_top,
                "The reference files count v from the top of the image (Liam's Draco files)");
  cmd->add_option("--test-textures", args->test_options.textures, "The test frames' textures, likewise");
  cmd->add_flag("--test-uv-from-top", args->test_options.read.uv_from_top, "Likewise for the test files");
  cmd->add_flag("--no-colour", args->no_colour,
                "No colour error (by default measured where both frames have a texture: Y/Cb/Cr PSNR and "
                "CIEDE2000, both directions, the worse reported)");
  cmd->add_flag("--pseudo-normal-sign", args->pseudo_normal,
                "Sign C2M by the nearest feature's pseudo-normal (exact inside/outside) instead of the\n"
                "nearest face's normal (CloudCompare's rule)");
  cmd->add_option("--error-map", args->error_map,
                  "Write TEST coloured by signed C2M distance, with the value itself as a scalar field "
                  "(signed_distance, or ciede2000 by colour; .ply; %05d or _NNNNN per frame)");
  cmd->add_option("--error-map-by", args->error_map_by,
                  "What the error map shows: distance (signed C2M, blue - green - red) or colour (CIEDE2000 "
                  "of each test vertex's texture colour against REF's nearest point, green 0 to red)")
      ->check(CLI::IsMember({"distance", "colour"}));
  cmd->add_option(
         "--map-scale", args->map_scale,
         "Where the error map saturates: a distance (default 0.5% of REF's diagonal), or a CIEDE2000 "
         "difference with --error-map-by colour (default 10)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--histogram", args->histogram, "Write the signed C2M histogram (.png or .svg)");
  CLI::Option* plot = cmd->add_option("--plot", args->plot, "Write the error per frame (.png or .svg)");
  cmd->add_option("--key-frames", args->key_frames,
                  "Frames to mark on the plot, comma-separated (counted among the frames compared)")
      ->needs(plot);
  cmd->add_option("--key-frames-from", args->key_frames_from,
                  "Also mark the key frames of a stream (.tmv: each segment's first frame) or of a `track "
                  "--json` / `encode --json` report (its per_frame keys), counted as that run's frames")
      ->needs(plot);
  cmd->add_option("--units", args->units,
                  "Name of the length unit for reports (default: guessed from the size)");
  cmd->add_flag("--json", args->json, "Print a JSON report (summary and per frame) on stdout");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_eval(*args); });
}

}  // namespace tempomesh::cli
