#include "tempomesh/pipeline/report.h"

#include "tempomesh/core/geometry.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <system_error>

namespace tempomesh {
namespace {

using json = nlohmann::json;

double ratio(double part, double whole) { return whole > 0 ? part / whole : 0.0; }
double ratio(std::uint64_t part, std::uint64_t whole) {
  return ratio(static_cast<double>(part), static_cast<double>(whole));
}
/// kbit/s of `bytes` over `seconds`.
double kbps(std::uint64_t bytes, double seconds) {
  return seconds > 0 ? 8.0 * static_cast<double>(bytes) / seconds / 1000.0 : 0.0;
}
/// JSON number, or null for infinities (a mesh against itself has infinite PSNR).
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

/// Raw, remeshed and residual sizes (the paper's Table 2) and their ratios.
json table2(std::uint64_t file_bytes, std::uint64_t raw_bytes, std::size_t raw_vertices,
            std::size_t raw_faces, std::uint64_t remeshed_bytes, std::size_t remeshed_vertices,
            std::size_t remeshed_faces, std::uint64_t bytes, std::size_t residual_vertices,
            std::size_t residual_faces) {
  return {
      {"raw",
       {{"file_bytes", file_bytes}, {"bytes", raw_bytes}, {"vertices", raw_vertices}, {"faces", raw_faces}}},
      {"remeshed", {{"bytes", remeshed_bytes}, {"vertices", remeshed_vertices}, {"faces", remeshed_faces}}},
      {"residual", {{"bytes", bytes}, {"vertices", residual_vertices}, {"faces", residual_faces}}},
      {"ratio",
       {{"bytes_vs_raw_file", ratio(bytes, file_bytes)},
        {"bytes_vs_raw", ratio(bytes, raw_bytes)},
        {"vertices", ratio(residual_vertices, raw_vertices)},
        {"faces", ratio(residual_faces, raw_faces)}}},
      {"bits_per_input_face", ratio(8.0 * static_cast<double>(bytes), static_cast<double>(raw_faces))}};
}

json frame_json(const FrameReport& f, bool texture) {
  json j = table2(f.raw_file_bytes, f.raw_bytes, f.raw_vertices, f.raw_faces, f.remeshed_bytes,
                  f.remeshed_vertices, f.remeshed_faces, f.bytes, f.residual_vertices, f.residual_faces);
  j.update({{"frame", f.frame},
            {"input", f.input},
            {"input_frame", f.input_frame},
            {"key", f.key},
            {"rule", key_rule_name(f.rule)},
            {"predictor", f.predictor},
            {"track_error", f.track_error},
            {"input_distance", f.input_distance.count == 0 ? json(nullptr)
                                                           : json{{"mean", f.input_distance.mean_abs},
                                                                  {"rms", f.input_distance.rms},
                                                                  {"p999", f.input_distance.p999_abs},
                                                                  {"max", f.input_distance.max_abs},
                                                                  {"lagging", f.lagging}}},
            {"seconds", f.seconds}});
  if (texture)
    j["texture"] = {{"bytes", f.texture_bytes},
                    {"quantizer", f.texture_quantizer},
                    {"texels_kept", f.texels_kept},
                    {"bake_seconds", f.bake_seconds},
                    {"video_seconds", f.video_seconds}};
  return j;
}

json stats_json(const DistanceStats& s, double diag) {
  return {{"mean", s.mean},
          {"std", s.stddev},
          {"mean_abs", s.mean_abs},
          {"rms", s.rms},
          {"max_abs", s.max_abs},
          {"p999_abs", s.p999_abs},
          {"count", s.count},
          {"fraction_of_diagonal",
           {{"mean", s.mean / diag},
            {"std", s.stddev / diag},
            {"mean_abs", s.mean_abs / diag},
            {"rms", s.rms / diag},
            {"max_abs", s.max_abs / diag},
            {"p999_abs", s.p999_abs / diag}}}};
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

/// A package's front: {"direction": [x, y, z], "source": ...}, or null where none is recorded.
json front_json(const std::optional<PackageManifest::Front>& front) {
  if (!front) return nullptr;
  const Vec3& d = front->direction;  // + 0.0: no -0 in the text
  return {{"direction", vec_json(Vec3(d.x() + 0.0, d.y() + 0.0, d.z() + 0.0))}, {"source", front->source}};
}

json sound_track_json(const SoundTrackInfo& sound, double seconds) {
  return {{"codec", "opus"},
          {"webcodecs_codec", "opus"},
          {"channels", sound.channels},
          {"rate", sound.rate},
          {"samples", sound.samples},
          {"seconds", sound.rate > 0 ? static_cast<double>(sound.samples) / sound.rate : 0.0},
          {"bytes", sound.bytes},
          {"kbit_per_second", seconds > 0 ? 8e-3 * static_cast<double>(sound.bytes) / seconds : 0.0}};
}

json texture_track_json(VideoCodec codec, int width, int height, std::uint64_t bytes, double seconds) {
  return {{"codec", std::string(video_codec_name(codec))},
          {"webcodecs_codec", webcodecs_codec_string(codec, width, height)},
          {"width", width},
          {"height", height},
          {"bytes", bytes},
          {"kbit_per_s", kbps(bytes, seconds)}};
}

json stream_json(const FrameSource& source) {
  const StreamReader& reader = *source.stream();
  const StreamInfo& header = reader.info();
  json segments = json::array();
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
    if (header.has_sound()) segments.back()["sound_bytes"] = s.sound_bytes;
  }
  // Without a texture track, the texture files the key frames name (the stream depends on
  // them): each as the stream holds it, where a decoder looks for it, and whether it is there.
  json textures = json::array();
  for (const KeyTexture& k : source.key_textures())
    textures.push_back({{"reference", k.reference}, {"path", k.path.string()}, {"found", k.found}});
  const std::uint64_t bytes = source.bytes_read();
  const double frames = header.frames ? static_cast<double>(header.frames) : 1.0;
  json j = {{"format", "tmv"},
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
            {"bytes", bytes},
            {"bytes_per_frame", static_cast<double>(bytes) / frames},
            {"kbit_per_second", 8e-3 * static_cast<double>(bytes) / frames * header.fps},
            {"texture_files", textures},
            {"per_segment", segments},
            {"texture", nullptr},
            {"sound", nullptr},
            {"chunk", header.chunk ? chunk_json(*header.chunk) : json(nullptr)}};
  if (header.has_sound()) j["sound"] = sound_track_json(header.sound, header.frames / header.fps);
  if (header.has_texture()) {
    const auto codec = video_codec_from_id(header.texture.codec);
    j["texture"] = {
        {"codec", std::string(texture_codec_name(header.texture.codec))},
        {"webcodecs_codec",
         codec ? webcodecs_codec_string(*codec, header.texture.width, header.texture.height) : std::string()},
        {"width", header.texture.width},
        {"height", header.texture.height},
        {"bytes", header.texture.bytes},
        {"kbit_per_second", 8e-3 * static_cast<double>(header.texture.bytes) / frames * header.fps}};
  }
  return j;
}

json manifest_json(const PackageManifest& m) {
  json renditions = json::array();
  for (const PackageManifest::Rendition& r : m.renditions) {
    json j = {{"id", r.id},
              {"bandwidth_bps", r.bandwidth_bps},
              {"average_bandwidth_bps", r.average_bandwidth_bps},
              {"geometry_bps", r.geometry_bps},
              {"tolerance", r.tolerance},
              {"key_vertices", r.key_vertices},
              {"ladder_step", r.ladder_step},
              {"texture", nullptr}};
    if (r.texture)
      j["texture"] = {{"codec", r.texture_codec},
                      {"webcodecs_codec", r.webcodecs_codec},
                      {"width", r.texture_width},
                      {"height", r.texture_height},
                      {"bps", r.texture_bps}};
    renditions.push_back(std::move(j));
  }
  return {{"format", "package"},
          {"version", m.version},
          {"generator", m.generator},
          {"frames", m.frames},
          {"fps", m.fps},
          {"seconds", m.fps > 0 ? static_cast<double>(m.frames) / m.fps : 0.0},
          {"groups", m.groups.size()},
          {"units", m.units},
          {"bbox",
           {{"min", vec_json(m.bbox_min)},
            {"max", vec_json(m.bbox_max)},
            {"diagonal", (m.bbox_max - m.bbox_min).norm()}}},
          {"chunk", m.chunk ? chunk_json(*m.chunk) : json(nullptr)},
          {"front", front_json(m.front)},
          {"sound", m.sound ? json{{"codec", m.sound->codec},
                                   {"webcodecs_codec", m.sound->webcodecs_codec},
                                   {"channels", m.sound->channels},
                                   {"rate", m.sound->rate},
                                   {"kbit_per_second", 1e-3 * static_cast<double>(m.sound->bps)}}
                            : json(nullptr)},
          {"renditions", renditions}};
}

std::string box_text(const json& b) {
  return fmt::format("{:.6g} {:.6g} {:.6g} .. {:.6g} {:.6g} {:.6g}", b["min"][0].get<double>(),
                     b["min"][1].get<double>(), b["min"][2].get<double>(), b["max"][0].get<double>(),
                     b["max"][1].get<double>(), b["max"][2].get<double>());
}

std::string line(const char* key, const std::string& value) {
  return fmt::format("  {:<22} {}\n", key, value);
}

/// " mm" for a length in `units`; "" when they are unknown.
std::string unit_suffix(const json& units) {
  const std::string u = units.get<std::string>();
  return u.empty() || u == "unknown" ? std::string() : " " + u;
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
  t += line("tolerance", fmt::format("{:.6g}{}", j["tolerance"].get<double>(), unit_suffix(j["units"])));
  t += line("bbox", box_text(j["bbox"]));
  t += line("UVs", j["uvs"].get<bool>() ? "yes" : "no");
  const json& tex = j["texture"];
  t += line("texture track",
            tex.is_null() ? "none"
                          : fmt::format("{} {}x{}, {} bytes ({:.0f} kbit/s), one closed GOP per segment",
                                        tex["codec"].get<std::string>(), tex["width"].get<int>(),
                                        tex["height"].get<int>(), tex["bytes"].get<std::uint64_t>(),
                                        tex["kbit_per_second"].get<double>()));
  if (const json& a = j["sound"]; !a.is_null())
    t += line("sound track",
              fmt::format("opus, {}, {:.3f} s at {} Hz, {} bytes ({:.0f} kbit/s), each segment on its own",
                          a["channels"].get<int>() == 1 ? "mono" : "stereo", a["seconds"].get<double>(),
                          a["rate"].get<int>(), a["bytes"].get<std::uint64_t>(),
                          a["kbit_per_second"].get<double>()));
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
  if (const json& f = j["front"]; !f.is_null())
    t += line("front", fmt::format("{:.3g} {:.3g} {:.3g} ({})", f["direction"][0].get<double>(),
                                   f["direction"][1].get<double>(), f["direction"][2].get<double>(),
                                   f["source"].get<std::string>()));
  if (const json& a = j["sound"]; !a.is_null())
    t += line("sound track", fmt::format("opus, {}, {:.0f} kbit/s, one for every rendition (counted in each)",
                                         a["channels"].get<int>() == 1 ? "mono" : "stereo",
                                         a["kbit_per_second"].get<double>()));
  for (const json& r : j["renditions"])
    t += line(
        ("rendition " + r["id"].get<std::string>()).c_str(),
        fmt::format("{:.0f} kbit/s at peak ({:.0f} on average), {} key vertices, tolerance {:.3g}{}{}",
                    r["bandwidth_bps"].get<double>() / 1000.0,
                    r["average_bandwidth_bps"].get<double>() / 1000.0, r["key_vertices"].get<std::uint64_t>(),
                    r["tolerance"].get<double>(), unit_suffix(j["units"]),
                    r["texture"].is_null()
                        ? ""
                        : fmt::format(", {} {}x{}", r["texture"]["codec"].get<std::string>(),
                                      r["texture"]["width"].get<int>(), r["texture"]["height"].get<int>())));
  return t;
}

}  // namespace

std::string source_text(const json& j) { return j["format"] == "tmv" ? stream_text(j) : package_text(j); }

/// A mesh's description as text (its JSON, mesh_json).
std::string mesh_text(const json& j) {
  const std::string u = unit_suffix(j["units"]);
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
std::string sequence_text(const json& j, bool per_frame) {
  const json& v = j["vertices"];
  const json& f = j["faces"];
  std::string t = fmt::format(
      "{}  ({}, {} frames{}{})\n", j["input"].get<std::string>(), j["kind"].get<std::string>(),
      j["frames"].get<std::size_t>(),
      j.contains("frames_in_input") ? fmt::format(" of {}", j["frames_in_input"].get<std::size_t>()) : "",
      j["fps"].is_null() ? "" : fmt::format(" at {} fps", j["fps"].get<double>()));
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

json key_rule_totals(const std::vector<KeyRule>& rules) {
  json totals = json::object();
  for (KeyRule r : rules)
    if (r != KeyRule::none) totals[key_rule_name(r)] = totals.value(key_rule_name(r), 0) + 1;
  return totals;
}

json chunk_json(const ChunkInfo& chunk) {
  return {{"first_input_frame", chunk.first}, {"step", chunk.step}, {"input_frames", chunk.input_frames}};
}

json encode_json(const EncodeReport& r) {
  json frames = json::array();
  std::vector<KeyRule> rules;
  for (const FrameReport& f : r.frames) {
    frames.push_back(frame_json(f, r.texture));
    rules.push_back(f.rule);
  }
  const double count = static_cast<double>(r.frames.size());
  const double duration = r.fps > 0 ? count / r.fps : 0.0;
  json totals =
      table2(r.raw_file_bytes, r.raw_bytes, r.raw_vertices, r.raw_faces, r.remeshed_bytes,
             r.remeshed_vertices, r.remeshed_faces, r.stream_bytes, r.residual_vertices, r.residual_faces);
  totals["bytes_per_frame"] = ratio(static_cast<double>(r.stream_bytes), count);
  json j = {
      {"frames", r.frames.size()},
      {"key_frames", r.key_frames},
      {"key_rules", key_rule_totals(rules)},
      {"tolerance", r.tolerance},
      {"grid_step", r.step},
      {"input_distance",
       {{"mean", r.input_distance_mean},
        {"rms", r.input_distance_rms},
        {"max", r.input_distance_max},
        {"max_frame", r.input_distance_max_frame},
        {"max_input_frame",
         r.input_distance_max_frame < r.frames.size() ? r.frames[r.input_distance_max_frame].input_frame : 0},
        {"p999_max", r.input_distance_p999_max},
        {"p999_max_frame", r.input_distance_p999_max_frame}}},
      {"lag",
       {{"bound", r.lag_bound},
        {"lagging_frames", r.lagging_frames},
        {"lagging_max", r.lagging_max},
        {"lagging_max_frame", r.lagging_max_frame}}},
      {"units", r.units.empty() ? "unknown" : r.units},
      {"totals", totals},
      {"seconds", r.seconds},
      {"fps", r.fps},
      {"geometry_kbit_per_s", kbps(r.stream_bytes - r.texture_bytes - r.sound_bytes, duration)},
      {"per_frame", frames}};
  if (r.texture) {
    j["texture"] =
        texture_track_json(r.texture_codec, r.texture_width, r.texture_height, r.texture_bytes, duration);
    j["texture"]["target_kbit_per_s"] = r.texture_target_kbps;
  }
  if (r.sound_channels > 0) {
    j["sound"] = sound_track_json(
        {kSoundCodecOpus, r.sound_channels, kSoundRate, r.sound_samples, r.sound_bytes}, duration);
    j["sound"]["target_kbit_per_s"] = r.sound_kbps;
  }
  return j;
}

json track_json(const TrackReport& r) {
  json frames = json::array();
  std::vector<KeyRule> rules;
  double deform_seconds = 0.0, error_sum = 0.0, bake_seconds = 0.0;
  std::size_t deformed = 0, baked = 0;
  for (const TrackFrameReport& f : r.frames) {
    rules.push_back(f.rule);
    json j = {{"frame", f.frame},
              {"input", f.input},
              {"input_frame", f.input_frame},
              {"output", f.output.filename().string()},
              {"key", f.key},
              {"rule", key_rule_name(f.rule)},
              {"key_frame", f.key_frame},
              {"remeshed", f.remeshed},
              {"remeshed_frame", f.remeshed_frame},
              {"input_faces", f.input_faces},
              {"vertices", f.vertices},
              {"extreme_distance", f.extreme_distance},
              {"deform_error", f.deform_error},
              {"error_mean", f.error},
              {"error_p999", f.error_p999},
              {"error_max", f.error_max},
              {"error_outliers", f.error_outliers},
              {"uncovered", f.uncovered},
              {"uncovered_patch", f.uncovered_patch},
              {"iterations", f.deform.iterations},
              {"converged", f.deform.converged},
              {"pairs", f.deform.pairs},
              {"fit_rms", f.deform.fit_rms},
              {"seconds", f.seconds},
              {"remesh_seconds", f.remesh_seconds}};
    if (!f.texture.empty()) {
      j["texture"] = {{"file", f.texture.string()}, {"source", f.texture_source}};
      if (!f.remeshed)
        j["texture"].update({{"transferred", f.bake.transferred},
                             {"kept", f.bake.kept},
                             {"seconds", f.bake.seconds},
                             {"searched", f.bake.searched}});
    }
    frames.push_back(std::move(j));
    if (f.remeshed) continue;
    deform_seconds += f.seconds;
    error_sum += f.error;
    ++deformed;
    if (!f.texture.empty()) {
      bake_seconds += f.bake.seconds;
      ++baked;
    }
  }
  return {{"units", r.units.empty() ? "unknown" : r.units},
          {"frames", r.frames.size()},
          {"key_frames", r.key_frames},
          {"key_rules", key_rule_totals(rules)},
          {"mean_error_deformed", deformed ? error_sum / static_cast<double>(deformed) : 0.0},
          {"deform_seconds_per_frame", deformed ? deform_seconds / static_cast<double>(deformed) : 0.0},
          {"seconds", r.seconds},
          {"bake_seconds_per_frame", baked ? bake_seconds / static_cast<double>(baked) : 0.0},
          {"per_frame", frames}};
}

json package_json(const PackageReport& r) {
  const double duration = r.fps > 0 ? static_cast<double>(r.frames) / r.fps : 0.0;
  json renditions = json::array();
  for (std::size_t k = 0; k < r.renditions.size(); ++k) {
    const RenditionReport& x = r.renditions[k];
    renditions.push_back({{"id", rendition_id(k)},
                          {"kbit_per_s", kbps(x.geometry_bytes + x.texture_bytes, duration)},
                          {"geometry_kbit_per_s", kbps(x.geometry_bytes, duration)},
                          {"texture_kbit_per_s", kbps(x.texture_bytes, duration)},
                          {"key_vertices", x.key_vertices},
                          {"tolerance", x.tolerance},
                          {"texture_width", x.texture_width},
                          {"texture_height", x.texture_height}});
  }
  return {{"frames", r.frames},      {"groups", r.groups},       {"fps", r.fps},
          {"files", r.files.size()}, {"renditions", renditions}, {"front", front_json(r.front)},
          {"seconds", r.seconds}};
}

json glb_json(const GlbFileReport& f) {
  const GlbResult& r = f.result;
  return {{"file", f.file.string()},
          {"layout", f.layout == GlbLayout::morph ? "morph" : "frames"},
          {"meshopt", f.meshopt},
          {"quantized", f.quantized},
          {"groups", r.groups},
          {"frames", r.frames},
          {"first_frame", f.first_frame},
          {"bytes", f.bytes},
          {"geometry_bytes", r.geometry_bytes},
          {"image_bytes", r.image_bytes},
          {"images", r.images},
          {"vertices", r.vertices},
          {"morph_targets", r.morph_targets},
          {"max_position_error", r.max_position_error},
          {"seconds", r.animation_seconds}};
}

json decode_json(const FrameSource& source, const SourceRead& read,
                 const std::vector<GlbFileReport>& glb_files) {
  const SourceInfo& in = source.info();
  json damaged = json::array();
  for (const DamagedGroup& d : read.damaged)
    damaged.push_back({{"first_frame", d.first_frame}, {"frames", d.frames}, {"error", d.error}});
  json j = {{"frames_written", read.written},
            {"frames_in_stream", in.frames},
            {"rendition", in.package ? json(in.rendition) : json(nullptr)},
            {"damaged_segments", damaged},
            {"groups_skipped", read.damaged.size()},
            {"bytes_fetched", source.bytes_read()},
            {"decode_seconds", read.decode_seconds},
            {"texture_seconds", read.texture_seconds},
            {"write_seconds", read.write_seconds}};
  if (!glb_files.empty()) {
    j["glb"] = json::array();
    for (const GlbFileReport& f : glb_files) j["glb"].push_back(glb_json(f));
  }
  return j;
}

std::string decode_text(const FrameSource& source, const SourceRead& read,
                        const std::vector<GlbFileReport>& files, const std::string& output) {
  const SourceInfo& in = source.info();
  std::size_t glb_bytes = 0;
  for (const GlbFileReport& f : files) glb_bytes += f.bytes;
  return fmt::format(
      "{} -> {}: {} of {} frames{}{} ({:.2f} ms per frame decoding, {:.2f} ms writing){}{}\n", in.name,
      output, read.written, in.frames, in.package ? " of rendition " + in.rendition : "",
      files.empty() ? ""
                    : fmt::format(", as {} .glb file{} ({:.1f} MB)", files.size(),
                                  files.size() == 1 ? "" : "s", 1e-6 * static_cast<double>(glb_bytes)),
      1e3 * ratio(read.decode_seconds + read.texture_seconds, static_cast<double>(read.decoded)),
      1e3 * ratio(read.write_seconds, static_cast<double>(read.written)),
      in.package ? fmt::format(", {} bytes fetched", source.bytes_read()) : "",
      read.damaged.empty() ? "" : fmt::format("; {} damaged segments skipped", read.damaged.size()));
}

json source_json(const FrameSource& source) {
  return source.stream() ? stream_json(source) : manifest_json(*source.manifest());
}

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

json sequence_json(const SequenceSummary& s) {
  return {{"frames", s.frames},
          {"vertices", {{"min", s.min_vertices}, {"max", s.max_vertices}}},
          {"faces",
           {{"min", s.min_faces},
            {"max", s.max_faces},
            {"distinct_counts", s.distinct_face_counts},
            {"changes", s.face_count_changes}}},
          {"bbox",
           {{"min", vec_json(s.bbox.min)}, {"max", vec_json(s.bbox.max)}, {"diagonal", s.bbox.diagonal()}}},
          {"units", s.units_guess},
          {"all_uv", s.all_uv},
          {"all_closed", s.all_closed},
          {"all_manifold", s.all_manifold},
          {"all_single_component", s.all_single_component}};
}

json frame_evaluation_json(const FrameEvaluation& f) {
  const double d = f.ref_diagonal;
  json j = {{"ref_diagonal", d},
            {"peak", f.peak},
            {"c2m", stats_json(f.c2m, d)},
            {"lag", {{"bound", f.lag_bound}, {"lagging", f.lagging}}}};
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

json evaluation_json(const SequenceEvaluation& e, bool surface) {
  json summary = {{"frames", e.frames.size()},
                  {"ref_diagonal_frame0", e.ref_diagonal_frame0},
                  {"c2m_mean_abs", over_json(e.c2m_mean_abs)},
                  {"c2m_std", over_json(e.c2m_std)},
                  {"c2m_max_abs", over_json(e.c2m_max_abs)},
                  {"c2m_p999_abs", over_json(e.c2m_p999_abs)},
                  {"lag", {{"lagging", over_json(e.lagging)}, {"lagging_frames", e.lagging_frames}}},
                  {"colour", nullptr}};
  if (surface) {
    summary["surface_rms"] = over_json(e.surface_rms);
    summary["hausdorff"] = over_json(e.hausdorff);
    summary["d1_psnr_db"] = lowest_json(e.d1_psnr);
    if (e.d1_psnr.frames) summary["d1_psnr_db"]["floor"] = lowest_json(e.d1_floor);
    summary["d2_psnr_db"] = lowest_json(e.d2_psnr);
    summary["surface_psnr_db"] = lowest_json(e.surface_psnr);
  }
  if (e.correspondence_mean.frames > 0) summary["correspondence_mean"] = over_json(e.correspondence_mean);
  if (e.colour_y_psnr.frames > 0)
    summary["colour"] = {{"frames", e.colour_y_psnr.frames},
                         {"y_psnr_db", lowest_json(e.colour_y_psnr)},
                         {"cb_psnr_db", lowest_json(e.colour_cb_psnr)},
                         {"cr_psnr_db", lowest_json(e.colour_cr_psnr)},
                         {"delta_e2000", over_json(e.colour_delta_e)}};
  json frames = json::array();
  for (const FrameEvaluation& f : e.frames) frames.push_back(frame_evaluation_json(f));
  return {{"summary", summary}, {"per_frame", frames}};
}

json remesh_json(const RemeshReport& r, double min_angle_threshold) {
  return {{"vertices_in", r.vertices_in},
          {"faces_in", r.faces_in},
          {"vertices_out", r.vertices_out},
          {"faces_out", r.faces_out},
          {"target_edge", r.target_edge},
          {"min_angle_deg", r.min_angle},
          {"max_angle_deg", r.max_angle},
          {"fraction_min_angle_ok", r.fraction_min_angle_ok},
          {"min_angle_threshold_deg", min_angle_threshold},
          {"edge_mean", r.edge_mean},
          {"edge_stddev", r.edge_stddev},
          {"edge_spread", r.edge_mean > 0 ? r.edge_stddev / r.edge_mean : 0.0},
          {"constrained_edges", r.feature_edges},
          {"short_features_dropped", r.short_features_dropped},
          {"repaired",
           {{"degenerate_faces_dropped", r.degenerate_faces_dropped},
            {"non_manifold_edges_opened", r.non_manifold_edges_opened},
            {"non_manifold_vertices_split", r.non_manifold_vertices_split},
            {"small_component_faces_dropped", r.small_component_faces_dropped}}},
          {"seconds", r.seconds},
          {"phase_seconds",
           {{"setup", r.phases.setup},
            {"split", r.phases.split},
            {"collapse", r.phases.collapse},
            {"flip", r.phases.flip},
            {"relax_project", r.phases.relax},
            {"angle_pass", r.phases.angle},
            {"uv_transfer", r.phases.uv}}}};
}

json distance_json(const TwoWayDistance& d, std::size_t samples) {
  return {{"distance_method", samples ? "surface samples" : "vertices"},
          {"distance_samples_per_side", samples},
          {"hausdorff", d.hausdorff},
          {"mean_distance", d.mean},
          {"hausdorff_fraction_of_diagonal", d.hausdorff / d.diagonal},
          {"distance_seconds", d.seconds}};
}

json concat_json(const ConcatResult& result) {
  const StreamInfo& info = result.info;
  json parts = json::array();
  for (const ConcatPart& p : result.parts)
    parts.push_back({{"input", p.name},
                     {"first_frame", p.first_frame},
                     {"frames", p.frames},
                     {"segments", p.segments},
                     {"first_input_frame", p.chunk.first}});
  return {{"frames", info.frames},
          {"segments", info.segments},
          {"bytes", result.bytes},
          {"fps", info.fps},
          {"tolerance", info.tolerance},
          {"units", info.units},
          {"chunk", chunk_json(*info.chunk)},
          {"parts", parts}};
}

json concat_json(const PackageConcatResult& result) {
  const PackageManifest& m = result.manifest;
  json parts = json::array(), renditions = json::array();
  for (const PackageConcatPart& p : result.parts)
    parts.push_back({{"input", p.name},
                     {"first_frame", p.first_frame},
                     {"frames", p.frames},
                     {"groups", p.groups},
                     {"first_input_frame", p.chunk.first}});
  for (const PackageManifest::Rendition& r : m.renditions)
    renditions.push_back({{"id", r.id},
                          {"bandwidth_bps", r.bandwidth_bps},
                          {"average_bandwidth_bps", r.average_bandwidth_bps},
                          {"key_vertices", r.key_vertices}});
  return {{"frames", m.frames},
          {"groups", m.groups.size()},
          {"files", result.files.size()},
          {"bytes", result.bytes},
          {"fps", m.fps},
          {"units", m.units},
          {"chunk", chunk_json(*m.chunk)},
          {"renditions", renditions},
          {"parts", parts}};
}

}  // namespace tempomesh
