#include "tempomesh/package/manifest.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/sha256.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace tempomesh {
namespace {

constexpr std::size_t kMaxRenditions = 64;
constexpr std::uint64_t kMaxFileBytes = 1u << 30;
constexpr std::uint64_t kMaxBps = std::uint64_t{1} << 40;
constexpr std::uint64_t kMaxU32 = std::numeric_limits<std::uint32_t>::max();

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

/// A finite number, or DecodeError.
double number_of(const nlohmann::json& j, const char* key, const std::string& what) {
  const nlohmann::json& v = j.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw DecodeError(fmt::format("{}: \"{}\" is not a number", what, key));
  return v.get<double>();
}

/// A string of at most `max` characters, or DecodeError.
std::string string_of(const nlohmann::json& j, const char* key, std::size_t max, const std::string& what) {
  const nlohmann::json& v = j.at(key);
  if (!v.is_string()) throw DecodeError(fmt::format("{}: \"{}\" is not a string", what, key));
  std::string s = v.get<std::string>();
  if (s.size() > max)
    throw DecodeError(fmt::format("{}: \"{}\" is longer than {} characters", what, key, max));
  return s;
}

/// `{min: [x, y, z], max: [x, y, z]}` with min <= max, or DecodeError.
void box_of(const nlohmann::json& j, Vec3& lo, Vec3& hi, const std::string& what) {
  const nlohmann::json& box = j.at("bbox");
  for (const char* end : {"min", "max"}) {
    const nlohmann::json& v = box.at(end);
    if (!v.is_array() || v.size() != 3)
      throw DecodeError(fmt::format("{}: bbox \"{}\" is not three numbers", what, end));
    Vec3& out = end[1] == 'i' ? lo : hi;
    for (int i = 0; i < 3; ++i) {
      if (!v[static_cast<std::size_t>(i)].is_number() ||
          !std::isfinite(v[static_cast<std::size_t>(i)].get<double>()))
        throw DecodeError(fmt::format("{}: bbox \"{}\" is not three numbers", what, end));
      out[i] = v[static_cast<std::size_t>(i)].get<double>();
    }
  }
  if (!(lo.array() <= hi.array()).all()) throw DecodeError(what + ": bbox \"min\" is above \"max\"");
}

PackageFile file_of(const nlohmann::json& j, const std::string& what) {
  PackageFile f;
  f.url = string_of(j, "url", 1024, what);
  f.bytes = unsigned_of(j, "bytes", kMaxFileBytes, what);
  f.sha256 = string_of(j, "sha256", 64, what);
  // As the schema's pattern: segments of [A-Za-z0-9_-] and dots, none starting with a dot or a
  // dash, separated by single slashes.
  bool url_ok = !f.url.empty() && f.url.find_first_not_of(
                                      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_./-") ==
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

nlohmann::json file_json(const PackageFile& f) {
  return {{"url", f.url}, {"bytes", f.bytes}, {"sha256", f.sha256}};
}

nlohmann::json box_json(const Vec3& lo, const Vec3& hi) {
  return {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}};
}

std::uint64_t rounded(double x) { return static_cast<std::uint64_t>(std::llround(x)); }

/// The front record: a direction of length about 1 at right angles to +Y (within 0.01), and
/// its source.
PackageManifest::Front front_of(const nlohmann::json& f, const std::string& what) {
  if (!f.is_object()) throw DecodeError(what + ": not an object");
  PackageManifest::Front front;
  const nlohmann::json& d = f.contains("direction") ? f["direction"] : nlohmann::json();
  if (!d.is_array() || d.size() != 3 || !d[0].is_number() || !d[1].is_number() || !d[2].is_number())
    throw DecodeError(what + ": \"direction\" is not three numbers");
  front.direction = Vec3(d[0].get<double>(), d[1].get<double>(), d[2].get<double>());
  const double length = front.direction.norm();
  if (!(std::abs(length - 1.0) <= 0.01) || !(std::abs(front.direction.y()) <= 0.01))
    throw DecodeError(what + ": \"direction\" is not a horizontal unit vector");
  // Held as the model says: exactly horizontal and of length 1 (the text keeps 3 decimals).
  front.direction.y() = 0.0;
  front.direction.normalize();
  front.source = string_of(f, "source", 16, what);
  if (front.source != "estimated" && front.source != "given")
    throw DecodeError(fmt::format("{}: source \"{}\" (estimated or given)", what, front.source));
  return front;
}

}  // namespace

PackageManifest parse_manifest(const std::string& json, const std::string& name) {
  if (json.size() > kMaxManifestBytes)
    throw DecodeError(fmt::format("{}: manifest of {} bytes", name, json.size()));
  PackageManifest m;
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    if (!j.is_object() || !j.contains("format") || j["format"] != "tempomesh-package")
      throw DecodeError(name + ": not a tempomesh package manifest");
    m.version = string_of(j, "version", 16, name);
    if (m.version.rfind("1.", 0) != 0)
      throw DecodeError(fmt::format("{}: manifest version {} (this reader reads 1.x)", name, m.version));
    if (j.contains("generator")) m.generator = string_of(j, "generator", 256, name);
    m.frames = unsigned_of(j, "frames", kMaxPackageFrames, name);
    m.fps = number_of(j, "fps", name);
    if (!(m.fps >= 1e-3 && m.fps <= 1000))
      throw DecodeError(fmt::format("{}: fps {} (0.001 to 1000)", name, m.fps));
    m.units = string_of(j, "units", 8, name);
    box_of(j, m.bbox_min, m.bbox_max, name);
    if (j.contains("chunk")) {
      const nlohmann::json& c = j["chunk"];
      const std::string what = name + ": chunk";
      ChunkInfo chunk;
      chunk.first = static_cast<std::uint32_t>(unsigned_of(c, "first_input_frame", kMaxU32, what));
      chunk.step = static_cast<std::uint32_t>(unsigned_of(c, "step", kMaxU32, what));
      chunk.input_frames = static_cast<std::uint32_t>(unsigned_of(c, "input_frames", kMaxU32, what));
      if (chunk.step == 0) throw DecodeError(what + ": a step of 0 frames");
      if (m.frames == 0 || chunk.last_input_frame(static_cast<std::uint32_t>(m.frames)) >= chunk.input_frames)
        throw DecodeError(
            fmt::format("{}: {} frames from input frame {} every {} do not fit a {}-frame input", what,
                        m.frames, chunk.first, chunk.step, chunk.input_frames));
      m.chunk = chunk;
    }
    const auto& groups = j.at("groups");
    if (!groups.is_array() || groups.empty() || groups.size() > kMaxPackageGroups)
      throw DecodeError(fmt::format("{}: {} groups", name, groups.size()));
    std::size_t next = 0;
    for (const auto& g : groups) {
      const std::string what = fmt::format("{}: group {}", name, m.groups.size());
      PackageManifest::Group group;
      group.first_frame = unsigned_of(g, "first_frame", kMaxPackageFrames, what);
      group.frames = unsigned_of(g, "frames", kMaxPackageFrames, what);
      if (group.first_frame != next || group.frames == 0 || group.frames > m.frames)
        throw DecodeError(fmt::format("{}: group {} does not follow the one before (frames {}+{})", name,
                                      m.groups.size(), group.first_frame, group.frames));
      box_of(g, group.bbox_min, group.bbox_max, what);
      next += group.frames;
      m.groups.push_back(group);
    }
    if (next != m.frames)
      throw DecodeError(fmt::format("{}: the groups hold {} of {} frames", name, next, m.frames));
    const auto& renditions = j.at("renditions");
    if (!renditions.is_array() || renditions.empty() || renditions.size() > kMaxRenditions)
      throw DecodeError(fmt::format("{}: {} renditions", name, renditions.size()));
    for (const auto& r : renditions) {
      PackageManifest::Rendition out;
      const std::string rendition = fmt::format("{}: rendition {}", name, m.renditions.size());
      out.id = string_of(r, "id", 8, rendition);
      if (out.id.size() < 2 || out.id[0] != 'r' ||
          out.id.find_first_not_of("0123456789", 1) != std::string::npos)
        throw DecodeError(fmt::format("{}: id \"{}\" is not rK", rendition, out.id));
      out.bandwidth_bps = unsigned_of(r, "bandwidth_bps", kMaxBps, rendition);
      out.average_bandwidth_bps = unsigned_of(r, "average_bandwidth_bps", kMaxBps, rendition);
      out.geometry_bps = unsigned_of(r, "geometry_bps", kMaxBps, rendition);
      out.tolerance = number_of(r, "tolerance", rendition);
      if (!(out.tolerance > 0)) throw DecodeError(fmt::format("{}: tolerance {}", rendition, out.tolerance));
      out.key_vertices = unsigned_of(r, "key_vertices", kMaxU32, rendition);
      if (r.contains("ladder_step")) out.ladder_step = string_of(r, "ladder_step", 128, rendition);
      out.texture = r.contains("texture");
      if (out.texture) {
        const nlohmann::json& t = r["texture"];
        const std::string what = rendition + ", texture";
        out.texture_codec = string_of(t, "codec", 8, what);
        if (texture_codec_id(out.texture_codec) == 0)
          throw DecodeError(fmt::format("{}: codec \"{}\" (av1 or vp9)", what, out.texture_codec));
        out.webcodecs_codec = string_of(t, "webcodecs_codec", 64, what);
        out.texture_width = static_cast<int>(unsigned_of(t, "width", 16384, what));
        out.texture_height = static_cast<int>(unsigned_of(t, "height", 16384, what));
        if (out.texture_width < 2 || out.texture_height < 2)
          throw DecodeError(
              fmt::format("{}: a picture of {}x{}", what, out.texture_width, out.texture_height));
        out.texture_bps = unsigned_of(t, "bps", kMaxBps, what);
      }
      const auto& segments = r.at("segments");
      if (!segments.is_array() || segments.size() != m.groups.size())
        throw DecodeError(fmt::format("{}: rendition {} has {} segments for {} groups", name, out.id,
                                      segments.size(), m.groups.size()));
      for (std::size_t g = 0; g < segments.size(); ++g) {
        const std::string what = fmt::format("{}: rendition {}, group {}", name, out.id, g);
        out.geometry.push_back(file_of(segments[g].at("geometry"), what));
        if (out.texture) out.texture_files.push_back(file_of(segments[g].at("texture"), what));
        out.group_key_vertices.push_back(unsigned_of(segments[g], "key_vertices", kMaxU32, what));
      }
      m.renditions.push_back(std::move(out));
    }
    if (j.contains("front")) m.front = front_of(j["front"], name + ": front");
    if (j.contains("sound")) {
      const nlohmann::json& a = j["sound"];
      const std::string what = name + ": sound";
      PackageManifest::Sound sound;
      sound.codec = string_of(a, "codec", 8, what);
      if (sound.codec != "opus") throw DecodeError(fmt::format("{}: codec \"{}\" (opus)", what, sound.codec));
      sound.webcodecs_codec = string_of(a, "webcodecs_codec", 64, what);
      sound.channels = static_cast<int>(unsigned_of(a, "channels", kMaxSoundChannels, what));
      sound.rate = static_cast<int>(unsigned_of(a, "rate", kSoundRate, what));
      if (sound.channels < 1 || sound.rate != kSoundRate)
        throw DecodeError(
            fmt::format("{}: {} channels at {} Hz (1 or 2 at 48000)", what, sound.channels, sound.rate));
      sound.bps = unsigned_of(a, "bps", kMaxBps, what);
      const auto& files = a.at("segments");
      if (!files.is_array() || files.size() != m.groups.size())
        throw DecodeError(fmt::format("{}: {} segments for {} groups", what, files.size(), m.groups.size()));
      for (std::size_t g = 0; g < files.size(); ++g)
        sound.files.push_back(file_of(files[g], fmt::format("{}, group {}", what, g)));
      m.sound = std::move(sound);
    }
  } catch (const nlohmann::json::exception& e) {
    throw DecodeError(fmt::format("{}: not a valid manifest ({})", name, e.what()));
  }
  return m;
}

std::filesystem::path manifest_path(const std::filesystem::path& path) {
  return std::filesystem::is_directory(path) ? path / kManifestName : path;
}

std::string rendition_id(std::size_t k) { return fmt::format("r{}", k); }

std::string group_file_url(const std::string& rendition, std::size_t group, GroupFile file) {
  return fmt::format("{}/{:05d}.{}", rendition, group, file == GroupFile::geometry ? "tmv" : "tmt");
}

std::string sound_file_url(std::size_t group) { return fmt::format("audio/{:05d}.tma", group); }

std::vector<std::filesystem::path> package_files(const std::filesystem::path& folder,
                                                 std::size_t renditions) {
  std::vector<std::filesystem::path> files = {folder / kManifestName};
  std::error_code ec;
  if (std::filesystem::is_directory(folder / "audio", ec))
    for (const auto& e : std::filesystem::directory_iterator(folder / "audio"))
      if (e.path().extension() == ".tma") files.push_back(e.path());
  for (std::size_t k = 0; k < renditions; ++k) {
    const std::filesystem::path r = folder / rendition_id(k);
    if (!std::filesystem::is_directory(r, ec)) continue;
    for (const auto& e : std::filesystem::directory_iterator(r))
      if (e.path().extension() == ".tmv" || e.path().extension() == ".tmt") files.push_back(e.path());
  }
  return files;
}

PackageManifest read_manifest(const std::filesystem::path& path) {
  const std::filesystem::path file = manifest_path(path);
  return parse_manifest(read_regular_file(file, kMaxManifestBytes), file.string());
}

void check_package_file(const std::string& bytes, const PackageFile& file, const std::string& what) {
  if (bytes.size() != file.bytes)
    throw DecodeError(
        fmt::format("{}: {} has {} bytes, the manifest says {}", what, file.url, bytes.size(), file.bytes));
  if (sha256_hex(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()) != file.sha256)
    throw DecodeError(fmt::format("{}: {} does not match its SHA-256 (damaged)", what, file.url));
}

void update_rates(PackageManifest& m) {
  const double seconds = static_cast<double>(m.frames) / m.fps;
  // The sound track is fetched with every rendition: counted in each one's rate.
  std::uint64_t sound = 0;
  const auto sound_bytes = [&](std::size_t g) -> std::uint64_t {
    return m.sound && g < m.sound->files.size() ? m.sound->files[g].bytes : 0;
  };
  for (std::size_t g = 0; g < m.groups.size(); ++g) sound += sound_bytes(g);
  if (m.sound) m.sound->bps = rounded(8.0 * static_cast<double>(sound) / seconds);
  for (PackageManifest::Rendition& r : m.renditions) {
    std::uint64_t geometry = 0, texture = 0, key_vertices = 0;
    double peak_bps = 0.0;
    for (std::size_t g = 0; g < m.groups.size() && g < r.geometry.size(); ++g) {
      std::uint64_t bytes = r.geometry[g].bytes + sound_bytes(g);
      geometry += r.geometry[g].bytes;
      if (g < r.texture_files.size()) {
        bytes += r.texture_files[g].bytes;
        texture += r.texture_files[g].bytes;
      }
      if (g < r.group_key_vertices.size()) key_vertices += r.group_key_vertices[g];
      peak_bps = std::max(peak_bps,
                          8.0 * static_cast<double>(bytes) * m.fps / static_cast<double>(m.groups[g].frames));
    }
    r.bandwidth_bps = rounded(peak_bps);
    r.average_bandwidth_bps = rounded(8.0 * static_cast<double>(geometry + texture + sound) / seconds);
    r.geometry_bps = rounded(8.0 * static_cast<double>(geometry) / seconds);
    r.texture_bps = rounded(8.0 * static_cast<double>(texture) / seconds);
    r.key_vertices = m.groups.empty()
                         ? 0
                         : rounded(static_cast<double>(key_vertices) / static_cast<double>(m.groups.size()));
  }
}

const char* manifest_version(const PackageManifest& m) {
  if (m.front) return "1.3";
  if (m.sound) return "1.2";
  return "1.1";
}

std::string write_manifest(const PackageManifest& m) {
  nlohmann::json groups = nlohmann::json::array(), renditions = nlohmann::json::array();
  for (std::size_t g = 0; g < m.groups.size(); ++g) {
    const PackageManifest::Group& group = m.groups[g];
    groups.push_back({{"index", g},
                      {"first_frame", group.first_frame},
                      {"frames", group.frames},
                      {"start_s", static_cast<double>(group.first_frame) / m.fps},
                      {"duration_s", static_cast<double>(group.frames) / m.fps},
                      {"bbox", box_json(group.bbox_min, group.bbox_max)}});
  }
  for (const PackageManifest::Rendition& r : m.renditions) {
    nlohmann::json segments = nlohmann::json::array();
    for (std::size_t g = 0; g < r.geometry.size(); ++g) {
      nlohmann::json s = {{"geometry", file_json(r.geometry[g])},
                          {"key_vertices", g < r.group_key_vertices.size() ? r.group_key_vertices[g] : 0}};
      if (r.texture && g < r.texture_files.size()) s["texture"] = file_json(r.texture_files[g]);
      segments.push_back(s);
    }
    nlohmann::json out = {{"id", r.id},
                          {"bandwidth_bps", r.bandwidth_bps},
                          {"average_bandwidth_bps", r.average_bandwidth_bps},
                          {"geometry_bps", r.geometry_bps},
                          {"tolerance", r.tolerance},
                          {"key_vertices", r.key_vertices},
                          {"segments", segments}};
    if (!r.ladder_step.empty()) out["ladder_step"] = r.ladder_step;
    if (r.texture)
      out["texture"] = {{"codec", r.texture_codec},
                        {"webcodecs_codec", r.webcodecs_codec},
                        {"width", r.texture_width},
                        {"height", r.texture_height},
                        {"bps", r.texture_bps}};
    renditions.push_back(out);
  }
  nlohmann::json j = {{"format", "tempomesh-package"},
                      {"version", manifest_version(m)},
                      {"frames", m.frames},
                      {"fps", m.fps},
                      {"duration_s", static_cast<double>(m.frames) / m.fps},
                      {"units", m.units},
                      {"bbox", box_json(m.bbox_min, m.bbox_max)},
                      {"groups", groups},
                      {"renditions", renditions}};
  if (!m.generator.empty()) j["generator"] = m.generator;
  if (m.sound) {
    nlohmann::json files = nlohmann::json::array();
    for (const PackageFile& f : m.sound->files) files.push_back(file_json(f));
    j["sound"] = {{"codec", m.sound->codec},       {"webcodecs_codec", m.sound->webcodecs_codec},
                  {"channels", m.sound->channels}, {"rate", m.sound->rate},
                  {"bps", m.sound->bps},           {"segments", files}};
  }
  if (m.front) {
    // Three decimals: a tenth of a degree, and the same text on every machine.
    const auto r = [](double x) { return std::round(x * 1000.0) / 1000.0 + 0.0; };
    const Vec3& d = m.front->direction;
    j["front"] = {{"direction", {r(d.x()), r(d.y()), r(d.z())}}, {"source", m.front->source}};
  }
  if (m.chunk)
    j["chunk"] = {{"first_input_frame", m.chunk->first},
                  {"step", m.chunk->step},
                  {"input_frames", m.chunk->input_frames}};
  return j.dump(1) + "\n";
}

}  // namespace tempomesh
