// tempomesh eval: how far a test mesh, sequence, stream or package is from a reference
// (pipeline/evaluate.h).
#include "commands.h"

#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/pipeline/evaluate.h"
#include "tempomesh/pipeline/report.h"

#include <fmt/format.h>

#include <charconv>
#include <memory>
#include <optional>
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
  std::size_t samples = 0, rendition = 0;  ///< samples 0: kPairSamples or kSequenceSamples
  double density = 0.0;
  std::uint64_t seed = 1;
  double peak = 0.0;
  double lag_bound = 0.0;  ///< 0: four of a stream's tolerances, else 0.1 % of REF's diagonal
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

/// The sequences of an evaluation: the reference (and ground truth) and the frames under test,
/// a sequence's files or (one .tmv or package) a decoded stream's.
struct EvalInputs {
  Sequence ref;
  std::unique_ptr<Sequence> gt, test;
  std::optional<FrameSource> stream;
  TestFrames frames;
};

EvalInputs open_inputs(const EvalArgs& args) {
  // --frames and --every choose the same frames of each side; --ref-frames, --ref-every,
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
  EvalInputs in{
      open_sequence(args.ref, side(args.ref_options), ref_frames, ref_every, ref_option), {}, {}, {}, {}};
  if (!args.gt.empty())
    in.gt = std::make_unique<Sequence>(open_sequence(args.gt, side({}), ref_frames, ref_every, ref_option));
  const std::string& test_frames = own_test ? args.test_frames : args.frames;
  const std::size_t every = args.test_every ? args.test_every : args.every;
  const char* test_option = own_test ? "--test-frames" : "--frames";
  const std::string& test = args.test[0];
  if (args.test.size() > 1 || (std::filesystem::path(test).extension() != ".tmv" && !is_package(test))) {
    in.test = std::make_unique<Sequence>(
        open_sequence(args.test, side(args.test_options), test_frames, every, test_option));
    in.frames.sequence = in.test.get();
    return in;
  }
  const FrameRange range = frame_range_option(test_frames, test_option);
  in.stream.emplace(FrameSource::open(test, {args.rendition, !args.no_colour, false, every, 0}));
  in.frames.source = &*in.stream;
  in.frames.first = range.first;
  const std::size_t n = in.stream->info().frames;
  const std::size_t available = range.first < n ? (std::min(range.last, n - 1) - range.first) / every + 1 : 0;
  if (available != in.ref.size())
    throw Error(fmt::format("{} has {} frames but {} has {}: sequences are paired frame by frame",
                            in.ref.source(), in.ref.size(), test, available));
  return in;
}

std::vector<std::size_t> parse_list(const std::string& s) {
  std::vector<std::size_t> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) {
    if (item.empty()) continue;
    std::size_t value = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (ec != std::errc() || end != item.data() + item.size())  // "-1", "1x", too large
      throw UsageError(fmt::format("--key-frames: '{}' is not a frame number", item));
    out.push_back(value);
  }
  return out;
}

/// Surface samples per mesh by default: for one pair of meshes, enough that D1 on a default
/// stream is off its sampling floor; for a sequence, a fifth of that, so that a minute's
/// capture is measured in well under a minute (D1 then sits near its floor, which is reported:
/// read the point-to-surface PSNR, which has none, or ask for more).
constexpr std::size_t kPairSamples = 1000000, kSequenceSamples = 200000;

EvaluateOptions evaluate_options(const EvalArgs& args, std::size_t frames) {
  EvaluateOptions o;
  o.compare.sampling.count = args.samples > 0 ? args.samples : frames > 1 ? kSequenceSamples : kPairSamples;
  o.compare.sampling.density = args.density;
  o.compare.sampling.seed = args.seed;
  o.compare.peak = args.peak;
  o.compare.surface = !args.no_surface;
  o.compare.sign = args.pseudo_normal ? SignRule::pseudo_normal : SignRule::nearest_face;
  o.compare.colour = !args.no_colour && !args.no_surface;
  o.error_map = args.error_map;
  o.error_map_by = args.error_map_by == "colour" ? ErrorMapBy::colour : ErrorMapBy::distance;
  o.map_scale = args.map_scale;
  o.histogram = args.histogram;
  o.plot = args.plot;
  o.picture = args.picture;
  o.picture_frame = args.picture_frame;
  o.picture_height = args.picture_height;
  o.units = args.units;
  try {
    o.picture_view = parse_render_view(args.picture_view);
  } catch (const Error& e) {
    throw UsageError(fmt::format("--picture-view: {}", e.what()));
  }
  // The plot's key frames, read before the work (a bad file fails at once).
  o.key_frames = parse_list(args.key_frames);
  if (!args.key_frames_from.empty())
    for (std::size_t k : key_frames_of(args.key_frames_from)) o.key_frames.push_back(k);
  return o;
}

void run_eval(const EvalArgs& args) {
  EvalInputs in = open_inputs(args);
  EvaluateOptions options = evaluate_options(args, in.ref.size());
  // The lag check: beyond what the coding allows, a stream's parts that the tracking lost.
  if (args.lag_bound > 0)
    options.compare.lag_bound = args.lag_bound;
  else if (in.stream && in.stream->info().tolerance > 0)
    options.compare.lag_bound = kLagTolerances * in.stream->info().tolerance;
  RunInputs inputs{{&in.ref}, {}};
  if (in.test) inputs.sequences.push_back(in.test.get());
  if (in.gt) inputs.sequences.push_back(in.gt.get());
  if (in.stream && !in.stream->info().package) inputs.files.emplace_back(args.test[0]);
  check_outputs(evaluate_outputs(in.ref, options), inputs, args.overwrite);
  ProgressBar bar("eval", in.ref.size());
  const EvaluateReport r = evaluate(in.ref, in.frames, in.gt.get(), options, [&](const FrameEvaluation& f) {
    note(fmt::format("eval: frame {} ({} vs {}): C2M mean |d| {:.4g}, max {:.4g}{}", f.frame, f.reference,
                     f.test, f.c2m.mean_abs, f.c2m.max_abs,
                     f.d1 ? fmt::format(", point-to-surface {:.2f} dB, D1 {:.2f} dB (floor {:.2f})",
                                        f.surface->psnr(f.peak), f.d1->psnr, f.d1->floor)
                          : ""));
    bar.update(f.frame + 1);
  });
  bar.finish();
  for (const std::string& w : r.warnings) warn(w);
  if (!args.json)
    return print_text(
        evaluation_text(r, in.ref, in.gt != nullptr, args.peak, options.compare.sampling.count));
  json j = evaluation_json(r.evaluation, !args.no_surface);
  j["summary"].update({{"units", r.units}, {"seconds", r.evaluation.seconds}, {"warnings", r.warnings}});
  if (!args.no_surface) j["summary"]["d1_frames_at_floor"] = r.at_floor.size();
  if (in.gt && !j["summary"].contains("correspondence_mean")) j["summary"]["correspondence_mean"] = nullptr;
  for (json& f : j["per_frame"]) {
    const auto i = f["frame"].get<std::size_t>();
    f["ref_frame"] = in.ref.source_frame(i);
    f["test_frame"] = in.frames.frame(i);
  }
  print_json(j);
}

}  // namespace

void add_eval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Measure TEST against REF (paired frame by frame): cloud-to-mesh distance of TEST's vertices\n"
      "(as CloudCompare's C2M), symmetric surface distance and Hausdorff over dense samples, MPEG D1/D2\n"
      "PSNR, colour, and with --gt the correspondence error. TEST may be a stream or a package, decoded.");
  cmd->add_option(
         "--ref", args->ref,
         "Reference mesh or sequence (the original frames): a folder, a printf pattern, mesh files in "
         "order or an animated glTF")
      ->required();
  cmd->add_option(
         "--test", args->test,
         "Test mesh or sequence (e.g. decoded frames), likewise; or a .tmv stream or a package (its folder, "
         "manifest or URL), decoded with its texture track")
      ->required();
  cmd->add_option("--rendition", args->rendition, "A packaged TEST's rendition (0: the finest)")
      ->capture_default_str();
  cmd->add_option(
      "--gt", args->gt,
      "Ground truth: meshes whose vertex i is where TEST's vertex i should be (frames chosen as REF's)");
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
  cmd->add_option(
         "--samples", args->samples,
         "Surface samples per mesh (D1's sampling floor rises 6 dB per 4x; the point-to-surface PSNR and "
         "the distances hardly move); 0: 1000000 for a pair of meshes, 200000 a frame for sequences")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& v) {
            std::size_t n = 0;
            const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
            const bool number = ec == std::errc() && end == v.data() + v.size();
            return number && (n == 0 || (n >= 1000 && n <= 200000000))
                       ? std::string()
                       : std::string("0, or 1000 to 200000000");
          },
          "0 or 1000..200000000"));
  cmd->add_option("--density", args->density, "Samples per unit area (overrides --samples)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "Sampling seed")->capture_default_str();
  cmd->add_option("--peak", args->peak, "PSNR peak (default: REF's bounding-box diagonal)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--lag-bound", args->lag_bound,
                  "The lag check: a TEST vertex farther than this from REF's surface lags (default: four of "
                  "a stream's tolerances; else 0.1 % of REF's diagonal, four default tolerances)")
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
  cmd->add_option(
         "--error-map-by", args->error_map_by,
         "What the error map shows: distance (signed C2M, blue - green - red) or colour (CIEDE2000 of each "
         "test vertex's texture colour against REF's nearest point, green 0 to red)")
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
  cmd->add_option(
         "--key-frames-from", args->key_frames_from,
         "Also mark the key frames of a stream (.tmv: each segment's first frame) or of a `track --json` / "
         "`encode --json` report (its per_frame keys), counted as that run's frames")
      ->needs(plot);
  cmd->add_option("--units", args->units,
                  "Name of the length unit for reports (default: guessed from the size)");
  cmd->add_flag("--json", args->json, "Print a JSON report (summary and per frame) on stdout");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_eval(*args); });
}

}  // namespace tempomesh::cli
