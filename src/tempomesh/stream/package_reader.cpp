#include "tempomesh/stream/package_reader.h"

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/sha256.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <optional>

namespace tempomesh {
namespace {

constexpr std::size_t kMaxManifestBytes = 16u << 20;
constexpr std::size_t kMaxGroups = 1000000, kMaxRenditions = 64;
constexpr std::uint64_t kMaxFileBytes = 1u << 30;
/// Frames a manifest may hold (as the stream format's frame numbers, 32 bits; 18 days at 30
/// fps), so that no sum of group lengths wraps and no reader sizes a list by a lie.
constexpr std::uint64_t kMaxFrames = std::uint64_t{1} << 24;

/// A non-negative integer of at most `max`, or DecodeError (negative numbers, fractions and
/// floats beyond 64 bits are refused before any conversion).
std::uint64_t unsigned_of(const nlohmann::json& j, const char* key, std::uint64_t max,
                          const std::string& what) {
  const nlohmann::json& v = j.at(key);
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
    throw DecodeError(fmt::format("{}: \"{}\" is not a non-negative integer", what, key));
  const std::uint64_t x = v.get<std::uint64_t>();
  if (x > max) throw DecodeError(fmt::format("{}: \"{}\" {} is more than {}", what, key, x, max));
  return x;
}

PackageFile file_of(const nlohmann::json& j, const std::string& what) {
  PackageFile f;
  f.url = j.at("url").get<std::string>();
  f.bytes = unsigned_of(j, "bytes", kMaxFileBytes, what);
  f.sha256 = j.at("sha256").get<std::string>();
  // As the schema's pattern: segments of [A-Za-z0-9_-] and dots, none starting with a dot or a
  // dash, separated by single slashes.
  bool url_ok =
      !f.url.empty() && f.url.size() <= 1024 &&
      f.url.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_./-") ==
          std::string::npos;
  for (std::size_t i = 0; url_ok && i < f.url.size(); ++i)
    if ((i == 0 || f.url[i - 1] == '/') && (f.url[i] == '.' || f.url[i] == '-' || f.url[i] == '/'))
      url_ok = false;
  if (url_ok && f.url.back() == '/') url_ok = false;
  if (!url_ok)
    throw DecodeError(fmt::format("{}: URL \"{}\" is not a relative path of the package", what, f.url));
  if (f.bytes == 0) throw DecodeError(fmt::format("{}: {} of 0 bytes", what, f.url));
  if (f.sha256.size() != 64 || f.sha256.find_first_not_of("0123456789abcdef") != std::string::npos)
    throw DecodeError(fmt::format("{}: not a SHA-256", what));
  return f;
}

}  // namespace

PackageManifest parse_manifest(const std::string& json, const std::string& name) {
  if (json.size() > kMaxManifestBytes)
    throw DecodeError(fmt::format("{}: manifest of {} bytes", name, json.size()));
  PackageManifest m;
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    if (j.at("format") != "tempomesh-package") throw DecodeError(name + ": not a tempomesh package manifest");
    m.version = j.at("version").get<std::string>();
    if (m.version.rfind("1.", 0) != 0)
      throw DecodeError(fmt::format("{}: manifest version {} (this reader reads 1.x)", name, m.version));
    m.frames = unsigned_of(j, "frames", kMaxFrames, name);
    if (!j.at("fps").is_number()) throw DecodeError(name + ": \"fps\" is not a number");
    m.fps = j.at("fps").get<double>();
    if (!(m.fps > 0 && m.fps <= 1000)) throw DecodeError(fmt::format("{}: fps {}", name, m.fps));
    const auto& groups = j.at("groups");
    if (groups.empty() || groups.size() > kMaxGroups)
      throw DecodeError(fmt::format("{}: {} groups", name, groups.size()));
    std::size_t next = 0;
    for (const auto& g : groups) {
      const std::string what = fmt::format("{}: group {}", name, m.groups.size());
      PackageManifest::Group group{unsigned_of(g, "first_frame", kMaxFrames, what),
                                   unsigned_of(g, "frames", kMaxFrames, what)};
      if (group.first_frame != next || group.frames == 0 || group.frames > m.frames)
        throw DecodeError(fmt::format("{}: group {} does not follow the one before (frames {}+{})", name,
                                      m.groups.size(), group.first_frame, group.frames));
      next += group.frames;
      m.groups.push_back(group);
    }
    if (next != m.frames)
      throw DecodeError(fmt::format("{}: the groups hold {} of {} frames", name, next, m.frames));
    const auto& renditions = j.at("renditions");
    if (renditions.empty() || renditions.size() > kMaxRenditions)
      throw DecodeError(fmt::format("{}: {} renditions", name, renditions.size()));
    for (const auto& r : renditions) {
      PackageManifest::Rendition out;
      out.id = r.at("id").get<std::string>();
      const std::string rendition = fmt::format("{}: rendition {}", name, m.renditions.size());
      out.bandwidth_bps = unsigned_of(r, "bandwidth_bps", std::uint64_t{1} << 40, rendition);
      out.texture = r.contains("texture");
      if (out.texture) {
        out.texture_width =
            static_cast<int>(unsigned_of(r["texture"], "width", 16384, rendition + ", texture"));
        out.texture_height =
            static_cast<int>(unsigned_of(r["texture"], "height", 16384, rendition + ", texture"));
      }
      const auto& segments = r.at("segments");
      if (segments.size() != m.groups.size())
        throw DecodeError(fmt::format("{}: rendition {} has {} segments for {} groups", name, out.id,
                                      segments.size(), m.groups.size()));
      for (std::size_t g = 0; g < segments.size(); ++g) {
        const std::string what = fmt::format("{}: rendition {}, group {}", name, out.id, g);
        out.geometry.push_back(file_of(segments[g].at("geometry"), what));
        if (out.texture) out.texture_files.push_back(file_of(segments[g].at("texture"), what));
      }
      m.renditions.push_back(std::move(out));
    }
  } catch (const nlohmann::json::exception& e) {
    throw DecodeError(fmt::format("{}: not a valid manifest ({})", name, e.what()));
  }
  return m;
}

struct PackageReader::Impl {
  std::string source;
  // HTTP: the client and the manifest's folder on the server; else the folder on disk.
  std::unique_ptr<httplib::Client> http;
  std::string base;
  std::filesystem::path folder;
  PackageManifest manifest;
  std::uint64_t fetched = 0;
  double tolerance = 0.0;  // of the group stream being decoded
  std::string units;       // of the group stream being decoded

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
    if (bytes.size() != f.bytes)
      throw DecodeError(
          fmt::format("{}: {} has {} bytes, the manifest says {}", what, f.url, bytes.size(), f.bytes));
    if (sha256_hex(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()) != f.sha256)
      throw DecodeError(fmt::format("{}: {} does not match its SHA-256 (damaged)", what, f.url));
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
double PackageReader::stream_tolerance() const { return impl_->tolerance; }
const std::string& PackageReader::stream_units() const { return impl_->units; }

void PackageReader::decode(std::size_t rendition, std::size_t first, std::size_t last, bool textures,
                           const std::function<void(std::size_t, const Mesh&, const Image*)>& sink) {
  Impl& s = *impl_;
  const PackageManifest& m = s.manifest;
  if (rendition >= m.renditions.size())
    throw Error(fmt::format("{}: no rendition {} (it has {})", s.source, rendition, m.renditions.size()));
  const PackageManifest::Rendition& r = m.renditions[rendition];
  textures = textures && r.texture;
  for (std::size_t g = 0; g < m.groups.size(); ++g) {
    const PackageManifest::Group& group = m.groups[g];
    const std::size_t end = group.first_frame + group.frames;  // one past the group's last frame
    if (end <= first || group.first_frame > last) continue;
    const std::string what = fmt::format("{}: rendition {}, group {}", s.source, r.id, g);
    const StreamReader reader = StreamReader::from_memory(s.fetch(r.geometry[g], what), what);
    if (reader.info().frames != group.frames)
      throw DecodeError(
          fmt::format("{}: {} frames, the manifest says {}", what, reader.info().frames, group.frames));
    s.tolerance = reader.info().tolerance;
    s.units = reader.info().units;
    std::optional<SegmentTexture> texture;
    std::unique_ptr<VideoGroupDecoder> video;
    std::size_t decoded_pictures = 0;
    if (textures) {
      const std::vector<std::uint8_t> bytes = s.fetch(r.texture_files[g], what);
      texture = parse_texture_block(bytes.data(), bytes.size(), static_cast<std::uint32_t>(group.first_frame),
                                    static_cast<std::uint32_t>(group.frames), what + ", texture");
      const auto codec = video_codec_from_id(texture->codec);
      if (!codec) throw DecodeError(what + ": unknown texture codec");
      video = std::make_unique<VideoGroupDecoder>(*codec, texture->width, texture->height);
    }
    DecodeOptions o;
    o.first = first > group.first_frame ? first - group.first_frame : 0;
    o.last = std::min(last, end - 1) - group.first_frame;
    reader.decode(
        [&](std::size_t f, const Mesh& mesh) {
          if (!texture) {
            sink(group.first_frame + f, mesh, nullptr);
            return;
          }
          Image picture;
          while (decoded_pictures <= f) {  // pictures before the range's first are decoded, not shown
            const auto& p = texture->packets[decoded_pictures++];
            picture = video->decode(p.data(), p.size());
          }
          sink(group.first_frame + f, mesh, &picture);
        },
        o);
  }
}

}  // namespace tempomesh
