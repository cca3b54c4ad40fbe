// libFuzzer target for what a packaged stream's reader and server parse from
// the network (scripts/fuzz.sh, target "package"); the first byte picks:
//   0: a manifest (package/manifest.cpp, parse_manifest), and what it parsed written back and parsed again;
//   1: a Range header against a file size (8 bytes, then the header) (serve/serve.cpp);
//   2: a request path resolved under /usr/share/doc (serve/serve.cpp).
// Invariants are checked: ranges inside the file and in order, paths inside the root.
#include "tempomesh/core/error.h"
#include "tempomesh/package/manifest.h"
#include "tempomesh/serve/serve.h"

#include <cstddef>
#include <cstdint>
#include <string>

using namespace tempomesh;

namespace {

bool same_files(const std::vector<PackageFile>& a, const std::vector<PackageFile>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].url != b[i].url || a[i].bytes != b[i].bytes || a[i].sha256 != b[i].sha256) return false;
  return true;
}

/// Whether a manifest read back (`a`) says what the one written (`b`) said: every field the
/// model holds, the version the one the writer chose.
bool same_manifest(const PackageManifest& a, const PackageManifest& b) {
  if (a.version != manifest_version(b) || a.generator != b.generator || a.frames != b.frames ||
      a.fps != b.fps || a.units != b.units || a.bbox_min != b.bbox_min || a.bbox_max != b.bbox_max ||
      a.chunk != b.chunk || a.groups.size() != b.groups.size() || a.renditions.size() != b.renditions.size())
    return false;
  for (std::size_t g = 0; g < a.groups.size(); ++g)
    if (a.groups[g].first_frame != b.groups[g].first_frame || a.groups[g].frames != b.groups[g].frames ||
        a.groups[g].bbox_min != b.groups[g].bbox_min || a.groups[g].bbox_max != b.groups[g].bbox_max)
      return false;
  for (std::size_t k = 0; k < a.renditions.size(); ++k) {
    const PackageManifest::Rendition& x = a.renditions[k];
    const PackageManifest::Rendition& y = b.renditions[k];
    if (x.id != y.id || x.bandwidth_bps != y.bandwidth_bps ||
        x.average_bandwidth_bps != y.average_bandwidth_bps || x.geometry_bps != y.geometry_bps ||
        x.texture_bps != y.texture_bps || x.tolerance != y.tolerance || x.key_vertices != y.key_vertices ||
        x.ladder_step != y.ladder_step || x.texture != y.texture || x.texture_codec != y.texture_codec ||
        x.webcodecs_codec != y.webcodecs_codec || x.texture_width != y.texture_width ||
        x.texture_height != y.texture_height || !same_files(x.geometry, y.geometry) ||
        !same_files(x.texture_files, y.texture_files) || x.group_key_vertices != y.group_key_vertices)
      return false;
  }
  if (a.sound.has_value() != b.sound.has_value() || a.front.has_value() != b.front.has_value()) return false;
  if (a.sound && (a.sound->codec != b.sound->codec || a.sound->webcodecs_codec != b.sound->webcodecs_codec ||
                  a.sound->channels != b.sound->channels || a.sound->rate != b.sound->rate ||
                  a.sound->bps != b.sound->bps || !same_files(a.sound->files, b.sound->files)))
    return false;
  // The front is written to 3 decimals and read back as a unit vector.
  if (a.front && (!((a.front->direction - b.front->direction).cwiseAbs().maxCoeff() <= 2e-3) ||
                  a.front->source != b.front->source || a.front->direction.y() != 0.0))
    return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string rest(reinterpret_cast<const char*>(data + 1), size - 1);
  switch (data[0] % 3) {
    case 0:
      try {
        const PackageManifest m = parse_manifest(rest, "fuzz");
        std::size_t frames = 0;
        for (const auto& g : m.groups) frames += g.frames;
        if (frames != m.frames) __builtin_trap();
        for (const auto& r : m.renditions)
          if (r.geometry.size() != m.groups.size()) __builtin_trap();
        // What is accepted is written back as it was read (the rates as they stand), and read
        // again; only a manifest that grew past the limit when written out may be refused.
        const std::string text = write_manifest(m);
        if (text.size() <= kMaxManifestBytes) {
          PackageManifest again;
          try {
            again = parse_manifest(text, "fuzz again");
          } catch (const Error&) {
            __builtin_trap();
          }
          if (!same_manifest(again, m)) __builtin_trap();
        }
      } catch (const Error&) {
      }
      break;
    case 1: {
      if (rest.size() < 8) return 0;
      std::uint64_t file = 0;
      for (int i = 7; i >= 0; --i)
        file = (file << 8) | static_cast<std::uint8_t>(rest[static_cast<std::size_t>(i)]);
      const auto ranges = parse_byte_ranges(std::string_view(rest).substr(8), file);
      if (ranges)
        for (const ByteRange& r : *ranges)
          if (r.first > r.last || r.last >= file) __builtin_trap();
      break;
    }
    default: {
      static const std::filesystem::path root = std::filesystem::canonical("/usr/share/doc");
      const auto file = resolve_request_path(root, rest);
      if (file && file->string().rfind(root.string() + "/", 0) != 0) __builtin_trap();
      break;
    }
  }
  return 0;
}
