// tempomesh decode: a .tmv stream back to mesh files.
#include "commands.h"

#include "tempomesh/codec/refine.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/glb_export.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/package/package_reader.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>

namespace tempomesh::cli {
namespace {

/// How a decoded frame is written: each coordinate to a hundredth of the stream's tolerance
/// (a vertex moves by at most 1.7 % of what the codec already may; Liam at its default
/// tolerance, 0.48 mm: 3 decimals, a frame's OBJ 1.59 MB instead of 2.31 MB with every
/// double's 17 digits), texture coordinates to a quarter of the finest UV grid the codec
/// codes over the frame's UV range (20 bits; 7 decimals over [0, 1]).
WriteOptions decoded_write_options(double tolerance, const Mesh& mesh) {
  WriteOptions o;
  o.position_resolution = tolerance > 0 ? tolerance / 100 : 0.0;
  if (!mesh.uvs.empty()) {
    Vec2 lo = mesh.uvs[0], hi = mesh.uvs[0];
    for (const Vec2& t : mesh.uvs) {
      lo = lo.cwiseMin(t);
      hi = hi.cwiseMax(t);
    }
    const double range = (hi - lo).maxCoeff();
    o.uv_resolution = range > 0 ? range * std::ldexp(1.0, -22) : 0.0;
  }
  return o;
}

/// The texture files that the key frames of the segments holding [first, last] name (a
/// stream without a texture track), found where the stream says (its folder): each to be
/// copied into `folder` under its own file name (`_2`, `_3` ... on a clash), so that the
/// decoded frames' MTLs name a file beside them wherever the output goes. One that is
/// missing is left as the stream names it, with a line in `warnings` (printed once the decode
/// succeeded); a damaged segment is left to the decode.
std::map<std::string, std::filesystem::path> texture_copies(const StreamReader& reader,
                                                            const std::filesystem::path& folder,
                                                            std::size_t first, std::size_t last,
                                                            std::vector<std::string>& warnings) {
  std::map<std::string, std::filesystem::path> copies;
  std::set<std::string> names, missing;
  for (std::size_t i = 0; i < reader.segments().size(); ++i) {
    const SegmentInfo& seg = reader.segments()[i];
    if (std::size_t{seg.first_frame} + seg.frames <= first || seg.first_frame > last) continue;
    std::string reference;
    try {
      reference = reader.key_texture(i);
    } catch (const DecodeError&) {
      continue;  // a damaged segment: the decode reports it (or skips it with --skip-damaged)
    }
    if (reference.empty()) continue;
    const std::string from = reader.resolve_texture(reference);  // what the decoded frames name
    if (copies.count(from) || missing.count(from)) continue;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(from, ec)) {
      missing.insert(from);
      warnings.push_back(
          fmt::format("{}: the texture {} (named by the key frame of frames {}-{}) is not there "
                      "(copy it beside the stream); the MTLs name it anyway",
                      reader.name(), from, seg.first_frame, seg.first_frame + seg.frames - 1));
      continue;
    }
    const std::filesystem::path file = std::filesystem::path(from).filename();
    if (std::filesystem::equivalent(from, folder / file, ec)) continue;  // decoding beside the stream
    std::string name = file.string();
    for (int k = 2; names.count(name); ++k)
      name = file.stem().string() + "_" + std::to_string(k) + file.extension().string();
    names.insert(name);
    copies[from] = folder / name;
  }
  return copies;
}

/// glTF output's options (decode --format glb, export).
struct GlbArgs {
  std::string layout = "auto";  ///< auto, morph or frames
  bool meshopt = false, no_quantize = false;
  int jpeg_quality = 90, position_bits = 16;
  std::string units;  ///< Overrides the stream's.
};

struct DecodeArgs {
  std::string input, output, frames, format = "obj";
  bool skip_damaged = false, json = false, no_textures = false;
  OverwritePolicy overwrite;
  int subdivide = 0;
  std::size_t rendition = 0, every = 1;
  GlbArgs glb;
  bool export_file = false;  ///< tempomesh export: one .glb for every frame
};

/// A packaged stream's folder (a folder or its manifest.json, not a URL); empty otherwise.
std::filesystem::path package_folder(const std::string& input) {
  if (input.rfind("http://", 0) == 0) return {};
  const std::filesystem::path p(input);
  if (p.filename() == "manifest.json") return p.parent_path();
  return std::filesystem::is_directory(p) ? p : std::filesystem::path();
}

/// Whether the input is fetched over HTTP.
bool is_remote(const std::string& input) { return input.rfind("http://", 0) == 0; }

/// Metres per unit of a stream's `units` for glTF (which is in metres); a unit it
/// does not know, or none, is taken as metres with a warning.
double metres_per_unit(const std::string& units, const std::string& input,
                       std::vector<std::string>& warnings) {
  static const std::map<std::string, double> known = {
      {"mm", 0.001}, {"cm", 0.01}, {"m", 1.0}, {"in", 0.0254}, {"ft", 0.3048}};
  if (const auto it = known.find(units); it != known.end()) return it->second;
  warnings.push_back(
      fmt::format("{}: {} unit, so the glTF takes its coordinates as metres (--units mm, cm, m, in "
                  "or ft says what they are)",
                  input, units.empty() || units == "unknown" ? std::string("no") : "an unknown " + units));
  return 1.0;
}

/// A PNG or JPEG file's bytes as a glTF image (embedded as they are); IoError otherwise.
GlbImage glb_image(std::shared_ptr<const std::string> bytes, const std::string& name) {
  if (bytes->rfind("\x89PNG", 0) == 0) return {std::move(bytes), "image/png"};
  if (bytes->rfind("\xff\xd8", 0) == 0) return {std::move(bytes), "image/jpeg"};
  throw IoError(fmt::format("{}: not a PNG or JPEG", name));
}

/// Decoded frames gathered into key-frame groups for encode_glb: each group's
/// connectivity and UVs once, every kept frame's positions, and its texture
/// (the texture track's picture, as JPEG, or the key frame's texture file).
class GlbFrames {
 public:
  /// Key frames' texture files are found as the decoder names them, relative names
  /// under `texture_folder` when it is given (a package's folder); `remote`: not at all
  /// (a package over HTTP).
  GlbFrames(const DecodeArgs& args, bool texture_track, std::function<std::size_t(std::size_t)> group_of,
            std::filesystem::path texture_folder, bool remote, std::vector<std::string>& warnings)
      : args_(args),
        texture_track_(texture_track),
        group_of_(std::move(group_of)),
        texture_folder_(std::move(texture_folder)),
        remote_(remote),
        warnings_(warnings) {
    if (args.glb.layout == "morph" || (args.glb.layout == "auto" && !texture_track))
      layout_ = GlbLayout::morph;
    if (layout_ == GlbLayout::morph && texture_track && !args.no_textures)
      warnings_.push_back(
          fmt::format("{}: the morph layout holds one texture per group, its first frame's "
                      "(--glb-layout frames keeps every frame's)",
                      args.input));
  }

  [[nodiscard]] GlbLayout layout() const { return layout_; }

  /// Frame `frame` (to be written), its picture from the texture track or null.
  /// Returns the group it finished, when it starts a new one.
  std::optional<GlbGroup> add(std::size_t frame, const Mesh& mesh, const Image* picture) {
    std::optional<GlbGroup> done;
    const std::size_t group = group_of_(frame);
    if (current_ && group != group_index_) done = take();
    if (!current_) {
      current_ = GlbGroup{};
      group_index_ = group;
      current_->mesh.faces = mesh.faces;
      current_->mesh.uvs = mesh.uvs;
      current_->mesh.uv_faces = mesh.uv_faces;
      if (!args_.no_textures && !texture_track_) key_texture(mesh);
    } else if (mesh.faces != current_->mesh.faces || mesh.positions.size() != current_->frames[0].size()) {
      throw DecodeError(
          fmt::format("{}: frame {} does not have its group's connectivity", args_.input, frame));
    }
    current_->frames.push_back(mesh.positions);
    current_->frame_numbers.push_back(frame);
    if (picture && (layout_ == GlbLayout::frames || current_->pictures.empty()))
      current_->pictures.push_back(
          {std::make_shared<const std::string>(encode_jpeg(*picture, args_.glb.jpeg_quality)), "image/jpeg"});
    return done;
  }

  /// The last group, if any frame is left.
  std::optional<GlbGroup> finish() {
    if (!current_) return std::nullopt;
    return take();
  }

 private:
  GlbGroup take() {
    GlbGroup g = std::move(*current_);
    current_.reset();
    return g;
  }

  /// The key frame's texture (a stream without a texture track): its file, read once.
  void key_texture(const Mesh& mesh) {
    if (mesh.texture_path.empty() && !mesh.texture_data) return;
    auto it = files_.find(mesh.texture_path);
    if (it == files_.end()) {
      std::optional<GlbImage> image;
      try {
        if (mesh.texture_data) {
          image = glb_image(mesh.texture_data, "the key frame's embedded texture");
        } else if (remote_) {
          throw IoError(fmt::format("{}: a packaged stream's key frame textures are not fetched over HTTP",
                                    mesh.texture_path));
        } else {
          std::filesystem::path file(mesh.texture_path);
          if (file.is_relative() && !texture_folder_.empty()) file = texture_folder_ / file;
          image = glb_image(std::make_shared<const std::string>(read_regular_file(file)), file.string());
        }
      } catch (const Error& e) {
        warnings_.push_back(
            fmt::format("{}: the key frames' texture is left out of the glTF ({})", args_.input, e.what()));
      }
      it = files_.emplace(mesh.texture_path, image).first;
    }
    if (it->second) current_->pictures.push_back(*it->second);
  }

  const DecodeArgs& args_;
  bool texture_track_;
  std::function<std::size_t(std::size_t)> group_of_;
  std::filesystem::path texture_folder_;
  bool remote_ = false;
  std::vector<std::string>& warnings_;
  GlbLayout layout_ = GlbLayout::frames;
  std::optional<GlbGroup> current_;
  std::size_t group_index_ = 0;
  std::map<std::string, std::optional<GlbImage>> files_;
};

/// FOLDER's file of the group whose first written frame is `frame`: 00012.glb.
std::string glb_file_name(std::size_t frame) { return fmt::format("{:05}.glb", frame); }

/// Where decoded frames go as glTF: one file per group (decode --format glb,
/// FOLDER/NNNNN.glb named by its first frame) or one for all (export).
class GlbOutput {
 public:
  /// `units_of` says the stream's units once its first frame is decoded (a package's
  /// group streams name them, its manifest does not).
  GlbOutput(const DecodeArgs& args, double fps, std::function<std::string()> units_of, bool texture_track,
            std::function<std::size_t(std::size_t)> group_of, OutputSet& outputs,
            std::vector<std::string>& warnings)
      : args_(args),
        frames_(args, texture_track, std::move(group_of), package_folder(args.input), is_remote(args.input),
                warnings),
        outputs_(outputs),
        units_of_(std::move(units_of)),
        warnings_(warnings) {
    options_.layout = frames_.layout();
    options_.fps = fps / static_cast<double>(args.every);
    options_.quantize = !args.glb.no_quantize;
    options_.position_bits = args.glb.position_bits;
    options_.meshopt = args.glb.meshopt;
  }

  void add(std::size_t frame, const Mesh& mesh, const Image* picture) {
    if (!units_known_) {
      options_.metres_per_unit =
          metres_per_unit(args_.glb.units.empty() ? units_of_() : args_.glb.units, args_.input, warnings_);
      units_known_ = true;
    }
    if (auto g = frames_.add(frame, mesh, picture)) done(std::move(*g));
  }

  /// Writes what is left; the report's "glb" entries.
  nlohmann::json finish() {
    if (auto g = frames_.finish()) done(std::move(*g));
    if (args_.export_file && !groups_.empty()) write(args_.output, groups_);
    return files_;
  }

  [[nodiscard]] std::size_t bytes() const { return bytes_; }

 private:
  void done(GlbGroup g) {
    if (args_.export_file) {
      groups_.push_back(std::move(g));
      return;
    }
    const std::filesystem::path path =
        std::filesystem::path(args_.output) / glb_file_name(g.frame_numbers[0]);
    write(path, {std::move(g)});
  }

  void write(const std::filesystem::path& path, const std::vector<GlbGroup>& groups) {
    GlbResult r;
    try {
      r = encode_glb(groups, options_);
    } catch (const MeshError& e) {
      throw Error(fmt::format("{}: {}", path.string(), e.what()));
    }
    outputs_.write(path, r.bytes);
    bytes_ += r.bytes.size();
    files_.push_back({{"file", path.string()},
                      {"layout", options_.layout == GlbLayout::morph ? "morph" : "frames"},
                      {"meshopt", options_.meshopt},
                      {"quantized", options_.quantize},
                      {"groups", r.groups},
                      {"frames", r.frames},
                      {"first_frame", groups.front().frame_numbers.front()},
                      {"bytes", r.bytes.size()},
                      {"geometry_bytes", r.geometry_bytes},
                      {"image_bytes", r.image_bytes},
                      {"images", r.images},
                      {"vertices", r.vertices},
                      {"morph_targets", r.morph_targets},
                      {"max_position_error", r.max_position_error},
                      {"seconds", r.animation_seconds}});
    note(fmt::format("decode: {} frames -> {} ({} bytes)", r.frames, path.string(), r.bytes.size()));
  }

  const DecodeArgs& args_;
  GlbFrames frames_;
  OutputSet& outputs_;
  std::function<std::string()> units_of_;
  std::vector<std::string>& warnings_;
  bool units_known_ = false;
  GlbOptions options_;
  std::vector<GlbGroup> groups_;
  nlohmann::json files_ = nlohmann::json::array();
  std::size_t bytes_ = 0;
};

/// The index of the group (first frame, frames; in order, tiling the frames) that holds a frame.
std::function<std::size_t(std::size_t)> group_of(std::vector<std::pair<std::size_t, std::size_t>> spans) {
  return [spans = std::move(spans)](std::size_t frame) {
    const auto it = std::upper_bound(spans.begin(), spans.end(), frame,
                                     [](std::size_t f, const auto& s) { return f < s.first; });
    return static_cast<std::size_t>(it - spans.begin()) - (it == spans.begin() ? 0 : 1);
  };
}

/// ", as 3 .glb files (12.3 MB)" for a text report; "" when no glTF was written.
std::string glb_summary(const nlohmann::json& files) {
  if (!files.is_array() || files.empty()) return "";
  std::size_t bytes = 0;
  for (const auto& f : files) bytes += f["bytes"].get<std::size_t>();
  return fmt::format(", as {} .glb file{} ({:.1f} MB)", files.size(), files.size() == 1 ? "" : "s",
                     1e-6 * static_cast<double>(bytes));
}

/// The .glb files decode --format glb writes for groups (first frame, frames)
/// holding frames [first, last] of which every `every`-th from `first` is kept.
std::vector<std::filesystem::path> planned_glb_files(
    const DecodeArgs& args, const std::vector<std::pair<std::size_t, std::size_t>>& groups, std::size_t first,
    std::size_t last) {
  if (args.export_file) return {args.output};
  std::vector<std::filesystem::path> files;
  for (const auto& [start, count] : groups) {
    std::size_t f = std::max(first, start);
    const std::size_t end = std::min(last, start + count - 1);
    if (const std::size_t r = (f - first) % args.every; r != 0) f += args.every - r;
    if (f <= end && start <= last) files.push_back(std::filesystem::path(args.output) / glb_file_name(f));
  }
  return files;
}

/// A packaged stream (docs/STREAMING.md): a URL, a folder with a manifest, or the manifest.
bool is_package(const std::string& input) {
  const std::filesystem::path p(input);
  return input.rfind("http://", 0) == 0 || p.filename() == "manifest.json" ||
         (std::filesystem::is_directory(p) && std::filesystem::exists(p / "manifest.json"));
}

/// Whether frame `f` of the range is written (--every N keeps first, first + N, ...).
bool kept(std::size_t f, std::size_t first, std::size_t every) { return (f - first) % every == 0; }

/// Decodes frames of one rendition of a package, fetching only their groups.
void run_decode_package(DecodeArgs& args, FrameFormat format, bool glb) {
  const FrameRange range = frame_range_option(args.frames);  // before anything is fetched
  PackageReader package = PackageReader::open(args.input);
  const PackageManifest& m = package.manifest();
  const std::size_t first = range.first;
  std::size_t last = range.last;
  if (first >= m.frames) throw Error(fmt::format("{}: no frame in the range {}", args.input, args.frames));
  last = std::min(last, m.frames - 1);
  if (args.rendition >= m.renditions.size())
    throw Error(fmt::format("--rendition {}: {} has renditions 0 to {}", args.rendition, args.input,
                            m.renditions.size() - 1));
  const bool textures =
      m.renditions[args.rendition].texture && !args.no_textures && (format == FrameFormat::obj || glb);
  const std::filesystem::path folder(args.output);
  std::vector<std::filesystem::path> planned;
  std::size_t wanted = 0;
  for (std::size_t f = first; f <= last; ++f) {
    if (!kept(f, first, args.every)) continue;
    ++wanted;
    if (glb) continue;
    for (auto& p : frame_outputs(folder, f, format)) planned.push_back(std::move(p));
    if (textures) planned.push_back(folder / texture_file_name(f));
  }
  std::vector<std::pair<std::size_t, std::size_t>> group_spans;
  for (const PackageManifest::Group& g : m.groups) group_spans.emplace_back(g.first_frame, g.frames);
  if (glb) planned = planned_glb_files(args, group_spans, first, last);
  check_outputs(planned, {{}, {}}, args.overwrite);
  OutputSet outputs;
  outputs.make_folder(args.export_file ? folder.parent_path() : folder);
  std::vector<std::string> warnings;
  std::optional<GlbOutput> glb_out;
  if (glb)
    glb_out.emplace(
        args, m.fps, [&package] { return package.stream_units(); }, textures, group_of(group_spans), outputs,
        warnings);
  ProgressBar bar("decode", wanted);
  std::size_t n = 0;
  const auto start = std::chrono::steady_clock::now();
  auto sink = [&](std::size_t frame, const Mesh& decoded, const Image* picture) {
    if (!kept(frame, first, args.every)) return;
    Mesh mesh = args.subdivide > 0 ? subdivide_butterfly(decoded, args.subdivide) : decoded;
    if (glb_out) {
      glb_out->add(frame, mesh, picture);
      bar.update(++n);
      return;
    }
    if (picture) {
      const std::filesystem::path png = folder / texture_file_name(frame);
      outputs.write(png, encode_png(*picture));
      mesh.texture_path = png.string();
    }
    for (const FileContent& f : format_mesh(folder / frame_file_name(frame, format), mesh,
                                            decoded_write_options(package.stream_tolerance(), mesh)))
      outputs.write(f.path, f.bytes);
    note(fmt::format("decode: frame {} -> {}", frame, (folder / frame_file_name(frame, format)).string()));
    bar.update(++n);
  };
  std::size_t skipped = 0;
  if (!args.skip_damaged) {
    package.decode(args.rendition, first, last, textures, sink);
  } else {
    // Group by group: a damaged one (its size or hash, or its decoding) reported and left out.
    // Each file is checked before any of its frames is decoded.
    for (const PackageManifest::Group& g : m.groups) {
      const std::size_t end = g.first_frame + g.frames - 1;
      if (end < first || g.first_frame > last) continue;
      try {
        package.decode(args.rendition, std::max(first, g.first_frame), std::min(last, end), textures, sink);
      } catch (const DecodeError& e) {
        warn(fmt::format("skipped: {}", e.what()));
        ++skipped;
      }
    }
  }
  bar.finish();
  const nlohmann::json glb_files = glb_out ? glb_out->finish() : nlohmann::json();
  outputs.commit();
  for (const std::string& w : warnings) warn(w);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (args.json) {
    nlohmann::json j = {{"input", args.input},
                        {"output", args.output},
                        {"rendition", m.renditions[args.rendition].id},
                        {"frames_written", n},
                        {"frames_in_stream", m.frames},
                        {"bytes_fetched", package.bytes_fetched()},
                        {"groups_skipped", skipped},
                        {"textures", textures},
                        {"seconds", seconds}};
    if (glb_out) j["glb"] = glb_files;
    print_json(j);
    return;
  }
  std::printf("%s", fmt::format("{} -> {}: {} of {} frames of rendition {}{}, {} bytes fetched, {:.1f} s\n",
                                args.input, args.output, n, m.frames, m.renditions[args.rendition].id,
                                glb_summary(glb_files), package.bytes_fetched(), seconds)
                        .c_str());
}

void run_decode(DecodeArgs& args) {
  const bool glb = args.format == "glb";
  if (!glb && args.format != "obj" && args.format != "ply")
    throw UsageError(fmt::format("--format {}: expected obj, ply or glb", args.format));
  const FrameFormat format = glb ? FrameFormat::obj : parse_format_option(args.format);
  if (glb && args.glb.meshopt && !glb_meshopt_available())
    throw UsageError("--meshopt: this build has no meshoptimizer (Debian's libmeshoptimizer-dev)");
  if (args.export_file && std::filesystem::path(args.output).extension() != ".glb")
    throw UsageError(fmt::format("-o {}: export writes a .glb file", args.output));
  if (is_package(args.input)) {
    run_decode_package(args, format, glb);
    return;
  }
  const FrameRange range = frame_range_option(args.frames);  // before the stream is read
  const StreamReader reader = StreamReader::open(args.input);
  DecodeOptions o;
  o.skip_damaged = args.skip_damaged;
  o.first = range.first;
  o.last = range.last;
  const std::size_t total = reader.info().frames;
  const std::filesystem::path folder(args.output);
  // With a texture track, each frame's picture as FOLDER/%05d.png beside its
  // mesh, named by the MTL relative to it (the folder can be moved).
  const bool textures =
      reader.info().has_texture() && !args.no_textures && (format == FrameFormat::obj || glb);
  std::vector<std::filesystem::path> planned;
  std::size_t wanted = 0;
  for (std::size_t f = o.first; f < total && f <= o.last; ++f) {
    if (!kept(f, o.first, args.every)) continue;
    ++wanted;
    if (glb) continue;
    for (auto& p : frame_outputs(folder, f, format)) planned.push_back(std::move(p));
    if (textures) planned.push_back(folder / texture_file_name(f));
  }
  std::vector<std::pair<std::size_t, std::size_t>> group_spans;
  for (const SegmentInfo& s : reader.segments()) group_spans.emplace_back(s.first_frame, s.frames);
  if (glb) planned = planned_glb_files(args, group_spans, o.first, std::min<std::size_t>(o.last, total - 1));
  std::vector<std::string> warnings;
  // Both frame formats name the texture (OBJ in its MTL, PLY in a TextureFile comment); a
  // glTF embeds it.
  const std::map<std::string, std::filesystem::path> copies =
      args.no_textures || reader.info().has_texture() || glb
          ? std::map<std::string, std::filesystem::path>{}
          : texture_copies(reader, folder, o.first, o.last, warnings);
  const std::size_t textures_missing = warnings.size();  // texture_copies' warnings only
  for (const auto& [from, to] : copies) planned.push_back(to);
  check_outputs(planned, {{}, {args.input}}, args.overwrite);
  // Every frame is staged beside its destination and moved into place only
  // when the whole decode succeeded.
  OutputSet outputs;
  outputs.make_folder(args.export_file ? folder.parent_path() : folder);
  std::optional<GlbOutput> glb_out;
  if (glb)
    glb_out.emplace(
        args, reader.info().fps, [&reader] { return reader.info().units; }, textures, group_of(group_spans),
        outputs, warnings);
  for (const auto& [from, to] : copies) outputs.write(to, read_regular_file(from));
  ProgressBar bar("decode", wanted);
  nlohmann::json damaged = nlohmann::json::array();
  double decode_seconds = 0.0, write_seconds = 0.0;
  auto t_last = std::chrono::steady_clock::now();
  std::size_t done = 0;
  double texture_seconds = 0.0;
  // The texture track's decoder for the segment being decoded (restarted at
  // each segment's first frame: every group decodes on its own).
  std::unique_ptr<VideoGroupDecoder> video;
  SegmentTexture segment_texture;
  std::size_t texture_first = 0;
  const std::size_t decoded_frames = reader.decode(
      [&](std::size_t frame, const Mesh& decoded) {
        const auto t0 = std::chrono::steady_clock::now();
        decode_seconds += std::chrono::duration<double>(t0 - t_last).count();
        // A frame --every leaves out is decoded (its group's texture decoder needs every picture in
        // order) but not written.
        const bool keep = kept(frame, o.first, args.every);
        std::string texture_path;
        Image picture;
        double frame_texture_seconds = 0.0;
        if (textures) {
          const auto t1 = std::chrono::steady_clock::now();
          const auto& segs = reader.segments();
          const auto seg = std::find_if(segs.begin(), segs.end(), [&](const SegmentInfo& s) {
            return frame >= s.first_frame && frame < std::size_t{s.first_frame} + s.frames;
          });
          const auto index = static_cast<std::size_t>(seg - segs.begin());
          if (!video || frame < texture_first || frame >= texture_first + segment_texture.packets.size() ||
              frame == seg->first_frame) {
            segment_texture = reader.segment_texture(index);
            const auto codec = video_codec_from_id(segment_texture.codec);
            if (!codec) throw DecodeError(args.input + ": unknown texture codec");
            video =
                std::make_unique<VideoGroupDecoder>(*codec, segment_texture.width, segment_texture.height);
            texture_first = seg->first_frame;
            // Frames before the range's first in this group are decoded, not written.
            for (std::size_t k = texture_first; k < frame; ++k) {
              const auto& p = segment_texture.packets[k - texture_first];
              (void)video->decode(p.data(), p.size());
            }
          }
          const auto& p = segment_texture.packets[frame - texture_first];
          picture = video->decode(p.data(), p.size());
          if (keep && !glb_out) {
            const std::filesystem::path png = folder / texture_file_name(frame);
            outputs.write(png, encode_png(picture));
            texture_path = png.string();
          }
          frame_texture_seconds =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
          texture_seconds += frame_texture_seconds;
        }
        if (!keep) {
          t_last = std::chrono::steady_clock::now();
          return;
        }
        Mesh mesh = args.subdivide > 0 ? subdivide_butterfly(decoded, args.subdivide) : decoded;
        if (glb_out) {
          glb_out->add(frame, mesh, textures ? &picture : nullptr);
          t_last = std::chrono::steady_clock::now();
          write_seconds += std::chrono::duration<double>(t_last - t0).count() - frame_texture_seconds;
          bar.update(++done);
          return;
        }
        const std::filesystem::path path = folder / frame_file_name(frame, format);
        if (textures) {
          mesh.texture_path = texture_path;
        } else if (const auto copy = copies.find(mesh.texture_path); copy != copies.end()) {
          mesh.texture_path = copy->second.string();
        }
        for (const FileContent& f :
             format_mesh(path, mesh, decoded_write_options(reader.info().tolerance, mesh)))
          outputs.write(f.path, f.bytes);
        t_last = std::chrono::steady_clock::now();
        write_seconds += std::chrono::duration<double>(t_last - t0).count() - frame_texture_seconds;
        note(fmt::format("decode: frame {} -> {}", frame, path.string()));
        bar.update(++done);
      },
      o,
      [&](const SegmentInfo& s, const DecodeError& e) {
        damaged.push_back({{"first_frame", s.first_frame}, {"frames", s.frames}, {"error", e.what()}});
        warn(fmt::format("skipped: {}", e.what()));
      });
  bar.finish();
  const std::size_t n = done;
  if (decoded_frames == 0 && damaged.empty())
    throw Error(fmt::format("{}: no frame in the range {}", args.input, args.frames));
  if (decoded_frames == 0)
    throw Error(fmt::format("{}: every segment in the range is damaged; no frame decoded", args.input));
  if (n == 0)
    throw Error(
        fmt::format("{}: the frames --every {} keeps are all in damaged segments", args.input, args.every));
  const auto t_finish = std::chrono::steady_clock::now();
  const nlohmann::json glb_files = glb_out ? glb_out->finish() : nlohmann::json();
  write_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_finish).count();
  outputs.commit();
  for (const std::string& w : warnings) warn(w);
  if (args.json) {
    nlohmann::json j = {{"input", args.input},
                        {"output", args.output},
                        {"frames_written", n},
                        {"frames_in_stream", total},
                        {"damaged_segments", damaged},
                        {"decode_seconds", decode_seconds},
                        {"write_seconds", write_seconds},
                        {"textures", textures},
                        {"texture_files_copied", copies.size()},
                        {"texture_files_missing", textures_missing},
                        {"texture_seconds", texture_seconds}};
    if (glb_out) j["glb"] = glb_files;
    print_json(j);
    return;
  }
  std::printf("%s",
              fmt::format("{} -> {}: {} of {} frames{} ({:.2f} ms per frame decoding, {:.2f} ms writing){}\n",
                          args.input, args.output, n, total, glb_summary(glb_files),
                          decoded_frames ? 1e3 * decode_seconds / static_cast<double>(decoded_frames) : 0.0,
                          n ? 1e3 * write_seconds / static_cast<double>(n) : 0.0,
                          damaged.empty() ? "" : fmt::format("; {} damaged segments skipped", damaged.size()))
                  .c_str());
}

}  // namespace

/// The options decode --format glb and export share.
void add_glb_options(CLI::App* cmd, GlbArgs& glb) {
  cmd->add_option("--glb-layout", glb.layout,
                  "glTF: each group's frames as morph targets of its first (morph), as one mesh per frame "
                  "(frames: the only layout with a texture per frame), or auto (frames with a texture "
                  "track, morph otherwise)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "morph", "frames"}));
  cmd->add_flag("--meshopt", glb.meshopt,
                "glTF: compress vertices and indices with EXT_meshopt_compression (three.js and Babylon.js "
                "read it, Blender does not)");
  cmd->add_option("--position-bits", glb.position_bits,
                  "glTF: bits of the position grid over each group's box (KHR_mesh_quantization; 14 is "
                  "gltfpack's default: a smaller file, 4x the error)")
      ->capture_default_str()
      ->check(CLI::Range(8, 16));
  cmd->add_flag("--no-quantize", glb.no_quantize,
                "glTF: 32-bit float positions and UVs instead of KHR_mesh_quantization's integers");
  cmd->add_option("--jpeg-quality", glb.jpeg_quality, "glTF: JPEG quality of the texture track's pictures")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--units", glb.units,
                  "glTF: the unit of the stream's coordinates (mm, cm, m, in, ft) when the stream names none "
                  "or the wrong one (glTF is in metres)")
      ->check(CLI::IsMember({"mm", "cm", "m", "in", "ft"}));
}

/// The options decode and export share.
void add_decode_options(CLI::App* cmd, DecodeArgs& args) {
  cmd->add_option("input", args.input,
                  "Stream (.tmv), or a packaged stream: its folder, manifest.json or "
                  "http://HOST:PORT/.../manifest.json")
      ->required();
  cmd->add_option("--rendition", args.rendition, "Of a packaged stream: which rendition (0: the finest)")
      ->capture_default_str();
  cmd->add_option("--frames", args.frames,
                  "Only frames A-B (A-: to the end; A: one frame); decodes only the segments needed");
  cmd->add_option("--every", args.every,
                  "Write only every N-th of those frames, from the first (each is still decoded: a frame "
                  "needs its group's)")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->add_option(
         "--subdivide", args.subdivide,
         "Refine each decoded frame by this many levels of butterfly subdivision (4x the faces per level)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxSubdivisionLevels));
  cmd->add_flag("--skip-damaged", args.skip_damaged,
                "Skip damaged segments (reported on stderr) and decode the others");
  cmd->add_flag("--json", args.json, "Print a JSON report on stdout");
  add_overwrite_flags(cmd, args.overwrite);
}

void add_decode(CLI::App& app) {
  auto args = std::make_shared<DecodeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "decode",
      "Decode a .tmv stream into OUTDIR/%05d.obj (or .ply) with UVs, or one OUTDIR/%05d.glb per group.");
  add_decode_options(cmd, *args);
  cmd->add_option("-o,--output", args->output, "Output folder")->required();
  cmd->add_option(
         "--format", args->format,
         "Output format: obj, ply, or glb (glTF 2.0 binary: one file per key-frame group, its frames "
         "animated; see export for one file)")
      ->capture_default_str();
  cmd->add_flag("--no-textures", args->no_textures,
                "Do not decode the texture track (by default each frame's texture is written as "
                "OUTDIR/%05d.png, named by its MTL; a glTF embeds it)");
  add_glb_options(cmd, args->glb);
  cmd->callback([args] { run_decode(*args); });
}

void add_export(CLI::App& app) {
  auto args = std::make_shared<DecodeArgs>();
  args->format = "glb";
  args->export_file = true;
  CLI::App* cmd = app.add_subcommand("export",
                                     "Decode a stream into one glTF 2.0 binary (.glb) that plays in Blender, "
                                     "three.js and Unity: every key-frame "
                                     "group a mesh, its frames animated, one after another on one timeline.");
  add_decode_options(cmd, *args);
  cmd->add_option("-o,--output", args->output, "Output file (.glb)")->required();
  cmd->add_flag("--no-textures", args->no_textures, "Leave the textures out");
  add_glb_options(cmd, args->glb);
  cmd->callback([args] { run_decode(*args); });
}

}  // namespace tempomesh::cli
