// tempomesh decode: a .tmv stream back to mesh files.
#include "commands.h"

#include "tempomesh/codec/refine.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/log.h"
#include "tempomesh/core/progress.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/stream/package_reader.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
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

struct DecodeArgs {
  std::string input, output, frames, format = "obj";
  bool skip_damaged = false, json = false, no_textures = false;
  OverwritePolicy overwrite;
  int subdivide = 0;
  std::size_t rendition = 0, every = 1;
};

/// A packaged stream (docs/STREAMING.md): a URL, a folder with a manifest, or the manifest.
bool is_package(const std::string& input) {
  const std::filesystem::path p(input);
  return input.rfind("http://", 0) == 0 || p.filename() == "manifest.json" ||
         (std::filesystem::is_directory(p) && std::filesystem::exists(p / "manifest.json"));
}

/// Whether frame `f` of the range is written (--every N keeps first, first + N, ...).
bool kept(std::size_t f, std::size_t first, std::size_t every) { return (f - first) % every == 0; }

/// Decodes frames of one rendition of a package, fetching only their groups.
void run_decode_package(DecodeArgs& args, FrameFormat format) {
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
      m.renditions[args.rendition].texture && !args.no_textures && format == FrameFormat::obj;
  const std::filesystem::path folder(args.output);
  std::vector<std::filesystem::path> planned;
  std::size_t wanted = 0;
  for (std::size_t f = first; f <= last; ++f) {
    if (!kept(f, first, args.every)) continue;
    ++wanted;
    for (auto& p : frame_outputs(folder, f, format)) planned.push_back(std::move(p));
    if (textures) planned.push_back(folder / texture_file_name(f));
  }
  check_outputs(planned, {{}, {}}, args.overwrite);
  OutputSet outputs;
  outputs.make_folder(folder);
  ProgressBar bar("decode", wanted);
  std::size_t n = 0;
  const auto start = std::chrono::steady_clock::now();
  auto sink = [&](std::size_t frame, const Mesh& decoded, const Image* picture) {
    if (!kept(frame, first, args.every)) return;
    Mesh mesh = args.subdivide > 0 ? subdivide_butterfly(decoded, args.subdivide) : decoded;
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
  outputs.commit();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (args.json) {
    print_json({{"input", args.input},
                {"output", args.output},
                {"rendition", m.renditions[args.rendition].id},
                {"frames_written", n},
                {"frames_in_stream", m.frames},
                {"bytes_fetched", package.bytes_fetched()},
                {"groups_skipped", skipped},
                {"textures", textures},
                {"seconds", seconds}});
    return;
  }
  std::printf("%s", fmt::format("{} -> {}: {} of {} frames of rendition {}, {} bytes fetched, {:.1f} s\n",
                                args.input, args.output, n, m.frames, m.renditions[args.rendition].id,
                                package.bytes_fetched(), seconds)
                        .c_str());
}

void run_decode(DecodeArgs& args) {
  const FrameFormat format = parse_format_option(args.format);
  if (is_package(args.input)) {
    run_decode_package(args, format);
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
  const bool textures = reader.info().has_texture() && !args.no_textures && format == FrameFormat::obj;
  std::vector<std::filesystem::path> planned;
  std::size_t wanted = 0;
  for (std::size_t f = o.first; f < total && f <= o.last; ++f) {
    if (!kept(f, o.first, args.every)) continue;
    ++wanted;
    for (auto& p : frame_outputs(folder, f, format)) planned.push_back(std::move(p));
    if (textures) planned.push_back(folder / texture_file_name(f));
  }
  std::vector<std::string> warnings;
  // Both frame formats name the texture (OBJ in its MTL, PLY in a TextureFile comment).
  const std::map<std::string, std::filesystem::path> copies =
      args.no_textures || reader.info().has_texture()
          ? std::map<std::string, std::filesystem::path>{}
          : texture_copies(reader, folder, o.first, o.last, warnings);
  for (const auto& [from, to] : copies) planned.push_back(to);
  check_outputs(planned, {{}, {args.input}}, args.overwrite);
  // Every frame is staged beside its destination and moved into place only
  // when the whole decode succeeded.
  OutputSet outputs;
  outputs.make_folder(folder);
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
          const Image picture = video->decode(p.data(), p.size());
          if (keep) {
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
        const std::filesystem::path path = folder / frame_file_name(frame, format);
        Mesh mesh = args.subdivide > 0 ? subdivide_butterfly(decoded, args.subdivide) : decoded;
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
  outputs.commit();
  for (const std::string& w : warnings) warn(w);
  if (args.json) {
    const nlohmann::json j = {{"input", args.input},
                              {"output", args.output},
                              {"frames_written", n},
                              {"frames_in_stream", total},
                              {"damaged_segments", damaged},
                              {"decode_seconds", decode_seconds},
                              {"write_seconds", write_seconds},
                              {"textures", textures},
                              {"texture_files_copied", copies.size()},
                              {"texture_files_missing", warnings.size()},
                              {"texture_seconds", texture_seconds}};
    print_json(j);
    return;
  }
  std::printf("%s",
              fmt::format("{} -> {}: {} of {} frames ({:.2f} ms per frame decoding, {:.2f} ms writing){}\n",
                          args.input, args.output, n, total,
                          decoded_frames ? 1e3 * decode_seconds / static_cast<double>(decoded_frames) : 0.0,
                          n ? 1e3 * write_seconds / static_cast<double>(n) : 0.0,
                          damaged.empty() ? "" : fmt::format("; {} damaged segments skipped", damaged.size()))
                  .c_str());
}

}  // namespace

void add_decode(CLI::App& app) {
  auto args = std::make_shared<DecodeArgs>();
  CLI::App* cmd =
      app.add_subcommand("decode", "Decode a .tmv stream into OUTDIR/%05d.obj (or .ply), with UVs.");
  cmd->add_option("input", args->input,
                  "Stream (.tmv), or a packaged stream: its folder, manifest.json or "
                  "http://HOST:PORT/.../manifest.json")
      ->required();
  cmd->add_option("--rendition", args->rendition, "Of a packaged stream: which rendition (0: the finest)")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output, "Output folder")->required();
  cmd->add_option("--frames", args->frames,
                  "Only frames A-B (A-: to the end; A: one frame); decodes only the segments needed");
  cmd->add_option("--every", args->every,
                  "Write only every N-th of those frames, from the first (each is still decoded: a frame "
                  "needs its group's)")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->add_option("--format", args->format, "Output format: obj or ply")->capture_default_str();
  cmd->add_option(
         "--subdivide", args->subdivide,
         "Refine each decoded frame by this many levels of butterfly subdivision (4x the faces per level)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxSubdivisionLevels));
  cmd->add_flag("--no-textures", args->no_textures,
                "Do not decode the texture track (by default each frame's texture is written as "
                "OUTDIR/%05d.png, named by its MTL)");
  cmd->add_flag("--skip-damaged", args->skip_damaged,
                "Skip damaged segments (reported on stderr) and decode the others");
  cmd->add_flag("--json", args->json, "Print a JSON report on stdout");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_decode(*args); });
}

}  // namespace tempomesh::cli
