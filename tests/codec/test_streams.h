// The synthetic sequences behind the golden streams in tests/codec/streams/
// (written once per format version by tests/codec/make_test_streams.cpp, read
// by codec_test and codec_bitstream_test), and the hashes that pin what a
// decoder makes of them.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/sample/sample.h"

#include "support/shapes.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace tempomesh::test {

/// The folder of the golden geometry streams (`tests/codec/streams/v1.0`): a
/// stream without a texture track is still written as 1.0, byte for byte
/// (version 1.1 only adds the texture track).
inline std::filesystem::path golden_dir() {
  std::string version = "v";
  version += std::to_string(kTmvVersionMajor);
  version += ".0";
  return std::filesystem::path(TEMPOMESH_TEST_STREAMS) / version;
}

/// A sphere (642 vertices) with UVs from its longitude and latitude (one per vertex).
inline Mesh stream_sphere() {
  Mesh m = icosphere(3);
  for (const Vec3& p : m.positions)
    m.uvs.emplace_back(0.5 + std::atan2(p.y(), p.x()) / (2 * M_PI), 0.5 + 0.5 * p.z());
  m.uv_faces = m.faces;
  m.texture_path = "sphere.png";
  return m;
}

/// `mesh` with its texture file (a bare name) beside the stream `stream`, so that the stream
/// names it by that name wherever the test's folder lies (a relative name would be taken
/// from the working directory: the build tree's).
inline Mesh beside(Mesh mesh, const std::filesystem::path& stream) {
  mesh.texture_path = (stream.parent_path() / mesh.texture_path).string();
  return mesh;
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
inline constexpr int kStreamKeyEvery = 5;  // keys at frames 0 and 5: two segments
inline constexpr double kStreamTolerance = 2e-3;

/// Writes the sphere sequence to `path`; returns what the writer reported per frame.
inline std::vector<WrittenFrame> write_stream(const std::filesystem::path& path,
                                              double tolerance = kStreamTolerance) {
  StreamWriterOptions o;
  o.tolerance = tolerance;
  o.units = "m";
  StreamWriter w(path, o);
  std::vector<WrittenFrame> out;
  for (int t = 0; t < kStreamFrames; ++t) {
    const Mesh f = beside(stream_frame(t), path);
    out.push_back(t % kStreamKeyEvery == 0 ? w.add_key(f) : w.add_frame(f.positions));
  }
  w.finish();
  return out;
}

/// The second golden sequence: the built-in sample figure (a capture-like
/// triangulation with UV charts and seams, about 3000 faces). Frames 0 and 4
/// are keys (each its own triangulation); the others are the last key's
/// vertices moved to where the figure's ground truth puts them.
inline constexpr std::size_t kSampleStreamFrames = 6;
inline constexpr std::size_t kSampleStreamSecondKey = 4;
inline constexpr double kSampleStreamTolerance = 1.5;  // mm

inline std::vector<WrittenFrame> write_sample_stream(const std::filesystem::path& path) {
  SampleOptions so;
  so.frames = kSampleStreamFrames;
  so.target_faces = 3000;
  const SampleFigure figure(so);
  StreamWriterOptions o;
  o.tolerance = kSampleStreamTolerance;
  o.units = "mm";
  StreamWriter w(path, o);
  std::vector<WrittenFrame> out;
  SampleFrame key;
  for (std::size_t i = 0; i < kSampleStreamFrames; ++i) {
    if (i == 0 || i == kSampleStreamSecondKey) {
      key = figure.frame(i);
      out.push_back(w.add_key(key.mesh));
      continue;
    }
    std::vector<Vec3> positions(key.rest.size());
    for (std::size_t v = 0; v < positions.size(); ++v) positions[v] = figure.pose(key.rest[v], i);
    out.push_back(w.add_frame(positions));
  }
  w.finish();
  return out;
}

/// The golden streams of this version and how each is made.
/// `input_since` is not empty when the input this version's golden was written from is gone:
/// the encoder can no longer be held to its bytes (the decoder still is, to its records), and a
/// new version's folder is written from today's input.
struct GoldenStream {
  const char* name;
  void (*write)(const std::filesystem::path&);
  const char* input_since = "";
};
inline const std::vector<GoldenStream>& golden_streams() {
  static const std::vector<GoldenStream> streams = {
      {"golden_sphere.tmv", [](const std::filesystem::path& p) { write_stream(p); }},
      {"golden_sample.tmv", [](const std::filesystem::path& p) { write_sample_stream(p); },
       "issue 40 (the sample's arms turned out from its body, its stretched edges split, its coarse "
       "frames remeshed from fine ones)"},
  };
  return streams;
}

/// 64-bit FNV-1a, over little-endian 32-bit words.
class Fnv1a {
 public:
  void add(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) {
      hash_ ^= (v >> (8 * i)) & 0xFFu;
      hash_ *= 0x100000001B3ull;
    }
  }
  void add(std::int32_t v) { add(static_cast<std::uint32_t>(v)); }
  void add_bytes(const std::vector<std::uint8_t>& bytes) {
    for (std::uint8_t b : bytes) {
      hash_ ^= b;
      hash_ *= 0x100000001B3ull;
    }
  }
  [[nodiscard]] std::string hex() const {
    static const char* digits = "0123456789abcdef";
    std::string s(16, '0');
    std::uint64_t h = hash_;
    for (int i = 15; i >= 0; --i, h >>= 4) s[static_cast<std::size_t>(i)] = digits[h & 15u];
    return s;
  }

 private:
  std::uint64_t hash_ = 0xCBF29CE484222325ull;
};

/// One line per decoded frame of `stream`: "NAME FRAME positions=H faces=H
/// uvs=H" with the hashes of the integer grid positions (coded order), the
/// faces and the UV grid coordinates and UV faces: what every decoder of the
/// format must reproduce exactly.
inline std::vector<std::string> decoded_hashes(const std::filesystem::path& stream) {
  const StreamReader reader = StreamReader::open(stream);
  std::vector<std::string> lines;
  const std::string name = stream.filename().string();
  for (std::size_t s = 0; s < reader.segments().size(); ++s)
    reader.decode_segment_grid(s, [&](std::size_t frame, const codec::QuantizedKey& key,
                                      const std::vector<codec::IVec3>& positions) {
      Fnv1a p, f, t;
      for (const codec::IVec3& q : positions)
        for (std::int32_t x : q) p.add(x);
      for (const Tri& tri : key.faces)
        for (std::uint32_t v : tri) f.add(v);
      for (const codec::IVec2& uv : key.uvs)
        for (std::int32_t x : uv) t.add(x);
      for (const Tri& tri : key.uv_faces)
        for (std::uint32_t v : tri) t.add(v);
      lines.push_back(name + " " + std::to_string(frame) + " positions=" + p.hex() + " faces=" + f.hex() +
                      " uvs=" + t.hex());
    });
  return lines;
}

/// What a decoder makes of a must-fail or damaged stream, in one line:
/// "NAME<TAB>refused<TAB>MESSAGE" when opening it throws, else
/// "NAME<TAB>frames F,F,...<TAB>MESSAGE | MESSAGE" with the frames decoded and
/// the damage reported when damaged segments are skipped. Messages name the
/// file without its folder.
inline std::string failure_record(const std::filesystem::path& stream) {
  const std::string name = stream.filename().string();
  auto strip = [&](std::string message) {
    const std::string folder = stream.parent_path().string() + "/";
    for (std::size_t at; (at = message.find(folder)) != std::string::npos;) message.erase(at, folder.size());
    return message;
  };
  try {
    const StreamReader reader = StreamReader::open(stream);
    std::string frames, damage;
    DecodeOptions options;
    options.skip_damaged = true;
    reader.decode(
        [&](std::size_t frame, const Mesh&) {
          if (!frames.empty()) frames += ',';
          frames += std::to_string(frame);
        },
        options,
        [&](const SegmentInfo&, const DecodeError& e) {
          if (!damage.empty()) damage += " | ";
          damage += strip(e.what());
        });
    return name + "\tframes " + frames + "\t" + damage;
  } catch (const DecodeError& e) {
    return name + "\trefused\t" + strip(e.what());
  }
}

}  // namespace tempomesh::test
