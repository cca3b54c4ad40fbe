#include "tempomesh/codec/encode.h"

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

void smooth_along_surface(const std::vector<Vec3>& key, std::vector<std::vector<Vec3>>& frames,
                          const std::vector<std::vector<Vec3>>& normals, double normal_limit) {
  // Binomial weights over t-2..t+2, truncated at the group's ends; the key
  // (t = 0) is a sample but is not moved.
  static constexpr double kWeight[5] = {1, 4, 6, 4, 1};
  const std::size_t n = frames.size();
  if (n < 2) return;
  auto at = [&](std::size_t t) -> const std::vector<Vec3>& { return t == 0 ? key : frames[t - 1]; };
  std::vector<std::vector<Vec3>> out(n);
  for (std::size_t t = 1; t <= n; ++t) {
    const std::vector<Vec3>& self = at(t);
    std::vector<Vec3>& o = out[t - 1];
    o.resize(self.size());
    for (std::size_t v = 0; v < self.size(); ++v) {
      Vec3 sum = Vec3::Zero();
      double wsum = 0.0;
      for (int k = -2; k <= 2; ++k) {
        const long s = static_cast<long>(t) + k;
        if (s < 0 || s > static_cast<long>(n)) continue;
        const double w = kWeight[k + 2];
        sum += w * at(static_cast<std::size_t>(s))[v];
        wsum += w;
      }
      const Vec3 offset = sum / wsum - self[v];
      const Vec3& nv = normals[t - 1][v];
      const double across = offset.dot(nv);
      o[v] = self[v] + offset - (across - std::clamp(across, -normal_limit, normal_limit)) * nv;
    }
  }
  frames.swap(out);
}

GroupWriter::GroupWriter(const std::filesystem::path& path, const StreamWriterOptions& options, bool smooth)
    : writer_(path, options), smooth_(smooth), normal_limit_(kSmoothNormalShare * options.tolerance) {}

std::vector<CodedFrame> GroupWriter::push(const TrackedFrame& t) {
  std::vector<CodedFrame> out;
  if (t.key) {
    out = flush();
    out.push_back(writer_.add_key(t.mesh));
    key_ = t.mesh.positions;
  } else {
    if (key_.empty()) throw Error("group writer: a frame before the first key frame");
    normals_.push_back(vertex_normals(t.mesh));
    positions_.push_back(t.mesh.positions);
  }
  return out;
}

std::vector<CodedFrame> GroupWriter::flush() {
  std::vector<CodedFrame> out;
  if (positions_.empty()) return out;
  if (smooth_) smooth_along_surface(key_, positions_, normals_, normal_limit_);
  for (const auto& p : positions_) out.push_back(writer_.add_frame(p));
  positions_.clear();
  normals_.clear();
  return out;
}

std::vector<CodedFrame> GroupWriter::finish() {
  std::vector<CodedFrame> out = flush();
  writer_.finish();
  return out;
}

EncodeReport encode_sequence(const Sequence& sequence, const std::filesystem::path& output,
                             const EncodeOptions& options,
                             const std::function<void(const EncodedFrame&)>& on_frame) {
  if (sequence.size() == 0) throw Error("encode: the sequence has no frames");
  const auto start = std::chrono::steady_clock::now();
  EncodeReport report;
  Tracker tracker(options.track);
  std::unique_ptr<GroupWriter> writer;
  std::vector<EncodedFrame> pending;  // reported once their group is written
  double code_seconds = 0.0;
  auto emit = [&](const std::vector<CodedFrame>& coded) {
    for (const CodedFrame& c : coded) {
      auto it = std::find_if(pending.begin(), pending.end(),
                             [&](const EncodedFrame& e) { return e.frame == c.frame; });
      if (it == pending.end()) throw Error("encode: a frame was coded twice");
      EncodedFrame f = *it;
      pending.erase(it);
      f.residual_vertices = c.residual_vertices;
      f.residual_faces = c.residual_faces;
      f.bytes = c.bytes;
      f.predictor = c.mode;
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
    EncodedFrame f;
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
    const std::vector<CodedFrame> coded = writer->push(t);
    code_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    emit(coded);
  }
  const auto t1 = std::chrono::steady_clock::now();
  const std::vector<CodedFrame> coded = writer->finish();
  code_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  emit(coded);
  report.stream_bytes = writer->stream().bytes_written();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace tempomesh
