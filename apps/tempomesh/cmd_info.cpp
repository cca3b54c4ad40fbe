// tempomesh info: what a mesh file, a sequence, a stream or a package holds.
#include "commands.h"

#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/io/summary.h"
#include "tempomesh/pipeline/report.h"
#include "tempomesh/pipeline/source.h"

#include <fmt/format.h>

#include <cmath>
#include <memory>

namespace tempomesh::cli {
namespace {

using nlohmann::json;

struct InfoArgs {
  InputArgs input;
  bool json = false;
  bool per_frame = false;
};

std::string box_text(const json& b) {
  return fmt::format("{:.6g} {:.6g} {:.6g} .. {:.6g} {:.6g} {:.6g}", b["min"][0].get<double>(),
                     b["min"][1].get<double>(), b["min"][2].get<double>(), b["max"][0].get<double>(),
                     b["max"][1].get<double>(), b["max"][2].get<double>());
}

std::string line(const char* key, const std::string& value) {
  return fmt::format("  {:<22} {}\n", key, value);
}

/// A stream's description as text (its JSON, source_json).
std::string stream_text(const json& j) {
  const auto frames = j["frames"].get<std::uint32_t>();
  const double per_frame = j["bytes_per_frame"].get<double>();
  std::string t = fmt::format("{}  (.tmv {}, {} frames at {} fps, {} segments{})\n",
                              j["input"].get<std::string>(), j["version"].get<std::string>(), frames,
                              j["fps"].get<double>(), j["segments"].get<std::uint32_t>(),
                              j["indexed"].get<bool>() ? "" : ", index missing: segments found by scanning");
  t += line("bytes", fmt::format("{} ({:.1f} KB per frame, {:.0f} kbit/s)", j["bytes"].get<std::uint64_t>(),
                                 per_frame / 1000.0, j["kbit_per_second"].get<double>()));
  t += line("tolerance", fmt::format("{:.6g}{}", j["tolerance"].get<double>(),
                                     unit_suffix(j["units"].get<std::string>())));
  t += line("bbox", box_text(j["bbox"]));
  t += line("UVs", j["uvs"].get<bool>() ? "yes" : "no");
  const json& tex = j["texture"];
  t += line("texture track",
            tex.is_null() ? "none"
                          : fmt::format("{} {}x{}, {} bytes ({:.0f} kbit/s), one closed GOP per segment",
                                        tex["codec"].get<std::string>(), tex["width"].get<int>(),
                                        tex["height"].get<int>(), tex["bytes"].get<std::uint64_t>(),
                                        tex["kbit_per_second"].get<double>()));
  if (const json& c = j["chunk"]; !c.is_null()) {
    const auto first = c["first_input_frame"].get<std::uint64_t>(), step = c["step"].get<std::uint64_t>();
    t += line("chunk", fmt::format("input frames {}-{}{} of {} (joins with `tempomesh concat`)", first,
                                   first + step * (frames > 0 ? frames - 1 : 0),
                                   step > 1 ? fmt::format(" every {}", step) : "",
                                   c["input_frames"].get<std::uint64_t>()));
  }
  for (const json& f : j["texture_files"])
    t += line("texture file", f["path"].get<std::string>() +
                                  (f["found"].get<bool>() ? "" : " (not found: copy it beside the stream)"));
  t += fmt::format("\n  {:>7} {:>11} {:>9} {:>7} {:>7} {:>9} {:>9}\n", "segment", "frames", "bytes", "KB/fr",
                   "key v", "key f", "offset");
  for (const json& s : j["per_segment"]) {
    const auto first = s["first_frame"].get<std::uint32_t>(), count = s["frames"].get<std::uint32_t>();
    t += fmt::format("  {:>7} {:>11} {:>9} {:>7.1f} {:>7} {:>9} {:>9}\n", s["segment"].get<std::size_t>(),
                     fmt::format("{}-{}", first, first + count - 1), s["bytes"].get<std::uint32_t>(),
                     s["bytes"].get<double>() / count / 1000.0, s["key_vertices"].get<std::uint32_t>(),
                     s["key_faces"].get<std::uint32_t>(), s["offset"].get<std::uint64_t>());
  }
  return t;
}

/// A package's description as text.
std::string package_text(const json& j) {
  std::string t =
      fmt::format("{}  (package {}, {} frames at {} fps in {} groups)\n", j["input"].get<std::string>(),
                  j["version"].get<std::string>(), j["frames"].get<std::size_t>(), j["fps"].get<double>(),
                  j["groups"].get<std::size_t>());
  t += line("bbox", box_text(j["bbox"]));
  for (const json& r : j["renditions"])
    t += line(
        ("rendition " + r["id"].get<std::string>()).c_str(),
        fmt::format("{:.0f} kbit/s at peak ({:.0f} on average), {} key vertices, tolerance {:.3g}{}{}",
                    r["bandwidth_bps"].get<double>() / 1000.0,
                    r["average_bandwidth_bps"].get<double>() / 1000.0, r["key_vertices"].get<std::uint64_t>(),
                    r["tolerance"].get<double>(), unit_suffix(j["units"].get<std::string>()),
                    r["texture"].is_null()
                        ? ""
                        : fmt::format(", {} {}x{}", r["texture"]["codec"].get<std::string>(),
                                      r["texture"]["width"].get<int>(), r["texture"]["height"].get<int>())));
  return t;
}

/// A mesh's description as text (its JSON, mesh_json).
std::string mesh_text(const json& j) {
  const std::string u = unit_suffix(j["units"].get<std::string>());
  const json& e = j["edges"];
  const auto uvs = j["uvs"].get<std::size_t>();
  const std::string tex = j["texture"].get<std::string>();
  return line("vertices", fmt::format("{}", j["vertices"].get<std::size_t>())) +
         line("faces", fmt::format("{}", j["faces"].get<std::size_t>())) +
         line("uvs",
              uvs ? fmt::format("{} ({} charts, {} seam edges)", uvs, j["uv_charts"].get<std::size_t>(),
                                j["uv_seam_edges"].get<std::size_t>())
                  : std::string("none")) +
         line("normals", fmt::format("{}", j["normals"].get<std::size_t>())) +
         line("vertex colours", j["colors"].get<bool>() ? "yes" : "no") +
         line("texture", tex.empty() ? "none" : tex) + line("bbox", box_text(j["bbox"])) +
         line("bbox diagonal",
              fmt::format("{:.6g}{} (units guessed from the size{})", j["bbox"]["diagonal"].get<double>(), u,
                          u.empty() ? ": unknown" : "")) +
         line("area", fmt::format("{:.6g}{}", j["area"].get<double>(), u.empty() ? "" : u + "^2")) +
         line("edges",
              fmt::format("{} (length min {:.4g}, mean {:.4g}, max {:.4g}{})", e["count"].get<std::size_t>(),
                          e["min"].get<double>(), e["mean"].get<double>(), e["max"].get<double>(), u)) +
         line("components", fmt::format("{}", j["components"].get<std::size_t>())) +
         line("boundary edges", fmt::format("{}", j["boundary_edges"].get<std::size_t>())) +
         line("non-manifold edges", fmt::format("{}", j["non_manifold_edges"].get<std::size_t>())) +
         line("non-manifold vertices", fmt::format("{}", j["non_manifold_vertices"].get<std::size_t>())) +
         line("isolated vertices", fmt::format("{}", j["isolated_vertices"].get<std::size_t>())) +
         line("degenerate faces", fmt::format("{}", j["degenerate_faces"].get<std::size_t>())) +
         line("closed / manifold", fmt::format("{} / {}", j["closed"].get<bool>() ? "yes" : "no",
                                               j["manifold"].get<bool>() ? "yes" : "no"));
}

/// A sequence's description as text (its JSON, sequence_json).
std::string sequence_text(const json& j, const Sequence& seq, bool per_frame) {
  const json& v = j["vertices"];
  const json& f = j["faces"];
  std::string t = fmt::format("{}  ({}, {} frames{}{})\n", j["input"].get<std::string>(), seq.kind(),
                              seq.size(), seq.selected() ? fmt::format(" of {}", seq.source_size()) : "",
                              seq.fps() > 0 ? fmt::format(" at {} fps", seq.fps()) : "");
  t += line("vertices", fmt::format("{} .. {}", v["min"].get<std::size_t>(), v["max"].get<std::size_t>()));
  t += line("faces", fmt::format("{} .. {} ({} distinct counts, changes between {} frame pairs)",
                                 f["min"].get<std::size_t>(), f["max"].get<std::size_t>(),
                                 f["distinct_counts"].get<std::size_t>(), f["changes"].get<std::size_t>()));
  t += line("bbox (all frames)", box_text(j["bbox"]));
  t += line("bbox diagonal", fmt::format("{:.6g} (units look like {})", j["bbox"]["diagonal"].get<double>(),
                                         j["units"].get<std::string>()));
  t += line("UVs in every frame", j["all_uv"].get<bool>() ? "yes" : "no");
  t += line("closed/manifold/1 comp.",
            fmt::format("{} / {} / {}", j["all_closed"].get<bool>() ? "all" : "not all",
                        j["all_manifold"].get<bool>() ? "all" : "not all",
                        j["all_single_component"].get<bool>() ? "all" : "not all"));
  if (j.contains("clips")) {
    std::string clips;
    for (const json& c : j["clips"])
      clips += fmt::format(" {} ({:.2f} s)", c["name"].get<std::string>(), c["seconds"].get<double>());
    t += fmt::format("  {:<22}{}\n", "clips", clips);
  }
  if (!per_frame) return t;
  t += fmt::format("\n  {:>6} {:>8} {:>8} {:>8} {:>5} {:>8} {:>6}  {}\n", "frame", "verts", "faces", "uvs",
                   "comp", "boundary", "nm-e", "file");
  for (const json& p : j["per_frame"])
    t += fmt::format("  {:>6} {:>8} {:>8} {:>8} {:>5} {:>8} {:>6}  {}\n", p["input_frame"].get<std::size_t>(),
                     p["vertices"].get<std::size_t>(), p["faces"].get<std::size_t>(),
                     p["uvs"].get<std::size_t>(), p["components"].get<std::size_t>(),
                     p["boundary_edges"].get<std::size_t>(), p["non_manifold_edges"].get<std::size_t>(),
                     p["file"].get<std::string>());
  return t;
}

void run_info(const InfoArgs& args) {
  const std::vector<std::string>& names = args.input.names;
  if (names.size() == 1 && (std::filesystem::path(names[0]).extension() == ".tmv" || is_package(names[0]))) {
    if (!args.input.frames.empty() || args.input.every != 1)
      throw Error(
          fmt::format("{}: --frames and --every choose frames of a mesh sequence; `tempomesh decode "
                      "--frames` reads a stream's",
                      names[0]));
    const FrameSource source = FrameSource::open(names[0]);
    json j = source_json(source);
    j["input"] = names[0];
    if (args.json) return print_json(j);
    return print_text(source.stream() ? stream_text(j) : package_text(j));
  }
  const Sequence seq = open_input(args.input);
  json clips = json::array();
  for (const GltfClip& c : seq.clips())
    clips.push_back(
        {{"name", c.name},
         {"seconds", c.duration},
         {"frames", static_cast<std::size_t>(std::floor(c.duration * args.input.fps + 1e-9)) + 1}});
  if (seq.size() == 1 && seq.kind() == "file" && !seq.selected()) {
    json j = mesh_json(summarize_mesh(seq.load(0)));
    j["file"] = seq.frame_name(0);
    if (!clips.empty()) j["clips"] = clips;
    if (args.json) return print_json(j);
    return print_text(seq.frame_name(0) + "\n" + mesh_text(j));
  }
  // A sequence: every frame read, one at a time.
  ProgressBar bar("info", seq.size());
  json frames = json::array();
  json j = sequence_json(summarize_sequence(seq, [&](std::size_t i, const MeshSummary& m) {
    json f = mesh_json(m);
    f.update({{"frame", i}, {"input_frame", seq.source_frame(i)}, {"file", seq.frame_name(i)}});
    frames.push_back(std::move(f));
    note(fmt::format("info: frame {} ({}): {} vertices, {} faces", seq.source_frame(i), seq.frame_name(i),
                     m.topology.vertices, m.topology.faces));
    bar.update(i + 1);
  }));
  bar.finish();
  j.update({{"input", input_name(names)},
            {"kind", seq.kind()},
            {"fps", seq.fps() > 0 ? json(seq.fps()) : json(nullptr)}});
  if (!clips.empty()) j["clips"] = clips;
  if (seq.selected()) j["frames_in_input"] = seq.source_size();
  j["per_frame"] = frames;
  if (args.json) return print_json(j);
  print_text(sequence_text(j, seq, args.per_frame));
}

}  // namespace

void add_info(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Describe a mesh (.obj .ply .off .gltf .glb .drc), a sequence (a folder, a printf pattern such as\n"
      "frames/%05d.obj, several files, an animated glTF baked at --fps), a .tmv stream or a package.");
  add_input(
      cmd, args->input, "The input's frame rate (a glTF clip is baked at it)",
      "A mesh file, a sequence (a folder, a printf pattern, mesh files in order, an animated glTF), a .tmv "
      "stream or a package (its folder, manifest or URL)");
  cmd->add_flag("--per-frame", args->per_frame, "List every frame of a sequence");
  cmd->add_flag("--json", args->json, "Print a JSON report on stdout (per frame for sequences)");
  cmd->callback([args] { run_info(*args); });
}

}  // namespace tempomesh::cli
