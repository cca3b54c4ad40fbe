// The stages put together: the encoder's pipeline (read -> track -> smooth ->
// code), its report, the smoothing of a group's trajectories, and the
// pipeline's output pinned byte for byte.
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/pipeline/group_writer.h"

#include "codec/test_streams.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/io/io.h"
#include "tempomesh/sample/sample.h"
#include "tempomesh/track/track.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include <unistd.h>

namespace tempomesh {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("tempomesh_pipeline_test_" + std::to_string(::getpid()) + "_" + name);
}

using test::read_bytes;

/// Writes the figure's frames to `dir` (created) as PLY files; returns their paths.
std::vector<std::filesystem::path> write_frames(const SampleFigure& figure,
                                                const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::vector<std::filesystem::path> files;
  for (std::size_t i = 0; i < figure.options().frames; ++i) {
    files.push_back(dir / (std::to_string(i) + ".ply"));
    write_mesh(files.back(), figure.frame(i).mesh);
  }
  return files;
}

std::map<std::size_t, Mesh> decode_all(const StreamReader& r) {
  std::map<std::size_t, Mesh> out;
  r.decode([&](std::size_t f, const Mesh& m) { out[f] = m; });
  return out;
}

TEST(Pipeline, DecoderMatchesTheWriterAndTheTrackedFrames) {
  // The encoder's pipeline by hand: track the built-in sample, write, decode.
  SampleOptions so;
  so.frames = 6;
  so.target_faces = 6000;
  const SampleFigure fig(so);
  Tracker tracker;
  const auto path = temp_path("sample.tmv");
  StreamWriterOptions o;
  o.tolerance = 1e-3 * bounding_box(fig.frame(0).mesh).diagonal();
  std::vector<std::vector<Vec3>> expected;  // the writer's decoded positions, key input order
  std::vector<std::vector<std::uint32_t>> orders;
  {
    StreamWriter w(path, o);
    for (std::size_t i = 0; i < so.frames; ++i) {
      const TrackedFrame t = tracker.push(fig.frame(i).mesh);
      if (t.key)
        w.add_key(t.mesh);
      else
        w.add_frame(t.mesh.positions);
      const std::vector<Vec3> dec = w.decoded_positions();
      ASSERT_EQ(dec.size(), t.mesh.positions.size());
      double worst = 0.0;
      for (std::size_t v = 0; v < dec.size(); ++v)
        worst = std::max(worst, (dec[v] - t.mesh.positions[v]).norm());
      EXPECT_LE(worst, o.tolerance * (1 + 1e-9)) << "frame " << i;
      expected.push_back(dec);
      orders.push_back(w.vertex_order());
    }
    w.finish();
  }
  const auto frames = decode_all(StreamReader::open(path));
  ASSERT_EQ(frames.size(), so.frames);
  for (const auto& [f, m] : frames) {
    ASSERT_EQ(m.positions.size(), orders[f].size());
    for (std::size_t i = 0; i < m.positions.size(); ++i)
      ASSERT_EQ(m.positions[i], expected[f][orders[f][i]]) << "frame " << f << " vertex " << i;
  }
  std::filesystem::remove(path);
}

TEST(Pipeline, EncodeSequenceReportsTable2) {
  SampleOptions so;
  so.frames = 4;
  so.target_faces = 5000;
  const SampleFigure fig(so);
  const auto dir = temp_path("frames");
  const std::vector<std::filesystem::path> files = write_frames(fig, dir);
  const auto out = dir / "seq.tmv";
  const EncodeReport r = encode_sequence(Sequence::from_files(files), out);
  ASSERT_EQ(r.frames.size(), so.frames);
  EXPECT_EQ(r.stream_bytes, std::filesystem::file_size(out));
  EXPECT_GE(r.key_frames, 1u);
  std::uint64_t sum = 0;
  std::size_t faces = 0;
  for (const FrameReport& f : r.frames) {
    sum += f.bytes;
    faces += f.raw_faces;
    EXPECT_EQ(f.raw_file_bytes, std::filesystem::file_size(files[f.frame]));
    EXPECT_GT(f.remeshed_vertices, 0u);
    EXPECT_LE(f.residual_vertices, f.remeshed_vertices);
    if (f.key) {
      EXPECT_EQ(f.residual_vertices, f.remeshed_vertices);
    }
  }
  EXPECT_EQ(faces, r.raw_faces);
  EXPECT_LT(sum, r.stream_bytes);  // plus headers and the index
  EXPECT_GT(r.tolerance, 0.0);
  EXPECT_EQ(StreamReader::open(out).info().frames, so.frames);
  std::filesystem::remove_all(dir);
}

TEST(Pipeline, EncodeSequenceOutputIsPinned) {
  // The whole encoder (read -> remesh -> track -> smooth -> code) on eight
  // frames of the sample: the stream's bytes are pinned, so that a change
  // meant to keep the output (a refactoring) proves it does. A change meant
  // to improve tracking or coding updates this hash in the same commit.
  SampleOptions so;
  so.frames = 8;
  so.target_faces = 4000;
  const SampleFigure fig(so);
  const auto dir = temp_path("pinned");
  const std::vector<std::filesystem::path> files = write_frames(fig, dir);
  EncodeOptions eo;
  eo.track.key_interval = 5;
  eo.track.max_error_share = 1.0;  // only the mean error counts: most frames are tracked
  const EncodeReport r = encode_sequence(Sequence::from_files(files), dir / "seq.tmv", eo);
  EXPECT_EQ(r.key_frames, 3u);
  test::Fnv1a h;
  h.add_bytes(read_bytes(dir / "seq.tmv"));
  EXPECT_EQ(h.hex(), "21a9c8d19ddaabd0") << r.stream_bytes << " bytes";
  std::filesystem::remove_all(dir);
}

TEST(Pipeline, SmoothingMovesAlongTheSurfaceAndAtMostTheLimitAcrossIt) {
  // One vertex, normal +z; six frames after the key. Along x it moves at a
  // constant speed with a jitter of +-0.3; along z (across the surface) it
  // jitters by +-1.
  const std::vector<Vec3> key = {Vec3::Zero()};
  std::vector<std::vector<Vec3>> frames, normals;
  for (int t = 1; t <= 6; ++t) {
    const double jitter = t % 2 == 0 ? 1.0 : -1.0;
    frames.push_back({Vec3(0.5 * t + 0.3 * jitter, 0.0, jitter)});
    normals.push_back({Vec3::UnitZ()});
  }
  const std::vector<std::vector<Vec3>> input = frames;
  constexpr double kLimit = 0.25;
  smooth_along_surface(key, frames, normals, kLimit);
  ASSERT_EQ(frames.size(), input.size());
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const Vec3 d = frames[t][0] - input[t][0];
    EXPECT_LE(std::abs(d.z()), kLimit + 1e-12) << "frame " << t + 1;
    EXPECT_GT(std::abs(d.z()), 0.0) << "frame " << t + 1;  // the jitter is pulled in, up to the limit
    EXPECT_EQ(d.y(), 0.0);
  }
  // Where the five-frame window lies inside the group (frames 3 and 4) the
  // binomial filter keeps the constant speed and removes the alternating
  // jitter (1 - 4 + 6 - 4 + 1 = 0), along the surface entirely, across it up
  // to the limit.
  for (std::size_t t = 2; t + 2 < frames.size(); ++t) {
    EXPECT_NEAR(frames[t][0].x(), 0.5 * static_cast<double>(t + 1), 1e-12) << "frame " << t + 1;
    EXPECT_NEAR(std::abs(frames[t][0].z() - input[t][0].z()), kLimit, 1e-12) << "frame " << t + 1;
  }
  // The key is a sample of the window but never moves; a group of one frame is left alone.
  std::vector<std::vector<Vec3>> one = {input[0]};
  smooth_along_surface(key, one, {normals[0]}, kLimit);
  EXPECT_EQ(one[0][0], input[0][0]);
}

}  // namespace
}  // namespace tempomesh
