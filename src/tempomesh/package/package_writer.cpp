#include "tempomesh/package/package_writer.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/sha256.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <string_view>

namespace tempomesh {
namespace {

/// Whether two renditions' segments start at the same frames.
bool same_schedule(const std::vector<SegmentInfo>& a, const std::vector<SegmentInfo>& b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [](const SegmentInfo& x, const SegmentInfo& y) {
           return x.first_frame == y.first_frame && x.frames == y.frames;
         });
}

/// The manifest's record of a rendition's texture track (none when the stream has none).
void describe_texture(const StreamInfo& info, PackageManifest::Rendition& r) {
  r.texture = info.has_texture();
  if (!r.texture) return;
  const auto codec = video_codec_from_id(info.texture.codec);
  if (!codec) throw DecodeError(fmt::format("texture codec {} is unknown", info.texture.codec));
  r.texture_codec = video_codec_name(*codec);
  r.webcodecs_codec = webcodecs_codec_string(*codec, info.texture.width, info.texture.height);
  r.texture_width = info.texture.width;
  r.texture_height = info.texture.height;
}

}  // namespace

PackageWritten write_package(const std::filesystem::path& dir,
                             const std::vector<PackageRenditionStream>& renditions,
                             const PackageDescription& description) {
  if (renditions.empty()) throw Error("package: no rendition");
  OutputSet out;
  out.make_folder(dir);
  PackageWritten result;
  PackageManifest& manifest = result.manifest;
  manifest.generator = description.generator;
  manifest.fps = description.fps;
  manifest.units = description.units;
  manifest.chunk = description.chunk;
  manifest.front = description.front;
  manifest.bbox_min = Vec3::Constant(std::numeric_limits<double>::infinity());
  manifest.bbox_max = -manifest.bbox_min;
  std::vector<SegmentInfo> schedule;
  for (std::size_t k = 0; k < renditions.size(); ++k) {
    const StreamReader reader = StreamReader::open(renditions[k].stream);
    if (k == 0) {
      schedule = reader.segments();
      manifest.frames = reader.info().frames;
    } else if (!same_schedule(schedule, reader.segments())) {
      throw Error("package: the renditions' groups differ (they share one key-frame schedule)");
    }
    PackageManifest::Rendition r;
    r.id = rendition_id(k);
    r.tolerance = reader.info().tolerance;
    r.ladder_step = renditions[k].ladder_step;
    describe_texture(reader.info(), r);
    out.make_folder(dir / r.id);
    for (std::size_t g = 0; g < reader.segments().size(); ++g) {
      const SegmentInfo& si = reader.segments()[g];
      // The group's box: its decoded frames' (the geometry stream's header carries it).
      Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
      reader.decode_segment(g, [&](std::size_t, const Mesh& m) {
        for (const Vec3& p : m.positions) {
          lo = lo.cwiseMin(p);
          hi = hi.cwiseMax(p);
        }
      });
      const SegmentFiles files = reader.segment_files(g, lo, hi);
      auto file = [&](const std::vector<std::uint8_t>& bytes, GroupFile kind) {
        PackageFile f{group_file_url(r.id, g, kind), bytes.size(), sha256_hex(bytes.data(), bytes.size())};
        out.write(dir / f.url, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
        return f;
      };
      r.geometry.push_back(file(files.geometry, GroupFile::geometry));
      if (r.texture) r.texture_files.push_back(file(files.texture, GroupFile::texture));
      r.group_key_vertices.push_back(si.vertices);
      if (k == 0) {
        manifest.groups.push_back({si.first_frame, si.frames, lo, hi});
        manifest.bbox_min = manifest.bbox_min.cwiseMin(lo);
        manifest.bbox_max = manifest.bbox_max.cwiseMax(hi);
      }
    }
    manifest.renditions.push_back(std::move(r));
    if (k == 0 && reader.info().has_sound()) {
      // The sound track, one for every rendition: rendition 0's sound blocks as they are.
      PackageManifest::Sound sound;
      sound.channels = reader.info().sound.channels;
      out.make_folder(dir / "audio");
      for (std::size_t g = 0; g < reader.segments().size(); ++g) {
        const std::vector<std::uint8_t> bytes = reader.sound_block(g);
        PackageFile f{sound_file_url(g), bytes.size(), sha256_hex(bytes.data(), bytes.size())};
        out.write(dir / f.url, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
        sound.files.push_back(std::move(f));
      }
      manifest.sound = std::move(sound);
    }
  }
  update_rates(manifest);
  // What is written is what a reader reads (within its size, the rates within its limits).
  const std::string text = write_manifest(manifest);
  (void)parse_manifest(text, (dir / kManifestName).string());
  out.write(dir / kManifestName, text);
  result.files = out.commit();
  return result;
}

}  // namespace tempomesh
