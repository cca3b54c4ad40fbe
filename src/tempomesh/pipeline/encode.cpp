#include "tempomesh/pipeline/encode.h"

#include "tempomesh/audio/opus.h"
#include "tempomesh/core/error.h"
#include "tempomesh/pipeline/group_writer.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <system_error>

namespace tempomesh {

std::uint64_t uncompressed_bytes(const Mesh& mesh) {
  std::uint64_t b = 12ull * mesh.positions.size() + 12ull * mesh.faces.size();
  if (mesh.has_uvs()) b += 8ull * mesh.uvs.size() + 12ull * mesh.uv_faces.size();
  return b;
}

StreamSink::StreamSink(std::filesystem::path output, const PipelineOptions& options,
                       std::function<void(const FrameReport&)> on_frame)
    : output_(std::move(output)), options_(options), on_frame_(std::move(on_frame)) {}

StreamSink::~StreamSink() = default;

void StreamSink::begin(const RunSetup& setup) {
  writer_ = std::make_unique<GroupWriter>(output_, options_, setup);
  const StreamWriterOptions w = stream_options(options_, setup);
  report_.tolerance = w.tolerance;
  report_.units = w.units;
  report_.fps = w.fps;
  report_.step = writer_->stream().step();
  report_.texture = options_.texture.enabled;
  report_.texture_codec = options_.texture.codec;
  report_.texture_width = w.texture_width;
  report_.texture_height = w.texture_height;
  report_.texture_target_kbps = options_.texture.quantizer >= 0 ? 0 : options_.texture.bitrate_kbps;
  if (setup.sound) {
    report_.sound_channels = setup.sound->channels;
    report_.sound_kbps = options_.sound.bitrate_kbps > 0 ? options_.sound.bitrate_kbps
                                                         : default_sound_kbps(setup.sound->channels);
  }
}

namespace {

/// A frame's raw and remeshed figures (the paper's Table 2), before it is coded.
FrameReport describe(const TrackedFrame& t, const GroupInput& in) {
  FrameReport f;
  f.frame = t.frame;
  f.input = in.name;
  f.input_frame = in.input_frame;
  f.key = t.key;
  f.rule = t.rule;
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(in.name, ec);
  f.raw_file_bytes = ec ? 0 : file_size;  // 0 for a baked glTF clip
  f.raw_vertices = t.input->positions.size();
  f.raw_faces = t.input->faces.size();
  f.raw_bytes = uncompressed_bytes(*t.input);
  f.remeshed_vertices = t.mesh.positions.size();
  f.remeshed_faces = t.mesh.faces.size();
  f.remeshed_bytes = uncompressed_bytes(t.mesh);
  f.track_error = t.error;
  f.seconds = in.read_seconds + t.seconds;
  return f;
}

}  // namespace

void StreamSink::write(const TrackedGroup& group) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<WrittenFrame> coded = writer_->write(group);
  const double code_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EncodeReport& r = report_;
  if (group.sound) {
    r.sound_bytes += sound_block_bytes(*group.sound, 0, 0, 0).size();
    r.sound_samples += group.sound->samples;
  }
  for (std::size_t k = 0; k < coded.size(); ++k) {
    const WrittenFrame& c = coded[k];
    FrameReport f = describe(group.frames[k], group.inputs[k]);
    f.residual_vertices = c.residual_vertices;
    f.residual_faces = c.residual_faces;
    f.bytes = c.bytes;
    f.predictor = c.predictor;
    f.input_distance = writer_->input_distances().at(c.frame);
    f.lagging = writer_->lagging().at(c.frame);
    f.seconds += code_seconds / static_cast<double>(coded.size());
    if (r.texture) {
      const WrittenTexture& w = writer_->textures().at(c.frame);
      f.texture_bytes = w.bytes;
      f.texture_quantizer = w.quantizer;
      f.bake_seconds = w.bake_seconds;
      f.video_seconds = w.video_seconds;
      f.texels_kept = w.bake.kept;
      r.texture_bytes += w.bytes;
    }
    r.key_frames += f.key;
    r.raw_file_bytes += f.raw_file_bytes;
    r.raw_bytes += f.raw_bytes;
    r.raw_vertices += f.raw_vertices;
    r.raw_faces += f.raw_faces;
    r.remeshed_vertices += f.remeshed_vertices;
    r.remeshed_faces += f.remeshed_faces;
    r.remeshed_bytes += f.remeshed_bytes;
    r.residual_vertices += f.residual_vertices;
    r.residual_faces += f.residual_faces;
    if (f.input_distance.count > 0) {
      distance_frames_ += 1;
      r.input_distance_mean += f.input_distance.mean_abs;
      squares_ += f.input_distance.rms * f.input_distance.rms * static_cast<double>(f.input_distance.count);
      vertices_ += f.input_distance.count;
      if (f.input_distance.max_abs > r.input_distance_max) {
        r.input_distance_max = f.input_distance.max_abs;
        r.input_distance_max_frame = f.frame;
      }
      r.lagging_frames += f.lagging > kLaggingShare;
      if (f.lagging > r.lagging_max) {
        r.lagging_max = f.lagging;
        r.lagging_max_frame = f.frame;
      }
      if (f.input_distance.p999_abs > r.input_distance_p999_max) {
        r.input_distance_p999_max = f.input_distance.p999_abs;
        r.input_distance_p999_max_frame = f.frame;
      }
    }
    r.frames.push_back(f);
    if (on_frame_) on_frame_(r.frames.back());
  }
}

void StreamSink::finish() {
  writer_->finish();
  report_.stream_bytes = writer_->stream().bytes_written();
  report_.lag_bound = writer_->lag_bound();
  if (distance_frames_ > 0) {
    report_.input_distance_mean /= static_cast<double>(distance_frames_);
    report_.input_distance_rms = std::sqrt(squares_ / static_cast<double>(vertices_));
  }
}

EncodeReport encode_sequence(const Sequence& sequence, const std::filesystem::path& output,
                             const EncodeOptions& options,
                             const std::function<void(const FrameReport&)>& on_frame,
                             const std::function<void(std::size_t)>& on_tracked) {
  StreamSink sink(output, options, on_frame);
  const RunReport run = run_pipeline(sequence, options, {&sink}, {on_tracked});
  EncodeReport report = sink.report();
  report.seconds = run.seconds;
  return report;
}

}  // namespace tempomesh
