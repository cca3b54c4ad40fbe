// The stages put together: the encoder's pipeline (read -> track -> smooth ->
// code), its report, the smoothing of a group's trajectories, and the
// pipeline's output pinned byte for byte.
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/pipeline/group_writer.h"
#include "tempomesh/pipeline/package.h"
#include "tempomesh/pipeline/rendition.h"

#include "codec/test_streams.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/core/sha256.h"
#include "tempomesh/io/io.h"
#include "tempomesh/package/manifest.h"
#include "tempomesh/pipeline/source.h"
#include "tempomesh/sample/sample.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/spatial/sampling.h"
#include "tempomesh/texture/bake.h"
#include "tempomesh/track/track.h"
#include "tempomesh/video/video.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>

namespace tempomesh {
namespace {

using test::test_path;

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
  const auto path = test_path("sample.tmv");
  StreamWriterOptions o;
  o.tolerance = 1e-3 * bounding_box(fig.frame(0).mesh).diagonal();
  std::vector<std::vector<Vec3>> expected;  // the writer's decoded positions, key input order
  std::vector<std::vector<std::uint32_t>> orders;
  {
    StreamWriter w(path, o);
    std::vector<TrackedFrame> tracked;  // the default placement: a group at a time
    for (std::size_t i = 0; i < so.frames; ++i)
      for (TrackedFrame& t : tracker.push(fig.frame(i).mesh)) tracked.push_back(std::move(t));
    for (TrackedFrame& t : tracker.finish()) tracked.push_back(std::move(t));
    ASSERT_EQ(tracked.size(), so.frames);
    for (std::size_t i = 0; i < so.frames; ++i) {
      const TrackedFrame& t = tracked[i];
      ASSERT_EQ(t.frame, i);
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

/// What `exact_colour_error` measured.
struct ExactColour {
  double y_psnr = 0.0;         ///< Over the samples the frame shows.
  double median = 0.0;         ///< |Y error|, 8-bit levels.
  double share_over_10 = 0.0;  ///< Of the samples, those more than 10 levels off.
  double not_shown = 0.0;      ///< Share of samples whose nearest frame point fails the bake's checks.
};

/// Y error over surface samples of `shown` (a tracked frame: key UVs into
/// `texture`) against the exact colour: each sample's nearest point on the
/// captured `frame`, its rest point (`rest`, per vertex of `frame`), the
/// colour field there times `brightness`. Samples whose nearest point fails
/// the bake's checks (farther than 1 % of the diagonal, normals 60 degrees
/// apart: what the frame does not show, where the previous colour is kept) are left out.
ExactColour exact_colour_error(const Mesh& shown, const Image& texture, const Mesh& frame,
                               const std::vector<Vec3>& rest, double brightness) {
  SamplingOptions so;
  so.count = 20000;
  const SurfaceSamples samples = sample_surface(shown, so);
  const TriangleBvh bvh(frame, false);
  const std::vector<Vec3> frame_normals = face_normals(frame);
  const double max_distance = 0.01 * bounding_box(shown).diagonal();
  std::vector<double> errors;
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < samples.points.size(); ++i) {
    const Vec3& p = samples.points[i];
    const ClosestPoint q = bvh.closest(p);
    if ((q.point - p).norm() > max_distance ||
        frame_normals[q.face].dot(samples.normals[i]) < std::cos(60.0 * M_PI / 180.0)) {
      ++skipped;
      continue;
    }
    // Barycentric of p in its face (least squares in the triangle's plane).
    const Tri& f = shown.faces[samples.faces[i]];
    const Vec3 a = shown.positions[f[0]], e0 = shown.positions[f[1]] - a, e1 = shown.positions[f[2]] - a;
    Eigen::Matrix<double, 3, 2> m;
    m << e0, e1;
    const Vec2 vw = m.colPivHouseholderQr().solve(p - a);
    const Tri& t = shown.uv_faces[samples.faces[i]];
    const Vec2 uv = (1 - vw[0] - vw[1]) * shown.uvs[t[0]] + vw[0] * shown.uvs[t[1]] + vw[1] * shown.uvs[t[2]];
    const Tri& g = frame.faces[q.face];
    const Vec3 r =
        q.barycentric[0] * rest[g[0]] + q.barycentric[1] * rest[g[1]] + q.barycentric[2] * rest[g[2]];
    errors.push_back(std::abs(bt709_ycbcr(sample_bilinear(texture, uv))[0] -
                              bt709_ycbcr(brightness * sample_colour(r))[0]));
  }
  ExactColour out;
  out.not_shown = static_cast<double>(skipped) / static_cast<double>(samples.points.size());
  if (errors.empty()) return out;
  double se = 0.0;
  std::size_t over = 0;
  for (const double e : errors) {
    se += e * e;
    over += e > 10.0;
  }
  out.y_psnr = 10.0 * std::log10(255.0 * 255.0 * static_cast<double>(errors.size()) / se);
  out.share_over_10 = static_cast<double>(over) / static_cast<double>(errors.size());
  std::nth_element(errors.begin(), errors.begin() + static_cast<long>(errors.size() / 2), errors.end());
  out.median = errors[errors.size() / 2];
  return out;
}

TEST(Pipeline, RebakedTexturesAgainstTheExactColourField) {
  // Every frame its own UV layout and texture (painted from the colour field,
  // brightness varying): each tracked frame's texture re-baked onto its key's
  // atlas, shown on the tracked frame, against the field where the captured
  // frame's surface is. The target is Y PSNR >= 40 dB before video
  // coding; measured (docs/BENCHMARKS.md): the frames' own textures 51-56 dB,
  // the re-baked key frames 50-53 dB, the tracked ones 49-51 dB (the issue's
  // target: 40), a median error of 0.2 levels, under 0.1 % of the surface
  // more than 10 levels off. (With the sample's earlier cylindrical charts,
  // which fold at the capsules' ends and blends, the tracked frames were at
  // 38.3-39.3 dB: 2.6 % of the remeshed key's texels lay in two triangles.)
  SampleOptions so;
  so.frames = 8;
  so.target_faces = 10000;
  so.texture_size = 1024;  // the frame size (the sample's planar charts use 12 % of it)
  so.frame_textures = true;
  const SampleFigure fig(so);
  // Only the mean error starts a key (a few lagging hand vertices would make
  // every frame a key here: issue 17).
  TrackOptions to;
  to.max_error_share = 1.0;
  to.key_placement = KeyPlacement::first;  // frame by frame (the group writer bakes a centred group)
  Tracker tracker(to);
  GroupBaker baker;
  double worst = 1e9, worst_own = 1e9;
  std::size_t keys = 0;
  for (std::size_t i = 0; i < so.frames; ++i) {
    const SampleFrame frame = fig.frame(i);
    const TrackedFrame t = tracker.push(frame.mesh).at(0);
    const double brightness = sample_brightness(i, so.fps);
    const Image texture = paint_frame_texture(frame, so.texture_size, brightness);
    const Image& baked =
        t.key ? baker.key(t.mesh, texture) : baker.frame(t.mesh.positions, frame.mesh, texture);
    keys += t.key;
    // The frame's own mesh and texture: what painting and sampling alone lose.
    const ExactColour own = exact_colour_error(frame.mesh, texture, frame.mesh, frame.rest, brightness);
    const ExactColour rebaked = exact_colour_error(t.mesh, baked, frame.mesh, frame.rest, brightness);
    EXPECT_GT(own.y_psnr, 48.0) << "frame " << i;
    EXPECT_GT(rebaked.y_psnr, t.key ? 47.0 : 45.0) << "frame " << i;
    EXPECT_LT(rebaked.median, 0.5) << "frame " << i;
    EXPECT_LT(rebaked.share_over_10, 0.005) << "frame " << i;
    EXPECT_LT(rebaked.not_shown, 0.02) << "frame " << i;
    worst = std::min(worst, rebaked.y_psnr);
    worst_own = std::min(worst_own, own.y_psnr);
    std::printf(
        "frame %zu%s: re-baked Y %.2f dB (median %.2f levels, %.2f %% over 10; %.2f %% not shown); own %.2f "
        "dB\n",
        i, t.key ? " (key)" : "", rebaked.y_psnr, rebaked.median, 100 * rebaked.share_over_10,
        100 * rebaked.not_shown, own.y_psnr);
    // Each frame's layout is its own: the key's atlas is not the frame's.
    if (!t.key) {
      EXPECT_NE(texture.rgb, baked.rgb);
    }
  }
  EXPECT_LT(keys, so.frames / 2);
  std::printf("lowest Y PSNR: re-baked %.2f dB, the frames' own textures %.2f dB\n", worst, worst_own);
}

TEST(Pipeline, ACoarserRenditionFollowsTheTrackedKeyWithoutTrackingAgain) {
  // The sample tracked once; a rendition of half the key's vertices bound to the
  // tracked key: at every tracked frame it lies on the tracked surface, and as
  // close to the captured frame as the tracked key is, plus its own coarseness.
  SampleOptions so;
  so.frames = 4;
  so.target_faces = 10000;
  const SampleFigure fig(so);
  TrackOptions to;
  to.key_interval = 100;
  to.max_error_share = 1.0;
  to.key_placement = KeyPlacement::first;  // frame by frame
  Tracker tracker(to);
  std::unique_ptr<RenditionMap> coarse;
  double own = 0.0;  // the rendition's distance to the key's own frame: its sampling
  for (std::size_t i = 0; i < so.frames; ++i) {
    const SampleFrame frame = fig.frame(i);
    const TrackedFrame t = tracker.push(frame.mesh).at(0);
    const TriangleBvh captured(frame.mesh, /*signs=*/false);
    if (t.key) {
      ASSERT_EQ(i, 0u);
      RemeshOptions ro;
      ro.target_ratio = 0.5;
      coarse = std::make_unique<RenditionMap>(t.mesh, ro);
      EXPECT_NEAR(static_cast<double>(coarse->key().positions.size()),
                  0.5 * static_cast<double>(t.mesh.positions.size()),
                  0.1 * static_cast<double>(t.mesh.positions.size()));
      EXPECT_EQ(coarse->key().uv_faces.size(), coarse->key().faces.size());  // the same atlas's UVs
      EXPECT_LT(coarse->max_binding_distance(), 1e-3);                       // mm: on the fine key's surface
      const std::vector<Vec3> at_key = coarse->positions(t.mesh.positions);
      for (std::size_t v = 0; v < at_key.size(); ++v)
        ASSERT_LT((at_key[v] - coarse->key().positions[v]).norm(), 1e-3) << v;
      own = cloud_to_mesh(coarse->key().positions, captured).stats.mean_abs;
      continue;
    }
    ASSERT_TRUE(coarse);
    const std::vector<Vec3> x = coarse->positions(t.mesh.positions);
    const double fine = cloud_to_mesh(t.mesh.positions, captured).stats.mean_abs,
                 rendition = cloud_to_mesh(x, captured).stats.mean_abs;
    std::printf(
        "frame %zu: tracked key %.3f mm from the frame, the half-density rendition %.3f mm (%.3f at "
        "the key)\n",
        i, fine, rendition, own);
    // Following the tracked key adds little to what the coarser sampling costs at the key itself.
    EXPECT_LT(rendition, 1.25 * own + 2.0 * fine) << "frame " << i;
  }
  EXPECT_THROW((void)coarse->positions({Vec3::Zero()}), MeshError);
}

TEST(Pipeline, APackageHasEveryRenditionsGroupsAsFilesAndAManifest) {
  test::TempDir dir;
  SampleOptions so;
  so.frames = 8;
  so.target_faces = 4000;
  so.texture_size = 128;
  so.frame_textures = true;
  write_sample(dir.path() / "s", so);
  const Sequence seq = Sequence::open((dir.path() / "s/frames").string());
  PackageOptions po;
  po.run.track.key_interval = 4;  // the schedule alone: keys at frames 0 and 4
  po.run.track.key_topology = false;
  po.run.track.max_error = 1e9;
  po.run.track.max_error_share = 1.0;
  po.run.texture.enabled = true;
  po.ladder = {{1.0, 2.5e-4, 128, 400}, {0.5, 1e-3, 64, 100}};
  const PackageReport report = package_sequence(seq, dir / "pkg", po);
  EXPECT_EQ(report.frames, 8u);
  EXPECT_EQ(report.groups, 2u);
  ASSERT_EQ(report.renditions.size(), 2u);
  EXPECT_LT(report.renditions[1].key_vertices, 0.6 * report.renditions[0].key_vertices);
  EXPECT_LT(report.renditions[1].geometry_bytes, report.renditions[0].geometry_bytes);
  EXPECT_EQ(report.renditions[1].texture_width, 64);
  const nlohmann::json m = nlohmann::json::parse(test::read_text(dir / "pkg/manifest.json"));
  EXPECT_EQ(m["version"], "1.3");  // the oldest that holds what it uses: a front, no sound track
  // The sample faces +Z at its start (its body turns by 0.6 rad over 2 s): found from its frames.
  ASSERT_TRUE(report.front.has_value());
  EXPECT_EQ(m["front"]["source"], "estimated");
  const Vec3 front(m["front"]["direction"][0].get<double>(), m["front"]["direction"][1].get<double>(),
                   m["front"]["direction"][2].get<double>());
  EXPECT_GT(front.dot(Vec3::UnitZ()), std::cos(15.0 * 3.14159265 / 180.0)) << front.transpose();
  EXPECT_FALSE(m.contains("chunk"));  // the whole input
  EXPECT_EQ(m["renditions"][0]["ladder_step"], "1:0.00025:128:400");
  EXPECT_EQ(parse_ladder(m["renditions"][1]["ladder_step"].get<std::string>())[0].tolerance_share, 1e-3);
  EXPECT_EQ(m["frames"], 8);
  ASSERT_EQ(m["groups"].size(), 2u);
  EXPECT_EQ(m["groups"][1]["first_frame"], 4);
  EXPECT_EQ(m["groups"][1]["frames"], 4);
  ASSERT_EQ(m["renditions"].size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& r = m["renditions"][k];
    EXPECT_GT(r["bandwidth_bps"].get<double>(), 0.0);
    ASSERT_EQ(r["segments"].size(), 2u);
    for (std::size_t g = 0; g < 2; ++g) {
      // Every file is where the manifest says, of its size and hash.
      for (const char* part : {"geometry", "texture"}) {
        const auto& f = r["segments"][g][part];
        const std::string bytes = test::read_text(dir / "pkg" / f["url"].get<std::string>());
        EXPECT_EQ(bytes.size(), f["bytes"].get<std::size_t>());
        EXPECT_EQ(sha256_hex(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), f["sha256"]);
      }
      // The group's geometry decodes on its own: its frames, the rendition's key.
      const std::string geometry =
          test::read_text(dir / "pkg" / r["segments"][g]["geometry"]["url"].get<std::string>());
      const StreamReader reader =
          StreamReader::from_memory(std::vector<std::uint8_t>(geometry.begin(), geometry.end()), "group");
      std::size_t frames = 0;
      reader.decode([&](std::size_t, const Mesh& mesh) {
        EXPECT_EQ(mesh.positions.size(), r["segments"][g]["key_vertices"].get<std::size_t>());
        ++frames;
      });
      EXPECT_EQ(frames, 4u);
      // Its texture decodes too, at the rendition's size, the first picture a key.
      const std::string texture =
          test::read_text(dir / "pkg" / r["segments"][g]["texture"]["url"].get<std::string>());
      const SegmentTexture t = parse_texture_block(reinterpret_cast<const std::uint8_t*>(texture.data()),
                                                   texture.size(), 0, 4, "texture");
      ASSERT_EQ(t.packets.size(), 4u);
      VideoGroupDecoder d(*video_codec_from_id(t.codec), t.width, t.height);
      const Image first = d.decode(t.packets[0].data(), t.packets[0].size());
      EXPECT_EQ(first.width, k == 0 ? 128 : 64);
    }
  }
  EXPECT_THROW((void)parse_ladder("1:2.5e-4:1024"), Error);
  EXPECT_THROW((void)parse_ladder("2:2.5e-4:1024:6000"), Error);
  EXPECT_EQ(parse_ladder("1:2.5e-4:1024:6000,0.4:7.5e-4:512:600").size(), 2u);
}

TEST(Pipeline, TheFrontGivenIsRecordedAsGiven) {
  EXPECT_EQ(parse_front("-z"), -Vec3::UnitZ());
  EXPECT_EQ(parse_front("+x"), Vec3::UnitX());
  EXPECT_TRUE(parse_front("3,4").isApprox(Vec3(0.6, 0.0, 0.8)));
  EXPECT_TRUE(parse_front("3,0,-4").isApprox(Vec3(0.6, 0.0, -0.8)));
  for (const char* bad : {"", "up", "1", "1,2,3", "0,0", "1,,2", "1,2,3,4", "nan,1", "+y"})
    EXPECT_THROW((void)parse_front(bad), UsageError) << bad;
  test::TempDir dir;
  SampleOptions so;
  so.frames = 2;
  so.target_faces = 1500;
  so.sound = false;
  write_sample(dir.path() / "s", so);
  const Sequence seq = Sequence::open((dir.path() / "s/frames").string());
  PackageOptions po;
  po.ladder = {{1.0, 1e-3, 128, 100}};
  po.front = Vec3(-2.0, 0.5, 0.0);  // the library's caller: any length, the vertical dropped
  const PackageReport report = package_sequence(seq, dir / "pkg", po);
  ASSERT_TRUE(report.front.has_value());
  EXPECT_EQ(report.front->source, "given");
  const PackageManifest m = read_manifest(dir / "pkg");
  ASSERT_TRUE(m.front.has_value());
  EXPECT_EQ(m.front->direction, -Vec3::UnitX());
  EXPECT_EQ(m.version, "1.3");
  po.front = Vec3(0.0, 1.0, 0.0);
  EXPECT_THROW((void)package_sequence(seq, dir / "pkg2", po), Error);
}

TEST(Pipeline, PackageOutputIsPinned) {
  // The whole packager (read -> remesh -> track -> smooth -> code each rendition, re-bake and
  // code the textures as AV1, split into files, the manifest) on eight textured frames of the
  // sample, and what a reader decodes of it: every file's bytes and every decoded frame's
  // positions and picture are pinned, so that a refactoring proves it keeps them. (The video
  // encoder's tiles follow its threads: two, whatever the machine.)
  set_thread_count(2);
  test::TempDir dir;
  SampleOptions so;
  so.frames = 8;
  so.target_faces = 3000;
  so.texture_size = 128;
  so.frame_textures = true;
  write_sample(dir.path() / "s", so);
  const Sequence seq = Sequence::open((dir.path() / "s/frames").string());
  PackageOptions po;
  po.run.track.key_interval = 5;
  po.run.texture.enabled = true;
  po.ladder = {{1.0, 2.5e-4, 128, 400}, {0.5, 1e-3, 64, 100}};
  (void)package_sequence(seq, dir / "pkg", po);
  const std::string manifest = test::read_text(dir / "pkg/manifest.json");
  test::Fnv1a files;
  files.add_bytes(std::vector<std::uint8_t>(manifest.begin(), manifest.end()));
  const nlohmann::json m = nlohmann::json::parse(manifest);
  for (const auto& r : m["renditions"])
    for (const auto& segment : r["segments"])
      for (const char* part : {"geometry", "texture"}) {
        const std::string bytes = test::read_text(dir / "pkg" / segment[part]["url"].get<std::string>());
        files.add_bytes(std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
      }
  struct Hash : FrameWriter {
    test::Fnv1a decoded;
    void frame(std::size_t frame, const Mesh& mesh, const Image* picture) override {
      decoded.add(static_cast<std::uint32_t>(frame));
      for (const Vec3& p : mesh.positions)
        for (int a = 0; a < 3; ++a) {
          std::uint64_t bits = 0;
          std::memcpy(&bits, &p[a], 8);
          decoded.add(static_cast<std::uint32_t>(bits));
          decoded.add(static_cast<std::uint32_t>(bits >> 32));
        }
      ASSERT_NE(picture, nullptr);
      decoded.add_bytes(picture->rgb);
    }
  } hash;
  SourceOptions source;
  source.rendition = 1;
  FrameSource reader = FrameSource::open((dir / "pkg").string(), source);
  EXPECT_EQ(reader.read(0, 7, hash).written, 8u);
  const test::Fnv1a& decoded = hash.decoded;
  set_thread_count(0);
  // (gcc's release tree and clang's sanitizer tree round the sample's new figure differently.)
#if defined(__clang__)
  EXPECT_EQ(files.hex(), "d161d3c146447109");
  EXPECT_EQ(decoded.hex(), "a9a7820943f252ec");
#else
  EXPECT_EQ(files.hex(), "1861f6ddee966436");
  EXPECT_EQ(decoded.hex(), "330de354399f713f");
#endif
}

TEST(Pipeline, EncodeSequenceReportsTable2) {
  SampleOptions so;
  so.frames = 4;
  so.target_faces = 5000;
  const SampleFigure fig(so);
  const auto dir = test_path("frames");
  const std::vector<std::filesystem::path> files = write_frames(fig, dir);
  const auto out = dir / "seq.tmv";
  // Progress counts every frame as it is tracked, before its group is written.
  std::vector<std::size_t> tracked;
  std::size_t written = 0, tracked_before_first_write = 0;
  const EncodeReport r = encode_sequence(
      Sequence::from_files(files), out, {},
      [&](const FrameReport&) {
        if (written++ == 0) tracked_before_first_write = tracked.size();
      },
      [&](std::size_t n) { tracked.push_back(n); });
  ASSERT_EQ(r.frames.size(), so.frames);
  EXPECT_EQ(tracked, (std::vector<std::size_t>{1, 2, 3, 4}));
  EXPECT_EQ(written, so.frames);
  EXPECT_GE(tracked_before_first_write, 1u);
  EXPECT_EQ(r.stream_bytes, std::filesystem::file_size(out));
  EXPECT_GE(r.key_frames, 1u);
  std::uint64_t sum = 0;
  std::size_t faces = 0, lagging = 0;
  for (const FrameReport& f : r.frames) {
    sum += f.bytes;
    faces += f.raw_faces;
    EXPECT_EQ(f.raw_file_bytes, std::filesystem::file_size(files[f.frame]));
    EXPECT_GT(f.remeshed_vertices, 0u);
    EXPECT_LE(f.residual_vertices, f.remeshed_vertices);
    if (f.key) {
      EXPECT_EQ(f.residual_vertices, f.remeshed_vertices);
    }
    // The decoded frame's distance to its input: measured on every vertex, within the
    // tracking error plus the coding tolerance.
    EXPECT_EQ(f.input_distance.count, f.remeshed_vertices);
    EXPECT_LE(f.input_distance.mean_abs, f.track_error + r.tolerance);
    EXPECT_LE(f.input_distance.mean_abs, r.input_distance_max);
    EXPECT_LE(f.input_distance.p999_abs, f.input_distance.max_abs);
    EXPECT_LE(f.input_distance.p999_abs, r.input_distance_p999_max);
    EXPECT_GE(f.lagging, 0.0);
    EXPECT_LE(f.lagging, r.lagging_max);
    lagging += f.lagging > kLaggingShare;
  }
  EXPECT_EQ(r.lagging_frames, lagging);
  EXPECT_DOUBLE_EQ(r.lag_bound, kLagTolerances * r.tolerance);
  EXPECT_GT(r.input_distance_mean, 0.0);
  EXPECT_GE(r.input_distance_rms, r.input_distance_mean);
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
  const auto dir = test_path("pinned");
  const std::vector<std::filesystem::path> files = write_frames(fig, dir);
  EncodeOptions eo;
  eo.track.key_interval = 5;
  eo.track.max_error_share = 1.0;  // only the mean error counts: most frames are tracked
  // The defaults, and the tracker as it was before issue 17's second part (the paper's
  // placement, the last stiffness level 0.03): the same bytes as then.
  // The bytes are the compiler's: clang's floating-point code (the sanitizer tree's) differs
  // from gcc's (the release tree's) in the last bits of the tracker's solves, and the stream
  // with them. Each is pinned.
#if defined(__clang__)
  const char* const pinned_now = "1d508864193a120f";
  const char* const pinned_before = "df600fe66b4712a1";
#else
  const char* const pinned_now = "5339b92ec319a870";
  const char* const pinned_before = "c7616b3cf141b217";
#endif
  for (const bool before : {false, true}) {
    eo.track.key_placement = before ? KeyPlacement::first : KeyPlacement::centre;
    eo.track.deform.stiffness.back() = before ? 0.03 : DeformOptions{}.stiffness.back();
    const EncodeReport r = encode_sequence(Sequence::from_files(files), dir / "seq.tmv", eo);
    EXPECT_EQ(r.key_frames, 2u);  // frames 0 and 5, by the interval
    test::Fnv1a h;
    h.add_bytes(read_bytes(dir / "seq.tmv"));
    EXPECT_EQ(h.hex(), before ? pinned_before : pinned_now) << r.stream_bytes << " bytes";
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tempomesh
