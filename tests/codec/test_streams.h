// The synthetic sequence behind the golden streams in tests/codec/streams/
// (written by tests/codec/make_test_streams.cpp, read by codec_test).
#pragma once

#include "tempomesh/codec/stream.h"

#include "support/shapes.h"

#include <cmath>
#include <filesystem>
#include <vector>

namespace tempomesh::test {

/// A sphere (642 vertices) with UVs from its longitude and latitude (one per vertex).
inline Mesh stream_sphere() {
  Mesh m = icosphere(3);
  for (const Vec3& p : m.positions) m.uvs.emplace_back(0.5 + std::atan2(p.y(), p.x()) / (2 * M_PI), 0.5 + 0.5 * p.z());
  m.uv_faces = m.faces;
  m.texture_path = "sphere.png";
  return m;
}

/// Frame t of the sequence: the sphere twisted about z (0.25 t rad per unit
/// of height), stretched and moved along x.
inline Mesh stream_frame(int t) {
  Mesh m = stream_sphere();
  for (Vec3& p : m.positions) {
    const double a = 0.25 * t * p.z();
    p = Vec3(std::cos(a) * p.x() - std::sin(a) * p.y(), std::sin(a) * p.x() + std::cos(a) * p.y(),
             p.z() * (1.0 + 0.05 * t)) +
        Vec3(0.02 * t, 0.0, 0.0);
  }
  return m;
}

inline constexpr int kStreamFrames = 8;
inline constexpr int kStreamKeyEvery = 5;       // keys at frames 0 and 5: two segments
inline constexpr double kStreamTolerance = 2e-3;

/// Writes the sequence to `path`; returns what the writer reported per frame.
inline std::vector<CodedFrame> write_stream(const std::filesystem::path& path, double tolerance = kStreamTolerance) {
  StreamWriterOptions o;
  o.tolerance = tolerance;
  o.units = "m";
  StreamWriter w(path, o);
  std::vector<CodedFrame> out;
  for (int t = 0; t < kStreamFrames; ++t) {
    const Mesh f = stream_frame(t);
    out.push_back(t % kStreamKeyEvery == 0 ? w.add_key(f) : w.add_frame(f.positions));
  }
  w.finish();
  return out;
}

}  // namespace tempomesh::test
