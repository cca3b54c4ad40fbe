// tempomesh eval: how far a test mesh or sequence is from a reference.
#include "commands.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/eval/error_map.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/eval/plot.h"
#include "tempomesh/io/sequence.h"

#include <fmt/format.h>
#include <fmt/printf.h>
#include <nlohmann/json.hpp>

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
  std::string ref, test, gt;
  std::size_t samples = 200000;
  double density = 0.0;
  std::uint64_t seed = 1;
  double peak = 0.0;
  bool no_surface = false;
  bool pseudo_normal = false;
  std::string error_map, histogram, plot, units, key_frames;
  double map_scale = 0.0;
  bool json = false;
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

json comparison_json(const Comparison& c) {
  const double d = c.ref_diagonal;
  json j = {{"ref_diagonal", d}, {"peak", c.peak}, {"c2m", stats_json(c.c2m.stats, d)}};
  if (c.surface) {
    const SurfaceDistance& s = *c.surface;
    j["surface"] = {{"mean", s.mean()},
                    {"rms", s.rms()},
                    {"hausdorff", s.hausdorff()},
                    {"mean_test_to_ref", s.mean_test_to_ref},
                    {"mean_ref_to_test", s.mean_ref_to_test},
                    {"max_test_to_ref", s.max_test_to_ref},
                    {"max_ref_to_test", s.max_ref_to_test},
                    {"samples_ref", s.ref_samples},
                    {"samples_test", s.test_samples},
                    {"fraction_of_diagonal",
                     {{"mean", s.mean() / d}, {"rms", s.rms() / d}, {"hausdorff", s.hausdorff() / d}}}};
  }
  for (const auto& [name, p] : {std::pair{"d1", c.d1}, std::pair{"d2", c.d2}}) {
    if (!p) continue;
    j[name] = {{"psnr_db", num(p->psnr)},
               {"mse", p->mse},
               {"mse_test_to_ref", p->mse_test_to_ref},
               {"mse_ref_to_test", p->mse_ref_to_test}};
  }
  if (c.correspondence) j["correspondence"] = stats_json(*c.correspondence, d);
  return j;
}

/// Output path of frame i: a printf pattern is filled in; otherwise a
/// sequence gets _00000 before the extension and a single pair the path itself.
std::string frame_path(const std::string& path, std::size_t i, std::size_t frames) {
  if (path.find('%') != std::string::npos) return fmt::sprintf(path, static_cast<int>(i));
  if (frames == 1) return path;
  const std::filesystem::path p(path);
  return (p.parent_path() / fmt::format("{}_{:05d}{}", p.stem().string(), i, p.extension().string()))
      .string();
}

std::vector<std::size_t> parse_list(const std::string& s) {
  std::vector<std::size_t> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    try {
      out.push_back(static_cast<std::size_t>(std::stoul(item)));
    } catch (const std::exception&) {
      throw Error(fmt::format("--key-frames: '{}' is not a frame number", item));
    }
  }
  return out;
}

void run_eval(const EvalArgs& a) {
  const Sequence ref = Sequence::open(a.ref), test = Sequence::open(a.test);
  std::unique_ptr<Sequence> gt;
  if (!a.gt.empty()) gt = std::make_unique<Sequence>(Sequence::open(a.gt));
  if (ref.size() != test.size()) {
    throw Error(fmt::format("{} has {} frames but {} has {}: sequences are paired frame by frame", a.ref,
                            ref.size(), a.test, test.size()));
  }
  if (gt && gt->size() != test.size()) {
    throw Error(fmt::format("{} has {} frames but {} has {}", a.gt, gt->size(), a.test, test.size()));
  }
  CompareOptions options;
  options.sampling.count = a.samples;
  options.sampling.density = a.density;
  options.sampling.seed = a.seed;
  options.peak = a.peak;
  options.surface = !a.no_surface;
  options.sign = a.pseudo_normal ? SignRule::pseudo_normal : SignRule::nearest_face;

  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("eval", ref.size());
  json frames = json::array();
  std::vector<double> all_c2m;
  PlotSeries s_mean{"C2M mean |d|", {}}, s_std{"C2M std", {}}, s_rms{"surface RMS", {}},
      s_corr{"correspondence mean", {}};
  std::string units = a.units;
  double diag0 = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const Mesh r = ref.load(i), t = test.load(i);
    Mesh g;
    if (gt) g = gt->load(i);
    Comparison c;
    try {
      c = compare(r, t, options, gt ? &g : nullptr);
    } catch (const MeshError& e) {
      throw Error(fmt::format("frame {} ({} vs {}): {}", i, ref.frame_name(i), test.frame_name(i), e.what()));
    }
    if (i == 0) {
      diag0 = c.ref_diagonal;
      if (units.empty()) units = guess_units(diag0);
    }
    json j = comparison_json(c);
    j["frame"] = i;
    j["ref"] = ref.frame_name(i);
    j["test"] = test.frame_name(i);
    frames.push_back(std::move(j));
    if (!a.error_map.empty()) {
      const double scale = a.map_scale > 0 ? a.map_scale : 0.005 * c.ref_diagonal;
      write_error_map(frame_path(a.error_map, i, ref.size()), t, c.c2m.distances, scale);
    }
    if (!a.histogram.empty()) all_c2m.insert(all_c2m.end(), c.c2m.distances.begin(), c.c2m.distances.end());
    s_mean.values.push_back(c.c2m.stats.mean_abs);
    s_std.values.push_back(c.c2m.stats.stddev);
    s_rms.values.push_back(c.surface ? c.surface->rms() : std::numeric_limits<double>::quiet_NaN());
    if (c.correspondence) s_corr.values.push_back(c.correspondence->mean_abs);
    bar.update(i + 1);
  }
  bar.finish();
  const std::string unit_label = units == "unknown" ? "mesh units" : units;
  if (!a.histogram.empty()) {
    HistogramOptions ho;
    ho.title = ref.size() == 1 ? "Signed C2M distance, test vertices to reference"
                               : fmt::format("Signed C2M distance over {} frames", ref.size());
    ho.x_label = fmt::format("signed distance ({}; + outside the reference)", unit_label);
    write_histogram(a.histogram, all_c2m, ho);
  }
  if (!a.plot.empty()) {
    PlotOptions po;
    po.title = "Error per frame";
    po.y_label = fmt::format("distance ({})", unit_label);
    po.key_frames = parse_list(a.key_frames);
    std::vector<PlotSeries> series = {s_mean, s_std};
    if (!a.no_surface) series.push_back(s_rms);
    if (!s_corr.values.empty()) series.push_back(s_corr);
    write_plot(a.plot, series, po);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // Summary: mean over frames and the worst frame of each headline figure.
  auto over = [&](const char* group, const char* key) {
    double sum = 0.0, worst = -std::numeric_limits<double>::infinity();
    std::size_t n = 0, worst_frame = 0;
    for (const auto& f : frames) {
      if (!f.contains(group) || f[group][key].is_null()) continue;
      const double v = f[group][key].get<double>();
      sum += v;
      ++n;
      if (v > worst) {
        worst = v;
        worst_frame = f["frame"].get<std::size_t>();
      }
    }
    return n ? json{{"mean_over_frames", sum / static_cast<double>(n)},
                    {"worst", worst},
                    {"worst_frame", worst_frame}}
             : json(nullptr);
  };
  json summary = {{"frames", ref.size()},
                  {"units", units},
                  {"ref_diagonal_frame0", diag0},
                  {"seconds", seconds},
                  {"c2m_mean_abs", over("c2m", "mean_abs")},
                  {"c2m_std", over("c2m", "std")},
                  {"c2m_max_abs", over("c2m", "max_abs")}};
  if (!a.no_surface) {
    summary["surface_rms"] = over("surface", "rms");
    summary["hausdorff"] = over("surface", "hausdorff");
    // PSNR: the worst frame is the lowest.
    double lo = std::numeric_limits<double>::infinity(), sum = 0.0;
    std::size_t n = 0;
    for (const auto& f : frames) {
      if (f["d1"]["psnr_db"].is_null()) continue;
      const double v = f["d1"]["psnr_db"].get<double>();
      lo = std::min(lo, v);
      sum += v;
      ++n;
    }
    summary["d1_psnr_db"] =
        n ? json{{"mean_over_frames", sum / static_cast<double>(n)}, {"lowest", lo}} : json(nullptr);
  }
  if (gt) summary["correspondence_mean"] = over("correspondence", "mean_abs");

  if (a.json) {
    std::printf("%s\n", json{{"summary", summary}, {"per_frame", frames}}.dump(2).c_str());
    return;
  }
  auto show = [](const json& v, const char* fmt_str) {
    return v.is_null() ? std::string("-") : fmt::format(fmt::runtime(fmt_str), v.get<double>());
  };
  std::printf("%6s %11s %11s %11s %11s %11s %11s %9s %9s%s\n", "frame", "c2m mean", "c2m std", "c2m |d|",
              "c2m max", "surf rms", "hausdorff", "D1 dB", "D2 dB", gt ? "   corr mean" : "");
  for (const auto& f : frames) {
    const bool s = f.contains("surface");
    std::printf("%6zu %11.5g %11.5g %11.5g %11.5g %11s %11s %9s %9s", f["frame"].get<std::size_t>(),
                f["c2m"]["mean"].get<double>(), f["c2m"]["std"].get<double>(),
                f["c2m"]["mean_abs"].get<double>(), f["c2m"]["max_abs"].get<double>(),
                s ? show(f["surface"]["rms"], "{:.5g}").c_str() : "-",
                s ? show(f["surface"]["hausdorff"], "{:.5g}").c_str() : "-",
                s ? show(f["d1"]["psnr_db"], "{:.2f}").c_str() : "-",
                s ? show(f["d2"]["psnr_db"], "{:.2f}").c_str() : "-");
    if (gt) std::printf(" %11.5g", f["correspondence"]["mean_abs"].get<double>());
    std::printf("\n");
  }
  std::printf("units: %s; reference bbox diagonal %.6g; distances signed + outside the reference; %.1f s\n",
              unit_label.c_str(), diag0, seconds);
}

}  // namespace

void add_eval(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Measure TEST against REF (meshes or sequences, paired frame by frame): cloud-to-mesh\n"
      "distance of TEST's vertices (as CloudCompare's C2M), symmetric surface distance and\n"
      "Hausdorff over dense samples, MPEG D1/D2 PSNR, and with --gt the correspondence error.");
  cmd->add_option("--ref", a->ref, "Reference mesh or sequence (the original frames)")->required();
  cmd->add_option("--test", a->test, "Test mesh or sequence (e.g. decoded frames)")->required();
  cmd->add_option("--gt", a->gt, "Ground truth: meshes whose vertex i is where TEST's vertex i should be");
  cmd->add_option("--samples", a->samples, "Surface samples per mesh")
      ->capture_default_str()
      ->check(CLI::Range(1000, 200000000));
  cmd->add_option("--density", a->density, "Samples per unit area (overrides --samples)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", a->seed, "Sampling seed")->capture_default_str();
  cmd->add_option("--peak", a->peak, "PSNR peak (default: REF's bounding-box diagonal)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-surface", a->no_surface, "Only C2M (no sampling, no PSNR)");
  cmd->add_flag("--pseudo-normal-sign", a->pseudo_normal,
                "Sign C2M by the nearest feature's pseudo-normal (exact inside/outside) instead of the\n"
                "nearest face's normal (CloudCompare's rule)");
  cmd->add_option("--error-map", a->error_map,
                  "Write TEST coloured by signed C2M distance (.ply; %05d or _NNNNN per frame)");
  cmd->add_option("--map-scale", a->map_scale,
                  "Distance at which the error map saturates (default 0.5% of REF's diagonal)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--histogram", a->histogram, "Write the signed C2M histogram (.png or .svg)");
  cmd->add_option("--plot", a->plot, "Write the error per frame (.png or .svg)");
  cmd->add_option("--key-frames", a->key_frames, "Frames to mark on the plot, comma-separated");
  cmd->add_option("--units", a->units,
                  "Name of the length unit for reports (default: guessed from the size)");
  cmd->add_flag("--json", a->json, "Print a JSON report (summary and per frame) on stdout");
  cmd->callback([a] { run_eval(*a); });
}

}  // namespace tempomesh::cli
