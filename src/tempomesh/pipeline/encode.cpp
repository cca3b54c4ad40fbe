#include "tempomesh/pipeline/encode.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/io/image.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <system_error>

namespace tempomesh {

std::uint64_t uncompressed_bytes(const Mesh& mesh) {
  std::uint64_t b = 12ull * mesh.positions.size() + 12ull * mesh.faces.size();
  if (mesh.has_uvs()) b += 8ull * mesh.uvs.size() + 12ull * mesh.uv_faces.size();
  return b;
}

std::optional<ChunkInfo> chunk_info(const Sequence& sequence) {
  if (!sequence.selected()) return std::nullopt;
  if (sequence.source_size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("{}: too many frames for a stream", sequence.source()));
  return ChunkInfo{static_cast<std::uint32_t>(sequence.source_frame(0)),
                   static_cast<std::uint32_t>(sequence.source_step()),
                   static_cast<std::uint32_t>(sequence.source_size())};
}

EncodeReport encode_sequence(const Sequence& sequence, const std::filesystem::path& output,
                             const EncodeOptions& options,
                             const std::function<void(const FrameReport&)>& on_frame,
                             const std::function<void(std::size_t)>& on_tracked) {
  if (sequence.size() == 0) throw Error("encode: the sequence has no frames");
  const auto start = std::chrono::steady_clock::now();
  EncodeReport report;
  Tracker tracker(options.track);
  std::unique_ptr<GroupWriter> writer;
  std::vector<FrameReport> pending;  // reported once their group is written
  double code_seconds = 0.0;
  std::size_t distance_frames = 0, vertices = 0;  // of the input distances
  double squares = 0.0;
  auto emit = [&](const std::vector<WrittenFrame>& coded) {
    for (const WrittenFrame& c : coded) {
      auto it = std::find_if(pending.begin(), pending.end(),
                             [&](const FrameReport& e) { return e.frame == c.frame; });
      if (it == pending.end()) throw Error("encode: a frame was coded twice");
      FrameReport f = *it;
      pending.erase(it);
      f.residual_vertices = c.residual_vertices;
      f.residual_faces = c.residual_faces;
      f.bytes = c.bytes;
      f.predictor = c.predictor;
      f.input_distance = writer->input_distances().at(c.frame);
      f.seconds += code_seconds / static_cast<double>(coded.size());
      if (report.texture) {
        const WrittenTexture& w = writer->textures().at(c.frame);
        f.texture_bytes = w.bytes;
        f.texture_quantizer = w.quantizer;
        f.bake_seconds = w.bake_seconds;
        f.video_seconds = w.video_seconds;
        f.texels_kept = w.bake.kept;
        report.texture_bytes += w.bytes;
      }
      report.key_frames += f.key;
      report.raw_file_bytes += f.raw_file_bytes;
      report.raw_bytes += f.raw_bytes;
      report.raw_vertices += f.raw_vertices;
      report.raw_faces += f.raw_faces;
      report.remeshed_vertices += f.remeshed_vertices;
      report.remeshed_faces += f.remeshed_faces;
      report.remeshed_bytes += f.remeshed_bytes;
      report.residual_vertices += f.residual_vertices;
      report.residual_faces += f.residual_faces;
      if (f.input_distance.count > 0) {
        distance_frames += 1;
        report.input_distance_mean += f.input_distance.mean_abs;
        squares += f.input_distance.rms * f.input_distance.rms * static_cast<double>(f.input_distance.count);
        vertices += f.input_distance.count;
        if (f.input_distance.max_abs > report.input_distance_max) {
          report.input_distance_max = f.input_distance.max_abs;
          report.input_distance_max_frame = f.frame;
        }
      }
      report.frames.push_back(f);
      if (on_frame) on_frame(report.frames.back());
    }
  };
  std::vector<double> load_seconds(sequence.size());
  // One tracked frame to the stream (the tracker hands them over a group at a time).
  auto write = [&](const TrackedFrame& t) {
    const std::size_t i = t.frame;
    const Mesh& frame = *t.input;
    FrameReport f;
    f.frame = i;
    f.input = sequence.frame_name(i);
    f.key = t.key;
    f.rule = t.rule;
    std::error_code ec;
    const auto file_size = std::filesystem::file_size(sequence.frame_name(i), ec);
    f.raw_file_bytes = ec ? 0 : file_size;
    f.raw_vertices = frame.positions.size();
    f.raw_faces = frame.faces.size();
    f.raw_bytes = uncompressed_bytes(frame);
    f.remeshed_vertices = t.mesh.positions.size();
    f.remeshed_faces = t.mesh.faces.size();
    f.remeshed_bytes = uncompressed_bytes(t.mesh);
    f.track_error = t.error;
    f.seconds = load_seconds.at(i) + t.seconds;
    pending.push_back(f);
    const auto t1 = std::chrono::steady_clock::now();
    Image texture;
    if (report.texture) {
      if (!frame.has_texture())
        throw Error(
            fmt::format("frame {} ({}): no texture for the texture track", i, sequence.frame_name(i)));
      texture = load_texture(frame, sequence.frame_name(i));
    }
    std::vector<WrittenFrame> coded;
    try {
      coded = writer->push(t, t.input, std::make_shared<const Image>(std::move(texture)));
    } catch (const MeshError& e) {
      throw Error(fmt::format("frame {} ({}): {}", i, sequence.frame_name(i), e.what()));
    }
    code_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    emit(coded);
  };
  FrameReader reader(sequence);  // the next frames read while the tracker works
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    double read_seconds = 0.0;
    const std::shared_ptr<const Mesh> frame = reader.next(&read_seconds);
    const auto t0 = std::chrono::steady_clock::now();
    if (!writer) {
      // A chunk of a longer input (frames chosen by --frames/--every) takes its defaults from
      // the input's first frame, as every other chunk of it does, so that chunks encoded
      // apart agree and join (codec/concat.h).
      const Mesh source_first = sequence.selected() ? sequence.load_source(0) : Mesh{};
      const Mesh& reference = sequence.selected() ? source_first : *frame;
      const double diagonal = bounding_box(reference).diagonal();
      StreamWriterOptions w;
      w.chunk = chunk_info(sequence);
      w.tolerance = options.tolerance > 0 ? options.tolerance : kDefaultToleranceShare * diagonal;
      w.uv_bits = options.uv_bits;
      w.fps = options.fps > 0 ? options.fps : sequence.fps() > 0 ? sequence.fps() : 30.0;
      w.units = guess_units(diagonal);
      if (w.units == "unknown") w.units.clear();
      report.tolerance = w.tolerance;
      report.units = w.units;
      report.fps = w.fps;
      std::optional<GroupTextureOptions> texture;
      if (options.texture.enabled) {
        const EncodeTextureOptions& o = options.texture;
        if (!frame->has_texture())
          throw Error(fmt::format(
              "frame 0 ({}): no texture for the texture track (name the textures with --textures)",
              sequence.frame_name(0)));
        const Image first = reference.has_texture() ? load_texture(reference, sequence.source())
                                                    : load_texture(*frame, sequence.frame_name(0));
        const int side =
            o.size > 0 ? o.size : std::min(std::max(first.width, first.height), kDefaultMaxTextureSide);
        const double scale = static_cast<double>(side) / std::max(first.width, first.height);
        GroupTextureOptions g;
        g.video.codec = o.codec;
        g.video.width = std::max(kMinVideoSide, 2 * static_cast<int>(std::lround(first.width * scale / 2)));
        g.video.height = std::max(kMinVideoSide, 2 * static_cast<int>(std::lround(first.height * scale / 2)));
        g.video.fps = w.fps;
        g.video.bitrate_kbps = o.bitrate_kbps;
        g.video.quantizer = o.quantizer;
        g.video.speed = o.speed;
        g.bake = o.bake;
        texture = g;
        report.texture = true;
        report.texture_codec = o.codec;
        report.texture_width = g.video.width;
        report.texture_height = g.video.height;
      }
      writer = std::make_unique<GroupWriter>(output, w, options.smooth_motion, texture);
      report.step = writer->stream().step();
    }
    load_seconds[i] =
        read_seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const TrackedFrame& t : track_frame(tracker, frame, i, sequence.size(), sequence.frame_name(i)))
      write(t);
    if (on_tracked) on_tracked(i + 1);
  }
  const auto t1 = std::chrono::steady_clock::now();
  const std::vector<WrittenFrame> coded = writer->finish();
  code_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  emit(coded);
  report.stream_bytes = writer->stream().bytes_written();
  if (distance_frames > 0) {
    report.input_distance_mean /= static_cast<double>(distance_frames);
    report.input_distance_rms = std::sqrt(squares / static_cast<double>(vertices));
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace tempomesh
