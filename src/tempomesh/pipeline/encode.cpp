#include "tempomesh/pipeline/encode.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <system_error>

namespace tempomesh {

std::uint64_t uncompressed_bytes(const Mesh& mesh) {
  std::uint64_t b = 12ull * mesh.positions.size() + 12ull * mesh.faces.size();
  if (mesh.has_uvs()) b += 8ull * mesh.uvs.size() + 12ull * mesh.uv_faces.size();
  return b;
}

EncodeReport encode_sequence(const Sequence& sequence, const std::filesystem::path& output,
                             const EncodeOptions& options,
                             const std::function<void(const FrameReport&)>& on_frame) {
  if (sequence.size() == 0) throw Error("encode: the sequence has no frames");
  const auto start = std::chrono::steady_clock::now();
  EncodeReport report;
  Tracker tracker(options.track);
  std::unique_ptr<GroupWriter> writer;
  std::vector<FrameReport> pending;  // reported once their group is written
  double code_seconds = 0.0;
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
      f.seconds += code_seconds / static_cast<double>(coded.size());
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
      report.frames.push_back(f);
      if (on_frame) on_frame(report.frames.back());
    }
  };
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const Mesh frame = sequence.load(i);
    if (!writer) {
      const double diagonal = bounding_box(frame).diagonal();
      StreamWriterOptions w;
      w.tolerance = options.tolerance > 0 ? options.tolerance : kDefaultToleranceShare * diagonal;
      w.uv_bits = options.uv_bits;
      w.fps = options.fps > 0 ? options.fps : sequence.fps() > 0 ? sequence.fps() : 30.0;
      w.units = guess_units(diagonal);
      if (w.units == "unknown") w.units.clear();
      report.tolerance = w.tolerance;
      report.units = w.units;
      writer = std::make_unique<GroupWriter>(output, w, options.smooth_motion);
      report.step = writer->stream().step();
    }
    TrackedFrame t;
    try {
      t = tracker.push(frame);
    } catch (const MeshError& e) {
      throw Error(fmt::format("frame {} ({}): {}", i, sequence.frame_name(i), e.what()));
    }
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
    f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    pending.push_back(f);
    const auto t1 = std::chrono::steady_clock::now();
    const std::vector<WrittenFrame> coded = writer->push(t);
    code_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    emit(coded);
  }
  const auto t1 = std::chrono::steady_clock::now();
  const std::vector<WrittenFrame> coded = writer->finish();
  code_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  emit(coded);
  report.stream_bytes = writer->stream().bytes_written();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace tempomesh
