#include "tempomesh/pipeline/package.h"

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/sha256.h"
#include "tempomesh/io/image.h"
#include "tempomesh/pipeline/rendition.h"
#include "tempomesh/stream/manifest.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>
#include <system_error>

namespace tempomesh {

std::vector<Rendition> default_ladder() {
  return {
      {1.0, 2.5e-4, 1024, 6000}, {1.0, 5e-4, 1024, 2800}, {0.6, 5e-4, 1024, 1300}, {0.4, 7.5e-4, 512, 600}};
}

std::string ladder_step_text(const Rendition& r) {
  return fmt::format("{}:{}:{}:{}", r.key_ratio, r.tolerance_share, r.texture_size, r.texture_kbps);
}

std::vector<Rendition> parse_ladder(const std::string& text) {
  std::vector<Rendition> out;
  std::stringstream steps(text);
  for (std::string step; std::getline(steps, step, ',');) {
    Rendition r;
    char c1 = 0, c2 = 0, c3 = 0;
    std::istringstream in(step);
    in >> r.key_ratio >> c1 >> r.tolerance_share >> c2 >> r.texture_size >> c3 >> r.texture_kbps;
    if (!in || c1 != ':' || c2 != ':' || c3 != ':' || !in.eof())
      throw Error(fmt::format(
          "--ladder: step \"{}\" is not key_ratio:tolerance_share:texture_size:texture_kbps", step));
    if (!(r.key_ratio > 0.0 && r.key_ratio <= 1.0) || !(r.tolerance_share > 0.0 && r.tolerance_share < 0.1) ||
        r.texture_size < kMinVideoSide || r.texture_size > 8192 || r.texture_kbps < 10 ||
        r.texture_kbps > 200000)
      throw Error(
          fmt::format("--ladder: step \"{}\" is out of range (key ratio in (0, 1], tolerance share in "
                      "(0, 0.1), texture size {} to 8192, rate 10 to 200000 kbit/s)",
                      step, kMinVideoSide));
    out.push_back(r);
  }
  if (out.empty()) throw Error("--ladder: no steps");
  if (out.size() > 16) throw Error("--ladder: at most 16 steps");
  return out;
}

namespace {

/// A temporary folder of this process's own (made by mkdtemp: a new name, never one that
/// existed), removed with everything in it. (A run killed by a signal leaves it in the
/// system's temporary folder: the signal clean-up removes single files and empty folders.)
class TempFolder {
 public:
  TempFolder() {
    std::string name = (std::filesystem::temp_directory_path() / "tempomesh-package-XXXXXX").string();
    if (::mkdtemp(name.data()) == nullptr)
      throw IoError(fmt::format("{}: cannot make a temporary folder ({})", name, std::strerror(errno)));
    path_ = name;
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct Step {
  Rendition rendition;
  std::filesystem::path stream;
  std::unique_ptr<GroupWriter> writer;
  std::unique_ptr<RenditionMap> map;
  double tolerance = 0.0;
  int width = 0, height = 0;
};

}  // namespace

PackageReport package_sequence(const Sequence& sequence, const std::filesystem::path& dir,
                               const PackageOptions& options,
                               const std::function<void(std::size_t)>& on_frame) {
  if (sequence.size() == 0) throw Error("package: the sequence has no frames");
  if (options.ladder.empty()) throw Error("package: the ladder has no steps");
  const auto start = std::chrono::steady_clock::now();
  PackageReport report;
  Tracker tracker(options.track);
  const TempFolder temp;
  std::vector<Step> steps(options.ladder.size());
  std::string units;
  auto frame_texture = [&](const Mesh& frame, std::size_t i) {
    if (!frame.has_texture())
      throw Error(
          fmt::format("frame {} ({}): no texture for the texture track (name the textures with "
                      "--textures)",
                      i, sequence.frame_name(i)));
    return std::make_shared<const Image>(load_texture(frame, sequence.frame_name(i)));
  };
  // One tracked frame to every rendition (the tracker hands them over a group at a time).
  auto write = [&](const TrackedFrame& t) {
    const std::size_t i = t.frame;
    std::shared_ptr<const Image> texture;
    if (options.texture) texture = frame_texture(*t.input, i);
    for (Step& s : steps) {
      try {
        TrackedFrame r = t;
        if (s.rendition.key_ratio < 1.0) {
          if (t.key) {
            RemeshOptions ro = options.track.remesh;
            ro.target_edge = 0.0;
            ro.target_vertices = 0;
            ro.target_ratio = s.rendition.key_ratio;
            s.map = std::make_unique<RenditionMap>(t.mesh, ro);
          }
          r.mesh = s.map->key();
          if (!t.key) r.mesh.positions = s.map->positions(t.mesh.positions);
        }
        (void)s.writer->push(r, t.input, texture);
      } catch (const MeshError& e) {
        throw Error(fmt::format("frame {} ({}): {}", i, sequence.frame_name(i), e.what()));
      }
    }
  };
  FrameReader frames(sequence);  // the next frames read while the tracker works
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const std::shared_ptr<const Mesh> frame = frames.next();
    if (i == 0) {
      // A package of part of a longer input (frames chosen by --frames/--every) takes its
      // defaults (tolerances, units, texture sizes) from the input's first frame, as every
      // other package of it does, so that packages made apart agree and join
      // (stream/package_concat.h).
      const std::shared_ptr<const Mesh> reference =
          sequence.selected() ? std::make_shared<const Mesh>(sequence.load_source(0)) : frame;
      std::shared_ptr<const Image> texture;  // the reference's: it sets the pictures' sizes
      if (options.texture) {
        texture = frame_texture(*frame, 0);  // the first frame has one, or a clear error
        if (reference != frame && reference->has_texture())
          texture = std::make_shared<const Image>(load_texture(*reference, sequence.source()));
      }
      const double diagonal = bounding_box(*reference).diagonal();
      report.fps = options.fps > 0 ? options.fps : sequence.fps() > 0 ? sequence.fps() : 30.0;
      units = guess_units(diagonal);
      if (units == "unknown") units.clear();
      for (std::size_t k = 0; k < steps.size(); ++k) {
        Step& s = steps[k];
        s.rendition = options.ladder[k];
        s.stream = temp.path() / fmt::format("r{}.tmv", k);
        StreamWriterOptions w;
        s.tolerance = w.tolerance = s.rendition.tolerance_share * diagonal;
        w.uv_bits = options.uv_bits;
        w.fps = report.fps;
        w.units = units;
        std::optional<GroupTextureOptions> g;
        if (texture) {
          const int longest = std::max(texture->width, texture->height);
          const int side = std::min(s.rendition.texture_size, longest);
          const double scale = static_cast<double>(side) / longest;
          GroupTextureOptions t;
          t.video.codec = options.codec;
          t.video.width =
              std::max(kMinVideoSide, 2 * static_cast<int>(std::lround(texture->width * scale / 2)));
          t.video.height =
              std::max(kMinVideoSide, 2 * static_cast<int>(std::lround(texture->height * scale / 2)));
          t.video.fps = w.fps;
          t.video.bitrate_kbps = s.rendition.texture_kbps;
          t.video.speed = options.speed;
          t.bake = options.bake;
          s.width = t.video.width;
          s.height = t.video.height;
          g = t;
        }
        s.writer = std::make_unique<GroupWriter>(s.stream, w, options.smooth_motion, g);
        s.writer->measure_input(false);  // the package reports no distances
      }
    }
    for (const TrackedFrame& t : track_frame(tracker, frame, i, sequence.size(), sequence.frame_name(i)))
      write(t);
    if (on_frame) on_frame(i);
  }
  for (Step& s : steps) (void)s.writer->finish();

  // The files: each rendition's groups as a geometry stream and a texture file.
  OutputSet out;
  out.make_folder(dir);
  PackageManifest manifest;
  manifest.generator = "tempomesh package";
  manifest.frames = sequence.size();
  manifest.fps = report.fps;
  manifest.units = units;
  manifest.chunk = chunk_info(sequence);
  manifest.bbox_min = Vec3::Constant(std::numeric_limits<double>::infinity());
  manifest.bbox_max = -manifest.bbox_min;
  std::vector<SegmentInfo> schedule;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    Step& s = steps[k];
    const StreamReader reader = StreamReader::open(s.stream);
    if (k == 0) {
      schedule = reader.segments();
    } else if (reader.segments().size() != schedule.size() ||
               !std::equal(schedule.begin(), schedule.end(), reader.segments().begin(),
                           [](const SegmentInfo& a, const SegmentInfo& b) {
                             return a.first_frame == b.first_frame && a.frames == b.frames;
                           })) {
      throw Error("package: the renditions' groups differ (they share one key-frame schedule)");
    }
    PackageManifest::Rendition r;
    r.id = fmt::format("r{}", k);
    r.tolerance = s.tolerance;
    r.ladder_step = ladder_step_text(s.rendition);
    r.texture = s.width > 0;
    if (r.texture) {
      r.texture_codec = video_codec_name(options.codec);
      r.webcodecs_codec = webcodecs_codec_string(options.codec, s.width, s.height);
      r.texture_width = s.width;
      r.texture_height = s.height;
    }
    out.make_folder(dir / r.id);
    for (std::size_t g = 0; g < reader.segments().size(); ++g) {
      const SegmentInfo& si = reader.segments()[g];
      Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
      reader.decode_segment(g, [&](std::size_t, const Mesh& m) {
        for (const Vec3& p : m.positions) {
          lo = lo.cwiseMin(p);
          hi = hi.cwiseMax(p);
        }
      });
      const SegmentFiles files = reader.segment_files(g, lo, hi);
      auto file = [&](const std::vector<std::uint8_t>& bytes, const char* extension) {
        PackageFile f{fmt::format("{}/{:05d}.{}", r.id, g, extension), bytes.size(),
                      sha256_hex(bytes.data(), bytes.size())};
        out.write(dir / f.url, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
        return f;
      };
      r.geometry.push_back(file(files.geometry, "tmv"));
      if (r.texture) r.texture_files.push_back(file(files.texture, "tmt"));
      r.group_key_vertices.push_back(si.vertices);
      if (k == 0) {
        manifest.groups.push_back({si.first_frame, si.frames, lo, hi});
        manifest.bbox_min = manifest.bbox_min.cwiseMin(lo);
        manifest.bbox_max = manifest.bbox_max.cwiseMax(hi);
      }
    }
    manifest.renditions.push_back(std::move(r));
  }
  update_rates(manifest);
  for (const PackageManifest::Rendition& r : manifest.renditions) {
    RenditionReport rr;
    rr.tolerance = r.tolerance;
    rr.texture_width = r.texture_width;
    rr.texture_height = r.texture_height;
    for (const PackageFile& f : r.geometry) rr.geometry_bytes += f.bytes;
    for (const PackageFile& f : r.texture_files) rr.texture_bytes += f.bytes;
    double key_vertices = 0.0;
    for (const std::uint64_t v : r.group_key_vertices) key_vertices += static_cast<double>(v);
    rr.key_vertices = key_vertices / static_cast<double>(r.group_key_vertices.size());
    report.renditions.push_back(rr);
  }
  report.frames = sequence.size();
  report.groups = schedule.size();
  // What is written is what a reader reads (within its size, the rates within its limits).
  const std::string text = write_manifest(manifest);
  (void)parse_manifest(text, (dir / "manifest.json").string());
  out.write(dir / "manifest.json", text);
  report.files = out.commit();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace tempomesh
