// tempomesh info: what a mesh file or a sequence holds.
#include "commands.h"

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/io/summary.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace tempomesh::cli {
namespace {

using nlohmann::json;

json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

json mesh_json(const MeshSummary& m) {
  const TopologyReport& t = m.topology;
  const EdgeStats& e = m.edges;
  return {
      {"vertices", t.vertices},
      {"faces", t.faces},
      {"uvs", m.uvs},
      {"normals", m.normals},
      {"colors", m.colors},
      {"texture", m.texture},
      {"bbox",
       {{"min", vec_json(m.bbox.min)}, {"max", vec_json(m.bbox.max)}, {"diagonal", m.bbox.diagonal()}}},
      {"units", m.units_guess},
      {"area", m.area},
      {"edges", {{"count", e.count}, {"min", e.min}, {"mean", e.mean}, {"max", e.max}, {"stddev", e.stddev}}},
      {"components", t.components},
      {"boundary_edges", t.boundary_edges},
      {"non_manifold_edges", t.non_manifold_edges},
      {"non_manifold_vertices", t.non_manifold_vertices},
      {"isolated_vertices", t.isolated_vertices},
      {"degenerate_faces", t.degenerate_faces},
      {"uv_charts", t.uv_charts},
      {"uv_seam_edges", t.uv_seam_edges},
      {"euler_characteristic", t.euler_characteristic},
      {"closed", t.closed()},
      {"manifold", t.manifold()},
  };
}

void print_mesh(const json& j) {
  auto line = [](const char* key, const std::string& value) {
    std::printf("  %-22s %s\n", key, value.c_str());
  };
  line("vertices", fmt::format("{}", j["vertices"].get<std::size_t>()));
  line("faces", fmt::format("{}", j["faces"].get<std::size_t>()));
  const auto uvs = j["uvs"].get<std::size_t>();
  line("uvs", uvs ? fmt::format("{} ({} charts, {} seam edges)", uvs, j["uv_charts"].get<std::size_t>(),
                                j["uv_seam_edges"].get<std::size_t>())
                  : std::string("none"));
  line("normals", fmt::format("{}", j["normals"].get<std::size_t>()));
  line("vertex colours", j["colors"].get<bool>() ? "yes" : "no");
  const std::string tex = j["texture"].get<std::string>();
  line("texture", tex.empty() ? "none" : tex);
  const auto& b = j["bbox"];
  line("bbox min", fmt::format("{:.6g} {:.6g} {:.6g}", b["min"][0].get<double>(), b["min"][1].get<double>(),
                               b["min"][2].get<double>()));
  line("bbox max", fmt::format("{:.6g} {:.6g} {:.6g}", b["max"][0].get<double>(), b["max"][1].get<double>(),
                               b["max"][2].get<double>()));
  const std::string units = j["units"].get<std::string>(), u = unit_suffix(units);
  line("bbox diagonal", fmt::format("{:.6g}{} (units guessed from the size{})", b["diagonal"].get<double>(),
                                    u, u.empty() ? ": unknown" : ""));
  line("area", fmt::format("{:.6g}{}", j["area"].get<double>(), u.empty() ? "" : u + "^2"));
  const auto& e = j["edges"];
  line("edges",
       fmt::format("{} (length min {:.4g}, mean {:.4g}, max {:.4g}{})", e["count"].get<std::size_t>(),
                   e["min"].get<double>(), e["mean"].get<double>(), e["max"].get<double>(), u));
  line("components", fmt::format("{}", j["components"].get<std::size_t>()));
  line("boundary edges", fmt::format("{}", j["boundary_edges"].get<std::size_t>()));
  line("non-manifold edges", fmt::format("{}", j["non_manifold_edges"].get<std::size_t>()));
  line("non-manifold vertices", fmt::format("{}", j["non_manifold_vertices"].get<std::size_t>()));
  line("isolated vertices", fmt::format("{}", j["isolated_vertices"].get<std::size_t>()));
  line("degenerate faces", fmt::format("{}", j["degenerate_faces"].get<std::size_t>()));
  line("closed / manifold", fmt::format("{} / {}", j["closed"].get<bool>() ? "yes" : "no",
                                        j["manifold"].get<bool>() ? "yes" : "no"));
}

struct InfoArgs {
  InputArgs input;
  bool json = false;
  bool per_frame = false;
};

/// A .tmv stream: header, segments, sizes.
void run_stream_info(const InfoArgs& args) {
  const std::string& path = args.input.names[0];
  const StreamReader reader = StreamReader::open(path);
  const StreamInfo& header = reader.info();
  std::uint64_t file_bytes = 0;
  {
    std::error_code ec;
    file_bytes = std::filesystem::file_size(path, ec);
  }
  json segments = json::array();
  // Without a texture track, the texture files the key frames name (the stream depends on them):
  // each as the stream holds it, where a decoder looks for it, and whether it is there.
  json textures = json::array();
  std::vector<std::string> named;
  for (std::size_t i = 0; !header.has_texture() && i < reader.segments().size(); ++i) {
    std::string t;
    try {
      t = reader.key_texture(i);
    } catch (const DecodeError&) {
      continue;  // a damaged segment: decoding it says so
    }
    if (t.empty() || std::find(named.begin(), named.end(), t) != named.end()) continue;
    named.push_back(t);
    const std::filesystem::path at = reader.resolve_texture(t);
    std::error_code ec;
    textures.push_back(
        {{"reference", t}, {"path", at.string()}, {"found", std::filesystem::is_regular_file(at, ec)}});
  }
  for (std::size_t i = 0; i < reader.segments().size(); ++i) {
    const SegmentInfo& s = reader.segments()[i];
    segments.push_back({{"segment", i},
                        {"offset", s.offset},
                        {"bytes", s.bytes},
                        {"first_frame", s.first_frame},
                        {"frames", s.frames},
                        {"key_vertices", s.vertices},
                        {"key_faces", s.faces}});
    if (header.has_texture() && s.texture_offset != 0)
      segments.back()["texture_bytes"] = s.bytes - s.texture_offset;
  }
  const double frames = header.frames ? static_cast<double>(header.frames) : 1.0;
  const json j = {{"input", path},
                  {"format", "tmv"},
                  {"version", fmt::format("{}.{}", header.version_major, header.version_minor)},
                  {"frames", header.frames},
                  {"fps", header.fps},
                  {"seconds", header.fps > 0 ? header.frames / header.fps : 0.0},
                  {"segments", header.segments},
                  {"indexed", header.indexed},
                  {"uvs", header.has_uvs},
                  {"tolerance", header.tolerance},
                  {"units", header.units},
                  {"bbox",
                   {{"min", vec_json(header.bbox_min)},
                    {"max", vec_json(header.bbox_max)},
                    {"diagonal", (header.bbox_max - header.bbox_min).norm()}}},
                  {"bytes", file_bytes},
                  {"bytes_per_frame", static_cast<double>(file_bytes) / frames},
                  {"kbit_per_second", 8e-3 * static_cast<double>(file_bytes) / frames * header.fps},
                  {"texture_files", textures},
                  {"per_segment", segments}};
  json out = j;
  const char* codec_name = header.texture.codec == kTextureCodecVp9 ? "vp9" : "av1";
  if (header.has_texture()) {
    const auto codec = video_codec_from_id(header.texture.codec);
    out["texture"] = {
        {"codec", codec_name},
        {"webcodecs_codec",
         codec ? webcodecs_codec_string(*codec, header.texture.width, header.texture.height) : std::string()},
        {"width", header.texture.width},
        {"height", header.texture.height},
        {"bytes", header.texture.bytes},
        {"kbit_per_second", 8e-3 * static_cast<double>(header.texture.bytes) / frames * header.fps}};
  } else {
    out["texture"] = nullptr;
  }
  if (header.chunk)
    out["chunk"] = {{"first_input_frame", header.chunk->first},
                    {"step", header.chunk->step},
                    {"input_frames", header.chunk->input_frames}};
  else
    out["chunk"] = nullptr;
  if (args.json) {
    print_json(out);
    return;
  }
  std::printf("%s  (.tmv %d.%d, %u frames at %g fps, %u segments%s)\n", path.c_str(), header.version_major,
              header.version_minor, header.frames, header.fps, header.segments,
              header.indexed ? "" : ", index missing: segments found by scanning");
  std::printf("  %-22s %llu (%.1f KB per frame, %.0f kbit/s)\n", "bytes",
              static_cast<unsigned long long>(file_bytes), static_cast<double>(file_bytes) / frames / 1000.0,
              8e-3 * static_cast<double>(file_bytes) / frames * header.fps);
  std::printf("  %-22s %.6g%s\n", "tolerance", header.tolerance,
              header.units.empty() ? "" : (" " + header.units).c_str());
  std::printf("  %-22s %.6g %.6g %.6g .. %.6g %.6g %.6g\n", "bbox", header.bbox_min.x(), header.bbox_min.y(),
              header.bbox_min.z(), header.bbox_max.x(), header.bbox_max.y(), header.bbox_max.z());
  std::printf("  %-22s %s\n", "UVs", header.has_uvs ? "yes" : "no");
  if (header.has_texture())
    std::printf("%s", fmt::format("  {:<22} {} {}x{}, {} bytes ({:.0f} kbit/s), one closed GOP per segment\n",
                                  "texture track", codec_name, header.texture.width, header.texture.height,
                                  header.texture.bytes,
                                  8e-3 * static_cast<double>(header.texture.bytes) / frames * header.fps)
                          .c_str());
  else
    std::printf("  %-22s none\n", "texture track");
  if (header.chunk)
    std::printf("%s", fmt::format("  {:<22} input frames {}-{}{} of {} (joins with `tempomesh concat`)\n",
                                  "chunk", header.chunk->first, header.chunk->last_input_frame(header.frames),
                                  header.chunk->step > 1 ? fmt::format(" every {}", header.chunk->step) : "",
                                  header.chunk->input_frames)
                          .c_str());
  for (const auto& t : textures)
    std::printf("%s", fmt::format("  {:<22} {}{}\n", "texture file", t["path"].get<std::string>(),
                                  t["found"].get<bool>() ? "" : " (not found: copy it beside the stream)")
                          .c_str());
  std::printf("\n  %7s %11s %9s %7s %7s %9s %9s\n", "segment", "frames", "bytes", "KB/fr", "key v", "key f",
              "offset");
  for (const auto& s : segments) {
    const auto first = s["first_frame"].get<std::uint32_t>(), count = s["frames"].get<std::uint32_t>();
    std::printf("  %7zu %11s %9u %7.1f %7u %9u %9llu\n", s["segment"].get<std::size_t>(),
                fmt::format("{}-{}", first, first + count - 1).c_str(), s["bytes"].get<std::uint32_t>(),
                s["bytes"].get<double>() / count / 1000.0, s["key_vertices"].get<std::uint32_t>(),
                s["key_faces"].get<std::uint32_t>(),
                static_cast<unsigned long long>(s["offset"].get<std::uint64_t>()));
  }
}

void run_info(const InfoArgs& args) {
  const std::vector<std::string>& names = args.input.names;
  if (names.size() == 1 && std::filesystem::path(names[0]).extension() == ".tmv") {
    if (!args.input.frames.empty() || args.input.every != 1)
      throw Error(
          fmt::format("{}: --frames and --every choose frames of a mesh sequence; `tempomesh decode "
                      "--frames` reads a stream's",
                      names[0]));
    run_stream_info(args);
    return;
  }
  const Sequence seq = open_input(args.input);
  const double fps = args.input.fps;
  json clips = json::array();
  for (const GltfClip& c : seq.clips()) {
    clips.push_back({{"name", c.name},
                     {"seconds", c.duration},
                     {"frames", static_cast<std::size_t>(std::floor(c.duration * fps + 1e-9)) + 1}});
  }

  if (seq.size() == 1 && seq.kind() == "file" && !seq.selected()) {
    json j = mesh_json(summarize_mesh(seq.load(0)));
    j["file"] = seq.frame_name(0);
    if (!clips.empty()) j["clips"] = clips;
    if (args.json) {
      print_json(j);
    } else {
      std::printf("%s\n", seq.frame_name(0).c_str());
      print_mesh(j);
    }
    return;
  }

  // A sequence: read every frame, one at a time.
  ProgressBar bar("info", seq.size());
  json frames = json::array();
  const SequenceSummary ranges = summarize_sequence(seq, [&](std::size_t i, const MeshSummary& m) {
    json j = mesh_json(m);
    j["frame"] = i;
    j["input_frame"] = seq.source_frame(i);
    j["file"] = seq.frame_name(i);
    frames.push_back(std::move(j));
    note(fmt::format("info: frame {} ({}): {} vertices, {} faces", seq.source_frame(i), seq.frame_name(i),
                     m.topology.vertices, m.topology.faces));
    bar.update(i + 1);
  });
  bar.finish();
  const double diag = ranges.bbox.diagonal();
  json summary = {
      {"input", input_name(names)},
      {"kind", seq.kind()},
      {"frames", seq.size()},
      {"fps", seq.fps() > 0 ? json(seq.fps()) : json(nullptr)},
      {"vertices", {{"min", ranges.min_vertices}, {"max", ranges.max_vertices}}},
      {"faces",
       {{"min", ranges.min_faces},
        {"max", ranges.max_faces},
        {"distinct_counts", ranges.distinct_face_counts},
        {"changes", ranges.face_count_changes}}},
      {"bbox", {{"min", vec_json(ranges.bbox.min)}, {"max", vec_json(ranges.bbox.max)}, {"diagonal", diag}}},
      {"units", ranges.units_guess},
      {"all_uv", ranges.all_uv},
      {"all_closed", ranges.all_closed},
      {"all_manifold", ranges.all_manifold},
      {"all_single_component", ranges.all_single_component}};
  if (!clips.empty()) summary["clips"] = clips;
  if (seq.selected()) summary["frames_in_input"] = seq.source_size();
  if (args.json) {
    summary["per_frame"] = frames;
    print_json(summary);
    return;
  }
  std::printf("%s  (%s, %zu frames%s%s)\n", summary["input"].get<std::string>().c_str(), seq.kind().c_str(),
              seq.size(), seq.selected() ? fmt::format(" of {}", seq.source_size()).c_str() : "",
              seq.fps() > 0 ? fmt::format(" at {} fps", seq.fps()).c_str() : "");
  std::printf("  %-22s %zu .. %zu\n", "vertices", ranges.min_vertices, ranges.max_vertices);
  std::printf("  %-22s %zu .. %zu (%zu distinct counts, changes between %zu frame pairs)\n", "faces",
              ranges.min_faces, ranges.max_faces, ranges.distinct_face_counts, ranges.face_count_changes);
  const Vec3& lo = ranges.bbox.min;
  const Vec3& hi = ranges.bbox.max;
  std::printf("  %-22s %.6g %.6g %.6g .. %.6g %.6g %.6g\n", "bbox (all frames)", lo.x(), lo.y(), lo.z(),
              hi.x(), hi.y(), hi.z());
  std::printf("  %-22s %.6g (units look like %s)\n", "bbox diagonal", diag, ranges.units_guess.c_str());
  std::printf("  %-22s %s\n", "UVs in every frame", ranges.all_uv ? "yes" : "no");
  std::printf("  %-22s %s / %s / %s\n", "closed/manifold/1 comp.", ranges.all_closed ? "all" : "not all",
              ranges.all_manifold ? "all" : "not all", ranges.all_single_component ? "all" : "not all");
  if (!clips.empty()) {
    std::printf("  %-22s", "clips");
    for (const auto& c : clips)
      std::printf(" %s (%.2f s)", c["name"].get<std::string>().c_str(), c["seconds"].get<double>());
    std::printf("\n");
  }
  if (args.per_frame) {
    std::printf("\n  %6s %8s %8s %8s %5s %8s %6s  %s\n", "frame", "verts", "faces", "uvs", "comp", "boundary",
                "nm-e", "file");
    for (const auto& j : frames) {
      std::printf("  %6zu %8zu %8zu %8zu %5zu %8zu %6zu  %s\n", j["input_frame"].get<std::size_t>(),
                  j["vertices"].get<std::size_t>(), j["faces"].get<std::size_t>(),
                  j["uvs"].get<std::size_t>(), j["components"].get<std::size_t>(),
                  j["boundary_edges"].get<std::size_t>(), j["non_manifold_edges"].get<std::size_t>(),
                  j["file"].get<std::string>().c_str());
    }
  }
}

}  // namespace

void add_info(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Describe a mesh (.obj .ply .off .gltf .glb .drc) or a sequence: a folder, a printf\n"
      "pattern such as frames/%05d.obj, several files, or an animated glTF (baked at --fps).");
  add_input(cmd, args->input, "The input's frame rate (a glTF clip is baked at it)",
            "A mesh file, a sequence (a folder, a printf pattern, mesh files in order, an animated glTF) "
            "or a .tmv stream");
  cmd->add_flag("--per-frame", args->per_frame, "List every frame of a sequence");
  cmd->add_flag("--json", args->json, "Print a JSON report on stdout (per frame for sequences)");
  cmd->callback([args] { run_info(*args); });
}

}  // namespace tempomesh::cli
