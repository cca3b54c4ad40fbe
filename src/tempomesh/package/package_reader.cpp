#include "tempomesh/package/package_reader.h"

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/sha256.h"

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

namespace tempomesh {
struct PackageReader::Impl {
  std::string source;
  // HTTP: the client and the manifest's folder on the server; else the folder on disk.
  std::unique_ptr<httplib::Client> http;
  std::string base;
  std::filesystem::path folder;
  PackageManifest manifest;
  std::uint64_t fetched = 0;

  /// The file `rel` of the package, of at most `max_bytes` (more is a DecodeError: a body is
  /// never read past what the manifest says it holds).
  std::string get(const std::string& rel, std::uint64_t max_bytes, const std::string& what) {
    std::string bytes;
    if (http) {
      bool too_long = false;
      const auto res = http->Get(base + rel, [&](const char* data, std::size_t length) {
        if (bytes.size() + length > max_bytes) {
          too_long = true;
          return false;
        }
        bytes.append(data, length);
        return true;
      });
      if (too_long)
        throw DecodeError(fmt::format("{}: {} holds more than {} bytes", what, base + rel, max_bytes));
      if (!res)
        throw IoError(fmt::format("{}: {}{} unreachable ({})", what, source.substr(0, source.find('/', 7)),
                                  base + rel, httplib::to_string(res.error())));
      if (res->status != 200)
        throw IoError(fmt::format("{}: {} answered HTTP {}", what, base + rel, res->status));
    } else {
      // A regular file of bounded size (not a FIFO, a device or a folder): read_regular_file's checks.
      try {
        bytes = read_regular_file(folder / rel, max_bytes);
      } catch (const IoError& e) {
        throw IoError(fmt::format("{}: {}", what, e.what()));
      }
    }
    fetched += bytes.size();
    return bytes;
  }

  std::vector<std::uint8_t> fetch(const PackageFile& f, const std::string& what) {
    const std::string bytes = get(f.url, f.bytes, what);
    check_package_file(bytes, f, what);
    return {bytes.begin(), bytes.end()};
  }
};

PackageReader::PackageReader() : impl_(std::make_unique<Impl>()) {}
PackageReader::~PackageReader() = default;
PackageReader::PackageReader(PackageReader&&) noexcept = default;
PackageReader& PackageReader::operator=(PackageReader&&) noexcept = default;

PackageReader PackageReader::open(const std::string& source) {
  PackageReader r;
  Impl& s = *r.impl_;
  s.source = source;
  std::string manifest_name = "manifest.json";
  if (source.rfind("http://", 0) == 0) {
    const std::size_t slash = source.find('/', 7);
    const std::string authority =
        source.substr(7, slash == std::string::npos ? std::string::npos : slash - 7);
    std::string path = slash == std::string::npos ? "/" : source.substr(slash);
    if (authority.empty()) throw IoError(source + ": no host in the URL");
    std::string host = authority;
    int port = 80;
    if (const std::size_t colon = authority.rfind(':'); colon != std::string::npos) {
      host = authority.substr(0, colon);
      const std::string p = authority.substr(colon + 1);
      if (p.empty() || p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos ||
          std::stoi(p) > 65535)
        throw IoError(source + ": a bad port in the URL");
      port = std::stoi(p);
    }
    if (path.back() == '/') path += manifest_name;
    const std::size_t last = path.rfind('/');
    s.base = path.substr(0, last + 1);
    manifest_name = path.substr(last + 1);
    s.http = std::make_unique<httplib::Client>(host, port);
    s.http->set_connection_timeout(10, 0);
    s.http->set_decompress(false);  // the bytes as stored: their size and hash are the manifest's
    s.http->set_read_timeout(30, 0);
  } else {
    std::filesystem::path p(source);
    if (std::filesystem::is_directory(p)) p /= manifest_name;
    s.folder = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
    manifest_name = p.filename().string();
  }
  s.manifest = parse_manifest(s.get(manifest_name, kMaxManifestBytes, source), source);
  return r;
}

const PackageManifest& PackageReader::manifest() const { return impl_->manifest; }
std::uint64_t PackageReader::bytes_fetched() const { return impl_->fetched; }
PackageGroup PackageReader::fetch_group(std::size_t rendition, std::size_t group, bool textures) {
  Impl& s = *impl_;
  const PackageManifest& m = s.manifest;
  if (rendition >= m.renditions.size())
    throw Error(fmt::format("{}: no rendition {} (it has {})", s.source, rendition, m.renditions.size()));
  if (group >= m.groups.size())
    throw Error(fmt::format("{}: no group {} (it has {})", s.source, group, m.groups.size()));
  const PackageManifest::Rendition& r = m.renditions[rendition];
  const PackageManifest::Group& g = m.groups[group];
  const std::string what = fmt::format("{}: rendition {}, group {}", s.source, r.id, group);
  PackageGroup out{StreamReader::from_memory(s.fetch(r.geometry[group], what), what), std::nullopt};
  if (out.geometry.info().frames != g.frames)
    throw DecodeError(
        fmt::format("{}: {} frames, the manifest says {}", what, out.geometry.info().frames, g.frames));
  if (textures && r.texture) {
    const std::vector<std::uint8_t> bytes = s.fetch(r.texture_files[group], what);
    out.texture = parse_texture_block(bytes.data(), bytes.size(), static_cast<std::uint32_t>(g.first_frame),
                                      static_cast<std::uint32_t>(g.frames), what + ", texture");
  }
  return out;
}

SegmentSound PackageReader::fetch_sound(std::size_t group) {
  Impl& s = *impl_;
  const PackageManifest& m = s.manifest;
  if (!m.sound) throw Error(fmt::format("{}: no sound track", s.source));
  if (group >= m.groups.size())
    throw Error(fmt::format("{}: no group {} (it has {})", s.source, group, m.groups.size()));
  const PackageManifest::Group& g = m.groups[group];
  const std::string what = fmt::format("{}: group {}'s sound", s.source, group);
  const std::vector<std::uint8_t> bytes = s.fetch(m.sound->files[group], what);
  SegmentSound sound = parse_sound_block(bytes.data(), bytes.size(), what);
  SoundBlockHeader h;
  (void)parse_sound_block_header(bytes.data(), h);
  if (h.first_frame != g.first_frame || h.frames != g.frames)
    throw DecodeError(fmt::format("{}: it holds frames {}+{}, the group {}+{}", what, h.first_frame, h.frames,
                                  g.first_frame, g.frames));
  const auto time = [&](std::size_t frame) {
    return static_cast<std::int64_t>(std::llround(static_cast<double>(frame) * kSoundRate / m.fps));
  };
  if (std::abs(static_cast<std::int64_t>(sound.samples) -
               (time(g.first_frame + g.frames) - time(g.first_frame))) > 2)
    throw DecodeError(
        fmt::format("{}: {} samples for {} frames at {} fps", what, sound.samples, g.frames, m.fps));
  if (sound.channels != m.sound->channels)
    throw DecodeError(
        fmt::format("{}: {} channels, the manifest says {}", what, sound.channels, m.sound->channels));
  return sound;
}

}  // namespace tempomesh
